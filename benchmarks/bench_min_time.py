"""Minimum-time reaching: each baseline's optimality gap, what a reset costs, and the planner's speed.

Four tables, measured in one run:
- the optimality gap of every minimum-time policy on PumaReachMinTime-v0 under settled arrival,
  against the optimum of the plant the episode runs (and, for every policy, against the nominal
  optimum), on the default goal (one episode) and on the goal bank's test split (``--pairs`` of its
  pairs: success rate, mean with its 95 % interval, median and worst gap over the pairs), nominal and
  with the joint friction;
- the reset time from the bank (stored optimum: no solve), with the plan cache cold (a new start
  or goal: one solve; the first reset of a process: the NLP built too) and warm (the same start
  and goal), beside PumaReach-v0's reset (no plan) and an episode's simulation;
- the native vector env on the bank (N = 256, random actions, whole episodes with their resets)
  beside one env;
- the warm point-to-point solve (100 intervals, the env's problem: rest to rest at the torque
  limits, no velocity limits) on home -> ready and the random goals, its accuracy (against the
  same problem solved to 1e-8 and on 400 intervals), beside toppra on the same start and goal
  along the straight joint path with the same torque limits, the anchor (its duration is the best
  along that one path; the point-to-point optimum may take another path).

    python -m benchmarks.bench_min_time [--goals 20] [--repeat 5]
"""

from __future__ import annotations

import math
import statistics
import subprocess
import sys
import time
from dataclasses import asdict, dataclass, field
from typing import Any

import casadi
import gymnasium as gym
import numpy as np

import puma_gym  # noqa: F401  (registers the ids)
from benchmarks import pages
from benchmarks._common import gap_interval
from puma_gym import Puma
from puma_gym.baselines import POLICIES
from puma_gym.compare import default_policies
from puma_gym.config import parse
from puma_gym.planning import JointPath, PointToPointPlanner
from puma_gym.planning.point_to_point import PointToPointOptions
from puma_gym.planning.toppra_reference import toppra_duration
from puma_gym.rl.registry import PRETRAINED
from puma_gym.rollout import run_episode
from puma_gym.tasks import MIN_TIME
from puma_gym.tasks.goal_bank import load_bank
from puma_gym.vector import make_vector_env

ENV_ID = "PumaReachMinTime-v0"
HOME, READY = np.zeros(3), np.array([0.096, 0.967, -1.061])
UNSEEN = 50_000  # reset seeds of goals that the gap table did not draw
FIRST_RESET = """
import time, gymnasium as gym, puma_gym
env = gym.make("PumaReachMinTime-v0")
start = time.perf_counter()
env.reset(seed=0)
print(time.perf_counter() - start)
"""


@dataclass
class Args:
    pairs: int = 250  # pairs of the test bank the gap table runs (all 250 by default)
    policies: list[str] = field(default_factory=list)  # the gap table's policies (default: every minimum-time one)
    goals: int = 20  # random goals the reset and planner timings use
    vector_steps: int = 40_000  # env steps per timing of the vector table
    repeat: int = 5
    seed: int = 0  # the random goals are the reset seeds seed, seed + 1, ...
    out: str = ""  # folder for the results page (default docs/results, and README's headline)


def percent(value: float) -> str:
    return f"{100 * value:+.1f} %" if math.isfinite(value) else "no arrival"


def gap_runs(args: Args) -> list[dict[str, Any]]:
    """Every minimum-time policy's gap on the default goal and on each test pair (and against the nominal
    optimum there), nominal and with friction; inf: no arrival."""
    policies = args.policies or [name for name in default_policies() if POLICIES[name].objective == MIN_TIME]
    pairs = range(min(args.pairs, len(load_bank("test"))))
    runs = []
    for name in policies:
        for condition in ("nominal", "friction"):
            default = run_episode(ENV_ID, name, 0, condition=condition)
            episodes = [
                run_episode(ENV_ID, name, k, condition=condition, env_kwargs={"bank": "test"}, options={"pair": k})
                for k in pairs
            ]
            runs.append({"policy": name, "condition": condition, "default": default.optimality_gap,
                         "gaps": [e.optimality_gap for e in episodes],
                         "nominal_gaps": [e.nominal_optimality_gap for e in episodes]})  # fmt: skip
    return runs


