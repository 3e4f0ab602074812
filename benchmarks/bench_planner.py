"""The minimum-time planner's speed: warm and cold solves, compiled and in CasADi's virtual machine.

The problem is the minimum-time task's (rest to rest at the full torque limits, no velocity
limits, 100 intervals), nominal and with the documented friction, on home -> ready and on random
goals from home (the task's ``goal="random"`` draws). Measured in one run:

- warm: a solve of a planner already built, the compiled and the VM path interleaved (best of
  ``--repeat`` rounds per goal; the median over the random goals), its IPOPT iterations, and the
  duration's largest relative difference from the same problem solved to tolerance 1e-8 (the
  anchor of its accuracy);
- cold: a new Python process's first plan, from building the planner to the solved plan (the
  imports excluded), best of ``--repeat`` processes: with the compiled library cached, in CasADi's
  virtual machine (``PUMA_GYM_COMPILE=0``, the fallback), and the first ever (an empty cache: the
  library generated and compiled, once per machine and problem);
- FATROP: the same problem written in stages (``PointToPointOptions(solver="fatrop")``), compiled and
  cached the same way, its warm solves interleaved with IPOPT's and its cold first plan (cached);
- the anchors: toppra on home -> ready along the straight joint line at the same torque limits, in
  the same run (a simpler problem: one given path), and CasADi's VM for the compiled path. The page
  gives a warm solve as its ratio to toppra's time and the compiled path's speed-up over the VM.

    python -m benchmarks.bench_planner [--goals 20] [--repeat 5]
"""

from __future__ import annotations

import json
import os
import statistics
import subprocess
import sys
import tempfile
import time
import warnings
from dataclasses import asdict, dataclass
from typing import Any

import casadi
import gymnasium as gym
import numpy as np

import puma_gym  # noqa: F401  (registers the ids)
from benchmarks import pages
from puma_gym import Puma
from puma_gym.config import parse
from puma_gym.models import keyframes
from puma_gym.planning import JointPath, PointToPointPlanner
from puma_gym.planning.compiled import COMPILE_FLAGS, cache_dir, compiler
from puma_gym.planning.point_to_point import PointToPointOptions
from puma_gym.planning.toppra_reference import toppra_duration

HOME, READY = (np.array(keyframes()[name]) for name in ("home", "ready"))
PLANTS = {"nominal": 0.0, "friction": 1.0}
FATROP = "FATROP, compiled"  # the path label of FATROP's rows
COLD = """
import json, sys, time
import numpy as np
from puma_gym import Puma
from puma_gym.config import parse
from puma_gym.planning.point_to_point import PointToPointOptions, PointToPointPlanner
robot = Puma()
start = time.perf_counter()
options = PointToPointOptions(torque_margin=1.0, velocity_limits=False, friction_scale={f}, solver={solver!r})
planner = PointToPointPlanner(robot, options)
built = time.perf_counter()
plan = planner.solve(np.array({home}), np.array({ready}))
done = time.perf_counter()
print(json.dumps({{"build": built - start, "total": done - start, "duration": plan.duration}}))
"""


@dataclass
class Args:
    goals: int = 20  # random goals from home (the task's goal="random" reset seeds 0 ..)
    repeat: int = 5
    out: str = ""  # folder for the results page (default docs/results, and README's headline)


def options(friction: float, **extra: object) -> PointToPointOptions:
    return PointToPointOptions(torque_margin=1.0, velocity_limits=False, friction_scale=friction, **extra)


def random_goals(count: int) -> list[np.ndarray]:
    env = gym.make("PumaReachMinTime-v0", goal="random")
    goals = []
    for seed in range(count):
        env.reset(seed=seed)
        goals.append(env.unwrapped.goal)
    return goals


