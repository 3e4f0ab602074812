"""Cost of building references and of evaluating them at one time, beside SciPy's splines.

A reference is evaluated at every 2 ms control step. The anchor is SciPy's CubicHermiteSpline for
the same via-point spline, built and evaluated (position, velocity, acceleration) in the same run:
the page gives each time as a ratio to SciPy's.

    python -m benchmarks.bench_trajectories [--number 2000] [--repeat 7]
"""

from __future__ import annotations

from dataclasses import asdict, dataclass
from typing import Any

import numpy as np
import scipy
from scipy.interpolate import CubicHermiteSpline

from benchmarks import pages
from benchmarks._common import timings_us
from puma_gym import Puma
from puma_gym import trajectories as tr
from puma_gym.config import parse
from puma_gym.models import keyframes
from puma_gym.trajectories import course as tasks


@dataclass
class Args:
    number: int = 2000  # calls per timing
    repeat: int = 7  # timings; the minimum is reported
    seed: int = 0
    out: str = ""  # folder for the results page (default docs/results, and README's headline)


def measure(args: Args) -> dict[str, Any]:
    """Per-call timings (us, one per repeat) of every build, evaluation at one time and whole sampling."""
    # Seeding: the evaluation times are drawn once, from --seed.
    rng = np.random.default_rng(args.seed)
    robot = Puma()
    ready = np.array(keyframes()["ready"])

    def via():
        return tr.cubic_via(tasks.VIA_POINTS, tasks.VIA_TIMES)

    def reach():
        return tr.min_duration_cubic(np.zeros(3), ready, robot.velocity_limits, robot.acceleration_limits)

    constant_circle, blend_circle = tasks.course_circle, tasks.course_blend_circle
    blended = blend_circle()
    builds = {
        "cubic (home -> ready, 0.85 s)": lambda: tr.cubic(np.zeros(3), ready, 1.0),
        "min_duration_cubic (home -> ready)": reach,
        "cubic_via (course Table 2)": via,
        "parabolic_blend (course proj3 profile)": tasks.course_blend_law,
        "circle (course C1, 1 lap)": constant_circle,
        "circle (course C3, 3 laps, blend)": blend_circle,
        "circle (course C3) + reachability check": lambda: blend_circle(robot),
        "to_joint_space (course C3, 20 s)": lambda: tr.to_joint_space(blended, robot),
    }
    spline, circle_one, joint = via(), constant_circle(), tr.to_joint_space(blended, robot)
    evaluations = {
        "cubic_via at one time": (spline, 5.0),
        "min_duration_cubic at one time": (reach(), reach().duration),
        "circle (constant speed) at one time": (circle_one, 5.0),
        "circle (blend) at one time": (blended, 20.0),
        "joint-space circle (IK) at one time": (joint, 20.0),
    }

    points, times = np.array(tasks.VIA_POINTS), np.array(tasks.VIA_TIMES)
    velocities = np.concatenate([np.zeros((1, 3)), tr.heuristic_via_velocities(points, times), np.zeros((1, 3))])

    def scipy_build():
        return CubicHermiteSpline(times, points, velocities)

    scipy_spline = scipy_build()
    first, second = scipy_spline.derivative(), scipy_spline.derivative(2)

    calls = max(20, args.number // 10)
    # Lists, not dicts: the records file sorts a dict's keys, and the page keeps this order.
    built = [{"name": name, "us": timings_us(build, calls, args.repeat)} for name, build in builds.items()]
    scipy_built = timings_us(scipy_build, calls, args.repeat)
    evaluated = []
    for name, (trajectory, duration) in evaluations.items():
        samples = iter(rng.uniform(0.0, duration, 10**6).tolist())
        timings = timings_us(lambda t=trajectory, s=samples: t.at(next(s)), args.number * 10, args.repeat)
        evaluated.append({"name": name, "us": timings})
    samples = iter(rng.uniform(0.0, 5.0, 10**6).tolist())

    def scipy_evaluate():
        t = next(samples)
        return scipy_spline(t), first(t), second(t)

    scipy_evaluated = timings_us(scipy_evaluate, args.number * 10, args.repeat)
    sampled = [
        {"name": name, "us": timings_us(lambda trajectory=trajectory: trajectory.sample(), 20, args.repeat),
         "samples": len(trajectory.t)}
        for name, trajectory in (("circle (blend), 20 s", blended), ("joint-space circle (IK), 20 s", joint))
    ]  # fmt: skip
    return {"args": asdict(args), "scipy": scipy.__version__, "builds": built, "scipy_build": scipy_built,
            "evaluations": evaluated, "scipy_evaluate": scipy_evaluated, "sampled": sampled}  # fmt: skip


def render(records: dict[str, Any]) -> tuple[str, str]:
    """(headline, body) of the page: the least disturbed timing of each, and its ratio to SciPy's."""
    args = records["args"]
    lines = [
        f"Per call, minimum of {args['repeat']} timings; SciPy {records['scipy']}'s CubicHermiteSpline of the "
        "same via-point spline in the same run is the anchor (below 1x, faster than SciPy).",
        "",
    ]
    emit = lines.append
    scipy_build = min(records["scipy_build"])
    emit("| build | time (us) | / SciPy's build |")
    emit("|---|---|---|")
    for row in records["builds"]:
        name, cost = row["name"], min(row["us"])
        emit(f"| {name} | {cost:.1f} | {cost / scipy_build:.2f}x |")
    emit(f"| anchor: SciPy CubicHermiteSpline (course Table 2) | {scipy_build:.1f} | 1x |")

    emit("")
    scipy_us = min(records["scipy_evaluate"])
    emit("| evaluate q, qd, qdd at one time | time (us) | / SciPy's evaluation |")
    emit("|---|---|---|")
    evaluated = {row["name"]: min(row["us"]) for row in records["evaluations"]}
    for name, cost in evaluated.items():
        emit(f"| {name} | {cost:.2f} | {cost / scipy_us:.2f}x |")
    emit(f"| anchor: SciPy CubicHermiteSpline q, qd, qdd at one time | {scipy_us:.2f} | 1x |")

    emit("")
    emit("| sample the whole reference every 2 ms | time (us) | samples |")
    emit("|---|---|---|")
    for row in records["sampled"]:
        emit(f"| {row['name']} | {min(row['us']):.0f} | {row['samples']} |")
    ik, spline_us = (evaluated[k] for k in ("joint-space circle (IK) at one time", "cubic_via at one time"))
    headline = (
        f"evaluating the joint-space circle (through IK) at one time takes {ik:.1f} us, {ik / scipy_us:.2f}x "
        f"SciPy CubicHermiteSpline's {scipy_us:.1f} us; the via-point spline {spline_us:.1f} us, "
        f"{spline_us / scipy_us:.2f}x SciPy's"
    )
    return headline, "\n".join(lines)


def main() -> None:
    args = parse(Args, description=__doc__)
    renderer = "benchmarks.bench_trajectories:render"
    print(pages.write_page("trajectories", "References", measure(args), renderer, args.out or None).read_text())


if __name__ == "__main__":
    main()