def gap_table(runs: list[dict[str, Any]]) -> tuple[list[str], dict]:
    """Rows of the gap table and {(policy, condition): figures} of ``gap_runs``' records."""
    rows, figures = [], {}
    for run in runs:
        name, condition = run["policy"], run["condition"]
        gaps, nominal = ([pages.figure(g) for g in run[key]] for key in ("gaps", "nominal_gaps"))
        arrived = [g for g in gaps if math.isfinite(g)]
        summary = {
            "default": pages.figure(run["default"]),
            "success": len(arrived) / len(gaps),
            "mean": statistics.fmean(arrived) if arrived else math.inf,
            "mean_ci": gap_interval(gaps),  # the mean over the arrived, with its 95 % interval
            "median": statistics.median(gaps),
            "worst": max(gaps),
            "nominal_mean": statistics.fmean([g for g in nominal if math.isfinite(g)] or [math.inf]),
            "nominal_ci": gap_interval(nominal),
        }
        figures[(name, condition)] = summary
        rows.append(
            f"| {name} | {condition} | {percent(summary['default'])} | {100 * summary['success']:.1f} % | "
            f"{summary['mean_ci']} | {percent(summary['median'])} | {percent(summary['worst'])} | "
            f"{summary['nominal_ci']} |"
        )
    return rows, figures


def call_times(function, count: int) -> list[float]:
    """The wall time (s) of ``function(k)`` for k = 0 .. count - 1."""
    times = []
    for k in range(count):
        start = time.perf_counter()
        function(k)
        times.append(time.perf_counter() - start)
    return times


def reset_times(args: Args) -> dict[str, Any]:
    """Every reset's time (s): a process's first, from the bank, cold and warm plan caches, PumaReach-v0's; and
    a time_optimal episode's steps and wall time."""
    firsts = [
        float(subprocess.run([sys.executable, "-c", FIRST_RESET], capture_output=True, text=True, check=True).stdout)
        for _ in range(args.repeat)
    ]
    cached = gym.make(ENV_ID)
    cached.reset(seed=0)
    warm = call_times(lambda k: cached.reset(seed=k), 50)
    fresh = gym.make(ENV_ID, goal="random")
    fresh.reset(seed=UNSEEN)  # the NLP built: every later reset is one solve
    # Goals no other part of this run has solved (the gap table's are in the cache).
    cold = call_times(lambda k: fresh.reset(seed=UNSEEN + 1 + k), args.goals)
    reach = gym.make("PumaReach-v0")
    reach.reset(seed=0)
    anchor = call_times(lambda k: reach.reset(seed=k), 50)
    banked = gym.make(ENV_ID, bank="train", friction_scale=1.0)
    banked.reset(seed=0)
    bank = call_times(lambda k: banked.reset(seed=k), 50)
    episode = run_episode(ENV_ID, "time_optimal", 0)
    return {"first": firsts, "bank": bank, "cold": cold, "warm": warm, "reach": anchor,
            "episode_steps": len(episode.time), "episode_seconds": episode.wall_time}  # fmt: skip


def reset_table(times: dict[str, Any], args: dict[str, Any]) -> tuple[list[str], dict]:
    """Rows of the reset table and its figures (s): the medians, and the best of the first resets."""
    median = statistics.median
    figures = {"first": min(times["first"]), "episode": times["episode_seconds"]}
    figures |= {key: median(times[key]) for key in ("cold", "warm", "reach", "bank")}
    bank, anchor, cold, warm = (figures[k] for k in ("bank", "reach", "cold", "warm"))
    rows = [
        f'| from the bank (`bank="train"`, with friction: a new pair, its optimum stored), median of 50 | '
        f"{1e3 * bank:.3f} ({bank / anchor:.2f}x PumaReach-v0's) |",
        f"| first reset of a process (the NLP built, then solved), best of {args['repeat']} | "
        f"{1e3 * figures['first']:.1f} |",
        f'| a new start or goal (`goal="random"`: one solve), median of {args["goals"]} | {1e3 * cold:.1f} |',
        f"| the same start and goal (the default id: the cached plan), median of 50 | {1e3 * warm:.3f} |",
        f"| anchor: PumaReach-v0's reset (no plan), median of 50 | {1e3 * anchor:.3f} |",
        f"| anchor: a time_optimal episode on the default goal ({times['episode_steps']} steps: policy and physics) | "
        f"{1e3 * figures['episode']:.1f} |",
    ]
    return rows, figures