def planner(friction: float, compiled: bool, **extra: object) -> PointToPointPlanner:
    """The planner on the compiled path (refused if it fell back: its times would be mislabelled) or in
    CasADi's VM; the caller's own ``PUMA_GYM_COMPILE`` is left as it was."""
    saved = os.environ.get("PUMA_GYM_COMPILE")
    os.environ["PUMA_GYM_COMPILE"] = "1" if compiled else "0"
    try:
        with warnings.catch_warnings(record=True) as caught:
            warnings.simplefilter("always")
            built = PointToPointPlanner(Puma(), options(friction, **extra))
    finally:
        if saved is None:
            del os.environ["PUMA_GYM_COMPILE"]
        else:
            os.environ["PUMA_GYM_COMPILE"] = saved
    fallbacks = [str(w.message) for w in caught if issubclass(w.category, RuntimeWarning)]
    if compiled and fallbacks:
        raise SystemExit(f"the compiled planner is not available here ({fallbacks[0]}): nothing to compare")
    return built


def warm(subjects: dict[str, PointToPointPlanner], reference: PointToPointPlanner, goals: list, repeat: int) -> dict:
    """Warm solves of home -> each goal by each subject, interleaved (each round alternates which goes
    first): {subject: {"seconds": each goal's time (s) in every round, "iterations": each goal's solver
    iterations, "errors": each goal's relative error of the duration vs ``reference``, "differences":
    the same signed (negative: shorter than the reference)}}."""
    names = list(subjects)
    seconds = {name: [[] for _ in goals] for name in names}
    plans: dict[str, list] = {name: [None] * len(goals) for name in names}
    for round_ in range(repeat):
        for k, goal in enumerate(goals):
            for name in names[:: 1 if round_ % 2 == 0 else -1]:
                start = time.perf_counter()
                plans[name][k] = subjects[name].solve(HOME, goal)
                seconds[name][k].append(time.perf_counter() - start)
    exact = [reference.solve(HOME, goal).duration for goal in goals]
    return {
        name: {
            "seconds": seconds[name],
            "iterations": [plan.iterations for plan in plans[name]],
            "errors": [abs(plan.duration / optimum - 1) for plan, optimum in zip(plans[name], exact)],
            "differences": [plan.duration / optimum - 1 for plan, optimum in zip(plans[name], exact)],
        }
        for name in names
    }


def warm_figures(solves: dict) -> dict[str, float]:
    """``warm``'s solves of one subject as the page gives them: the median and max over the goals of
    each goal's best round (s), the median iterations, the largest error."""
    best = [min(rounds) for rounds in solves["seconds"]]
    return {"median": statistics.median(best), "max": max(best), "iterations": statistics.median(solves["iterations"]),
            "error": max(solves["errors"])}  # fmt: skip


def cold(friction: float, repeat: int, environment: dict[str, str], solver: str = "ipopt") -> list[dict]:
    """Each of ``repeat`` new processes' first plan with ``solver``: build and build + solve (s), the duration."""
    code = COLD.format(f=friction, home=HOME.tolist(), ready=READY.tolist(), solver=solver)
    runs = []
    for _ in range(repeat):
        result = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True,
                                env={**os.environ, **environment})  # fmt: skip
        runs.append(json.loads(result.stdout.strip().splitlines()[-1]))
    return runs


def measure(args: Args) -> dict[str, Any]:
    """Warm solves per plant and path, the share of a solve in the NLP's functions, cold processes, toppra."""
    goals = random_goals(args.goals)
    warms = []
    for plant, friction in PLANTS.items():
        reference = planner(friction, True, tolerance=1e-8)
        subjects = {
            "compiled": planner(friction, True),
            "CasADi VM": planner(friction, False),
            FATROP: planner(friction, True, solver="fatrop"),
        }
        for subject in subjects.values():
            subject.solve(HOME, READY)  # warm
        homes = warm(subjects, reference, [READY], args.repeat)
        for path, subject in subjects.items():  # where a solve's time goes: the NLP's functions, or IPOPT
            start = time.perf_counter()
            subject.solve(HOME, READY)
            elapsed = time.perf_counter() - start
            stats = subject.solver_stats()
            functions = sum(v for k, v in stats.items() if k.startswith("t_wall_nlp"))
            warms.append({"plant": plant, "path": path, "home": homes[path], "functions": functions,
                          "elapsed": elapsed})  # fmt: skip
        spreads = warm(subjects, reference, goals, args.repeat)
        for row in warms[-len(subjects) :]:
            row["goals"] = spreads[row["path"]]
    colds = []
    with tempfile.TemporaryDirectory() as empty:
        cases = (
            ("compiled, cached (the usual case)", {"PUMA_GYM_COMPILE": "1"}, "ipopt"),
            ("CasADi VM (no compiler: the fallback)", {"PUMA_GYM_COMPILE": "0"}, "ipopt"),
            ("compiled, first ever (empty cache: generate and compile)", {"PUMA_GYM_CACHE_DIR": empty}, "ipopt"),
            (f"{FATROP}, cached", {"PUMA_GYM_COMPILE": "1"}, "fatrop"),
        )
        for label, environment, solver in cases:
            repeats = 1 if "first ever" in label else args.repeat
            colds.append({"case": label, "runs": cold(0.0, repeats, environment, solver)})
    line = np.linspace(HOME, READY, 5)
    grid = np.linspace(0.0, 1.0, 101)
    runs = [toppra_duration(Puma(), JointPath(line), grid, torque_margin=1.0, velocity_limits=False)
            for _ in range(args.repeat)]  # fmt: skip
    return pages.jsonable({
        "args": asdict(args), "casadi": casadi.__version__, "cache_dir": str(cache_dir()),
        "compile": " ".join([*(compiler() or ["no compiler"]), *COMPILE_FLAGS]),
        "warm": warms, "cold": colds, "toppra": runs,
    })  # fmt: skip


def render(records: dict[str, Any]) -> tuple[str, str]:
    """(headline, body) of the page: the warm solves' best rounds, the cold processes' best, toppra's."""
    args = records["args"]
    rows, figures = [], {}
    for solves in records["warm"]:
        plant, path = solves["plant"], solves["path"]
        home, spread = warm_figures(solves["home"]), warm_figures(solves["goals"])
        share = solves["functions"] / solves["elapsed"]
        figures[(plant, path)] = {**home, "error": max(home["error"], spread["error"])}
        rows.append(
            f"| {plant} | {path} | {1e3 * home['median']:.1f} | {home['iterations']:.0f} | "
            f"{1e3 * spread['median']:.1f} (max {1e3 * spread['max']:.1f}) | {spread['iterations']:.0f} | "
            f"{100 * max(home['error'], spread['error']):.4f} % | {100 * share:.0f} % |"
        )
    colds, cold_rows = [], []  # cached, without a compiler, the first ever
    for case in records["cold"]:
        run = min(case["runs"], key=lambda run: run["total"])
        colds.append(run["total"])
        cold_rows.append(
            f"| {case['case']} | {1e3 * run['build']:.0f} | {1e3 * run['total']:.0f} | {len(case['runs'])} |"
        )
    toppra_time = min(elapsed for _, elapsed in records["toppra"])
    fast, slow = figures[("nominal", "compiled")]["median"], figures[("nominal", "CasADi VM")]["median"]
    cached, fallback, first = colds[:3]
    # Records from before the FATROP rows render as they did.
    fatrop = any(path == FATROP for _, path in figures)
    worst_error = max(f["error"] for (_, path), f in figures.items() if path != FATROP)

    lines = [
        f"CasADi {records['casadi']} with IPOPT (adaptive barrier, tolerance 1e-6), 100 intervals, the minimum-time "
        f"task's problem (full torque limits, no velocity limits). Compiled: the NLP's functions as C "
        f"({records['compile']}), cached in {records['cache_dir']}; CasADi VM: the same NLP expanded and evaluated "
        f"by CasADi (what runs without a compiler). Random goals: {args['goals']}, from home."
        + (f" {FATROP}: {FATROP_TEXT}" if fatrop else ""),
        "",
        f"| plant | path | home -> ready, warm, best of {args['repeat']} (ms) | iterations | random goals, warm, the "
        f"median of each goal's best of {args['repeat']} (ms) | iterations | duration vs tolerance 1e-8, worst | "
        "home -> ready: share in the NLP's functions |",
        "|---|---|---|---|---|---|---|---|",
        *rows,
        "",
        "A new process's first plan (nominal), from building the planner to the solved plan (the imports excluded):",
        "",
        "| first plan of a process | build or load (ms) | build + solve (ms) | best of, processes |",
        "|---|---|---|---|",
        *cold_rows,
        "",
        "The last column is CasADi's own account of one warm solve (its `t_wall_nlp_*` statistics over the "
        "solve's wall time): the rest is IPOPT's (barrier updates, the KKT system's factorisation and solves), "
        "which compiling does not touch; it is why the compiled path is only somewhat faster. Also measured on "
        "the way, by hand (docs/planning.md): IPOPT's other barrier strategies, a better first guess, a looser "
        f"tolerance{'' if fatrop else ', fatrop'} and fewer intervals; none made a warm solve much faster at the "
        "accuracy asked for.",
        "",
        f"Anchor, the same run: toppra, home -> ready along the straight joint line (101 grid points), best of "
        f"{args['repeat']}: {1e3 * toppra_time:.1f} ms (a simpler problem: the path is given). A warm solve home -> "
        f"ready (nominal) takes {fast / toppra_time:.1f}x toppra's time compiled, {slow / toppra_time:.1f}x in "
        f"CasADi's VM; compiling makes it {slow / fast:.2f}x faster than the VM, and a process's first plan "
        f"{fallback / cached:.1f}x faster ({cached:.3f} s once the library is cached, {fallback:.3f} s without a "
        f"compiler; {first:.1f} s the first time on a machine). The duration found is within "
        f"{100 * worst_error:.4f} % of the tolerance-1e-8 solve's (the worst over every "
        f"{'IPOPT ' if fatrop else ''}row).",
    ]
    if fatrop:
        lines += ["", fatrop_paragraph(records, figures, colds)]
    headline = (
        f"a warm minimum-time solve (home -> ready) takes {1e3 * fast:.1f} ms compiled, {fast / toppra_time:.1f}x "
        f"toppra's time on one given path ({1e3 * toppra_time:.1f} ms) and {slow / fast:.2f}x faster than CasADi's VM "
        f"({1e3 * slow:.1f} ms); a process's first plan {cached:.2f} s with the cached library ({fallback:.2f} s "
        f"without a compiler, {first:.1f} s the first time on a machine)"
    )
    return headline, "\n".join(lines)