def vector_rates(args: Args) -> dict[str, Any]:
    """The native vector env on the train bank (N = 256) beside one env: random actions, whole episodes
    with their resets (each from the bank), steps/s of ``repeat`` alternate timings each."""
    count, kwargs = 256, {"bank": "train", "friction_scale": 1.0}
    rng = np.random.default_rng(args.seed)
    actions = rng.uniform(-1, 1, (64, count, 3)).astype(np.float32)
    single_env, venv = gym.make(ENV_ID, **kwargs), make_vector_env(ENV_ID, count, **kwargs)
    single_env.reset(seed=args.seed)
    venv.reset(seed=args.seed)
    singles, vectors, resets = [], [], 0
    for _ in range(args.repeat):
        start = time.perf_counter()
        for k in range(args.vector_steps // 8):
            *_, terminated, truncated, _ = single_env.step(actions[k % 64, 0])
            if terminated or truncated:
                single_env.reset()
                resets += 1
        singles.append((args.vector_steps // 8) / (time.perf_counter() - start))
        batches = args.vector_steps // count
        start = time.perf_counter()
        for k in range(batches):
            venv.step(actions[k % 64])
        vectors.append(batches * count / (time.perf_counter() - start))
    venv.close()
    return {"count": count, "single": singles, "vector": vectors, "resets": resets}


def vector_table(rates: dict[str, Any]) -> list[str]:
    single, vector = max(rates["single"]), max(rates["vector"])
    return [
        f"| one env (`gym.make`) | 1 | {single:,.0f} | 1.00x |",
        f"| native `PumaVectorEnv` | {rates['count']} | {vector:,.0f} | {vector / single:.1f}x |",
    ]


def planner_solves(args: Args) -> dict[str, Any]:
    """Warm solves of home -> ready (each of ``repeat``) and of home -> each random goal (once): their times
    (s), iterations and relative differences from the 1e-8 and the 400-interval solves; toppra's runs."""
    robot = Puma()
    planner = PointToPointPlanner(robot, PointToPointOptions(torque_margin=1.0, velocity_limits=False))
    exact = PointToPointPlanner(robot, PointToPointOptions(torque_margin=1.0, velocity_limits=False, tolerance=1e-8))
    fine = PointToPointPlanner(robot, PointToPointOptions(torque_margin=1.0, velocity_limits=False, intervals=400))
    env = gym.make(ENV_ID, goal="random")
    goals = []
    for k in range(args.goals):
        env.reset(seed=args.seed + k)
        goals.append(env.unwrapped.goal)
    planner.solve(HOME, READY)  # built
    solves = []
    for label, ends in (("home -> ready", [READY]), (f"home -> {args.goals} random goals", goals)):
        rows = []
        for goal in ends:
            times = []
            for _ in range(args.repeat if len(ends) == 1 else 1):
                start = time.perf_counter()
                plan = planner.solve(HOME, goal)
                times.append(time.perf_counter() - start)
            rows.append({"seconds": times, "iterations": plan.iterations, "duration": plan.duration,
                         "vs_tolerance": abs(plan.duration / exact.solve(HOME, goal).duration - 1),
                         "vs_intervals": abs(plan.duration / fine.solve(HOME, goal).duration - 1)})  # fmt: skip
        solves.append({"label": label, "goals": rows})
    line = np.linspace(HOME, READY, 5)
    grid = np.linspace(0.0, 1.0, 101)
    runs = [toppra_duration(robot, JointPath(line), grid, torque_margin=1.0, velocity_limits=False)
            for _ in range(args.repeat)]  # fmt: skip
    return {"solves": solves, "toppra": runs}


def planner_table(solves: dict[str, Any], args: dict[str, Any]) -> tuple[list[str], dict]:
    """Rows of the planner table and its figures: the median of each goal's best solve (s) per label,
    home -> ready's duration and iterations, toppra's fastest run and its duration."""
    rows, figures = [], {}
    for solve in solves["solves"]:
        label, goals = solve["label"], solve["goals"]
        times = [min(goal["seconds"]) for goal in goals]
        median = statistics.median(times)
        figures[label] = median
        accuracy = (
            f"{100 * max(g['vs_tolerance'] for g in goals):.4f} % | {100 * max(g['vs_intervals'] for g in goals):.2f} %"
        )
        rows.append(
            f"| point to point, {label}, warm | {1e3 * median:.1f} (max {1e3 * max(times):.1f}) | "
            f"{statistics.median(g['iterations'] for g in goals):.0f} | {accuracy} |"
        )
        if len(goals) == 1:
            figures["duration"], figures["iterations"] = goals[0]["duration"], goals[0]["iterations"]
    duration, elapsed = min(solves["toppra"], key=lambda r: r[1])
    figures["toppra"], figures["toppra_duration"] = elapsed, duration
    rows.append(
        f"| anchor: toppra, home -> ready along the straight joint line (101 grid points), best of {args['repeat']} | "
        f"{1e3 * elapsed:.1f} | - | - | - |"
    )
    return rows, figures


def measure(args: Args) -> dict[str, Any]:
    """The gap of every episode, every reset's time, the vector env's timings and the planner's solves."""
    return pages.jsonable({
        "args": asdict(args), "casadi": casadi.__version__, "pairs": min(args.pairs, len(load_bank("test"))),
        "gaps": gap_runs(args), "resets": reset_times(args), "vector": vector_rates(args),
        "planner": planner_solves(args),
        # The bundled learned policies among them, named beside the analytic ones in the headline.
        "learned": sorted(name for name in PRETRAINED if POLICIES[name].objective == MIN_TIME),
    })  # fmt: skip


def render(records: dict[str, Any]) -> tuple[str, str]:
    """(headline, body) of the page: the gap table's statistics, the medians and best timings."""
    args, pairs = records["args"], records["pairs"]
    gap_rows, gaps = gap_table(records["gaps"])
    reset_rows, resets = reset_table(records["resets"], args)
    vector_rows, vector = vector_table(records["vector"]), records["vector"]
    planner_rows, planner = planner_table(records["planner"], args)
    optimal = gaps[("time_optimal", "nominal")]
    oracle = {c: gaps.get(("time_optimal_oracle", c)) for c in ("nominal", "friction")}
    solve = planner["home -> ready"]
    lines = [
        "Optimality gap = time to the goal / optimal time - 1, under settled arrival (the arm must stay in the "
        "goal band 0.1 s; its time is when that stay began), against the optimum of the plant the episode runs "
        "(with friction: the friction plant's, from the bank or solved), the last column against the nominal "
        f"model's. Default goal: home -> ready (nominal optimum {planner['duration']:.4f} s); test bank: the first "
        f'{pairs} pairs of the goal bank\'s test split (`bank="test"`, `reset(options={{"pair": k}})`); mean '
        "over the episodes that arrive with its 95 % stratified-bootstrap interval, median and worst over all (a "
        "failure is inf). The default goal is one episode (the plan and the simulation are deterministic).",
        "",
        "| policy | condition | default goal | test bank: success | mean [95 % interval] | median | worst | "
        "mean vs the nominal optimum |",
        "|---|---|---|---|---|---|---|---|",
        *gap_rows,
        "",
        "Reset time (ms); the plan cache holds 256 (start, goal) pairs.",
        "",
        "| reset | time (ms) |",
        "|---|---|",
        *reset_rows,
        "",
        f"The native vector env on the train bank with friction: random actions, {args['vector_steps']:,} env steps "
        f"per timing over whole episodes and their resets from the bank ({vector['resets']} resets of the one "
        f"env in the run), best of {args['repeat']} alternate timings:",
        "",
        "| env | N | steps/s | vs one env |",
        "|---|---|---|---|",
        *vector_rows,
        "",
        f"Planner (CasADi {records['casadi']} with IPOPT, the NLP compiled when a C compiler is there "
        "(`planning.compiled`), adaptive barrier, tolerance 1e-6; warm and cold, compiled and not: "
        "[planner_speed](planner_speed.md)). Accuracy: the largest relative difference of the duration from the "
        "same problem solved to 1e-8 and on 400 intervals (the 100 intervals' own transcription error).",
        "",
        "| solve | time (ms) | IPOPT iterations | vs tolerance 1e-8 | vs 400 intervals |",
        "|---|---|---|---|---|",
        *planner_rows,
        "",
        f"A warm solve of home -> ready takes {solve / planner['toppra']:.1f}x toppra's time on the straight line "
        f"(one given path); toppra's duration along it: {planner['toppra_duration']:.4f} s (the free-path optimum: "
        f"{planner['duration']:.4f} s). IPOPT needs {planner['iterations']} iterations at "
        f"{1e3 * planner['home -> ready'] / planner['iterations']:.1f} ms each on home -> ready.",
    ]
    friction = gaps[("time_optimal", "friction")]
    headline = (
        f"under settled arrival, time_optimal reaches the default goal {percent(optimal['default'])} from the "
        f"optimum (one episode); on the test bank ({pairs} pairs; means [95 % intervals]) {optimal['mean_ci']} "
        f"nominally and {friction['mean_ci']} with friction against the friction plant's optimum "
        f"({friction['nominal_ci']} against the nominal one)"
    )
    if oracle["friction"] is not None:
        headline += (
            f", the oracle planned on the plant {oracle['nominal']['mean_ci']} and {oracle['friction']['mean_ci']}"
        )
    adaptive = gaps.get(("time_optimal_adaptive", "friction"))
    if adaptive is not None:
        headline += f", time_optimal_adaptive (the friction measured, then replanned) {adaptive['mean_ci']}"
    for name in records.get("learned", []):
        learned = gaps.get((name, "friction"))
        if learned is not None:  # a bundled learned policy, when this checkout has it
            headline += f"; the bundled {name} (learned on the train pairs) {learned['mean_ci']} with friction"
    headline += (
        f"; a bank reset takes {1e3 * resets['bank']:.2f} ms ({resets['bank'] / resets['reach']:.1f}x PumaReach-v0's)"
    )
    return headline, "\n".join(lines)


def main() -> None:
    args = parse(Args, description=__doc__)
    renderer = "benchmarks.bench_min_time:render"
    print(pages.write_page("min_time", "Minimum-time reaching", measure(args), renderer, args.out or None).read_text())


if __name__ == "__main__":
    main()