# What the page says of FATROP's rows, beside the intro's account of IPOPT's.
FATROP_TEXT = (
    "the same problem written in stages (the duration a state that every stage carries, each stage's "
    "dynamics followed by its torque bounds) and solved by FATROP (tolerance 1e-6), which factorises the KKT "
    "system stage by stage; its functions compiled and cached the same way."
)


def fatrop_paragraph(records: dict[str, Any], figures: dict, colds: list[float]) -> str:
    """FATROP against IPOPT (both compiled) in the same run: warm home -> ready, random goals, a process's
    first plan (``colds``: the cold cases' best totals, s, IPOPT's cached first and FATROP's last), durations."""
    rows = {(row["plant"], row["path"]): warm_figures(row["goals"]) for row in records["warm"]}
    differences = [d for row in records["warm"] if row["path"] == FATROP
                   for d in (*row["home"]["differences"], *row["goals"]["differences"])]  # fmt: skip
    home, ipopt_home = figures[("nominal", FATROP)]["median"], figures[("nominal", "compiled")]["median"]
    goals, ipopt_goals = rows[("nominal", FATROP)], rows[("nominal", "compiled")]
    return (
        f"FATROP against IPOPT, both compiled: a warm solve home -> ready (nominal) takes {1e3 * home:.1f} ms "
        f"against {1e3 * ipopt_home:.1f} ms ({ipopt_home / home:.2f}x faster); the random goals (nominal) a median "
        f"{1e3 * goals['median']:.1f} ms against {1e3 * ipopt_goals['median']:.1f} ms (max "
        f"{1e3 * goals['max']:.1f} against {1e3 * ipopt_goals['max']:.1f}); a process's first plan "
        f"{colds[-1]:.3f} s against {colds[0]:.3f} s. Its durations differ from the tolerance-1e-8 IPOPT "
        f"solve's by {100 * min(differences):+.4f} % to {100 * max(differences):+.4f} %: a negative difference "
        "is a motion shorter than IPOPT's own, another local optimum (the problem is not convex)."
    )


def main() -> None:
    args = parse(Args, description=__doc__)
    title, renderer = "The minimum-time planner's speed", "benchmarks.bench_planner:render"
    print(pages.write_page("planner_speed", title, measure(args), renderer, args.out or None).read_text())


if __name__ == "__main__":
    main()
