"""The ``puma-gym`` command."""

from __future__ import annotations

import argparse
import math
import os
import sys
import time
from collections.abc import Sequence
from fractions import Fraction
from pathlib import Path

import numpy as np

from puma_gym import tasks
from puma_gym.models import keyframes
from puma_gym.robot import Puma

# The three configurations of the seed report's singularity question (section 1.5).
SEED_SINGULARITY_CONFIGURATIONS = {
    "(0, 0, -pi/2)": (0.0, 0.0, -math.pi / 2),
    "(-pi/2, pi/3, 0.1)": (-math.pi / 2, math.pi / 3, 0.1),
    "(-pi/2, pi/2, 0)": (-math.pi / 2, math.pi / 2, 0.0),
}


def _matrix(array: np.ndarray, indent: str = "    ") -> str:
    return "\n".join(indent + " ".join(f"{v:+9.4f}" for v in row) for row in np.atleast_2d(array))


def robot_report(robot: Puma) -> str:
    """The analytic model at the named configurations and the seed's singularity check."""
    lines = []
    for name, q in keyframes().items():
        x, z, alpha = robot.pose(np.array(q))
        lines += [
            f"{name} q = {q} rad",
            f"  tool pose: x = {x:.4f} m, z = {z:.4f} m, alpha = {alpha:.4f} rad",
            "  Jacobian d(x, z, alpha)/dq:",
            _matrix(robot.jacobian(np.array(q))),
            "  gravity torques G(q) [N m]: " + " ".join(f"{v:+.3f}" for v in robot.gravity(np.array(q))),
            "",
        ]
    lines.append(
        f"singularities (this geometry: det J = 0 at elbow = {robot.stretched_elbow:.6f} rad, the stretched arm)"
    )
    lines.append(f"  {'q':<20} {'det J':>10} {'sigma_min(Jxz)':>15} {'cond(Jxz)':>10}")
    for label, q in SEED_SINGULARITY_CONFIGURATIONS.items():
        report = robot.singularity_report(np.array(q))
        lines.append(
            f"  {label:<20} {report.det_jacobian:>10.5f} {report.sigma_min_position:>15.5f} "
            f"{report.condition_position:>10.1f}"
        )
    return "\n".join(lines)


def _pi_fraction(value: float) -> str:
    """``value`` as a fraction of pi when it is one (within round-off), else as a decimal."""
    fraction = Fraction(value / math.pi).limit_denominator(1000)
    if abs(float(fraction) * math.pi - value) > 1e-12:
        return f"{value:+.6f}"
    if fraction == 0:
        return "0"
    numerator = {1: "", -1: "-"}.get(fraction.numerator, str(fraction.numerator))
    return f"{numerator}pi" + (f"/{fraction.denominator}" if fraction.denominator != 1 else "")


def trajectories_report(robot: Puma, out: Path | None) -> str:
    """The seed's part B and C references: Table 2, computeTf, the blend's key values; figures to ``out``."""
    from puma_gym import trajectories as tr
    from puma_gym.trajectories import plots

    spline = tr.cubic_via(tasks.VIA_POINTS, tasks.VIA_TIMES)
    points = ", ".join("(" + ", ".join(_pi_fraction(v) for v in p) + ")" for p in tasks.VIA_POINTS)
    lines = [f"via-point spline (seed Table 2): points {points}"]
    lines.append(f"  at t = {tasks.VIA_TIMES} s; rows a0..a3 (first segment) and b0..b3 (second), rad and s")
    lines.append(f"  {'':4}" + "".join(f"{name:>22}" for name in tr.JOINT.coordinates))
    for segment, letter in zip(spline.coefficients, "ab"):
        for power, row in enumerate(segment):
            cells = "".join(f"{f'{v:+.4f} ({_pi_fraction(v)})':>22}" for v in row)
            lines.append(f"  {letter}{power:<3}{cells}")

    home, ready = np.zeros(3), np.array(keyframes()["ready"])
    reach = tr.min_duration_cubic(home, ready, robot.velocity_limits, robot.acceleration_limits)
    lines.append(
        f"min-duration cubic home -> ready (computeTf, limits {robot.velocity_limits.tolist()} rad/s, "
        f"{robot.acceleration_limits.tolist()} rad/s^2): tf = {reach.duration:.4f} s"
    )

    speed = 2 * math.pi / tasks.CIRCLE_PERIOD
    blend = tasks.seed_blend_law()
    knots = ", ".join(f"{k:g}" for k in blend.knots)
    lines.append(
        f"parabolic blend ({tasks.BLEND_LAPS} laps, cruise {speed:.4f} rad/s, |beta_ddot| <= "
        f"{tasks.BLEND_ACCELERATION:.4f} rad/s^2): knots {knots} s"
    )
    for t in (2.5, 5.0, 10.0, 15.0, 17.5, 20.0):
        point = blend.at(t)
        lines.append(f"  beta({t:g}) = {point.q[0] / math.pi:.4f} pi, beta_dot = {point.qd[0]:.4f} rad/s")

    circle = tasks.seed_circle(robot)
    lines.append(
        f"circle: x_d(0) = {np.round(circle.at(0.0).q[:2], 4).tolist()}, "
        f"x_d(1.25 s) = {np.round(circle.at(1.25).q[:2], 4).tolist()} (counter-clockwise, z up)"
    )
    if out is not None:
        blended = tasks.seed_blend_circle(robot)
        figures = {
            "via_spline_joints.png": lambda p: plots.plot_positions(
                spline, p, title="via-point spline (seed figures 4-6)"
            ),
            "via_spline_derivatives.png": lambda p: plots.plot_derivatives(spline, p, title="via-point spline"),
            "reach_cubic.png": lambda p: plots.plot_derivatives(reach, p, title="min-duration cubic home -> ready"),
            "blend_beta.png": lambda p: plots.plot_path_parameter(
                blend, p, title="parabolic blend (seed figures 15-16)", acceleration_bound=tasks.BLEND_ACCELERATION
            ),
            "circle_path.png": lambda p: plots.plot_task_path(circle, p, title="circle (counter-clockwise)"),
            "blend_circle_task.png": lambda p: plots.plot_derivatives(blended, p, title="blended circle, task space"),
            "blend_circle_joints.png": lambda p: plots.plot_derivatives(
                tr.to_joint_space(blended, robot), p, title="blended circle, joint space (elbow down)"
            ),
        }
        for name, draw in figures.items():
            draw(out / name)
        lines.append(f"figures written to {out}/: " + ", ".join(figures))
    return "\n".join(lines)


def _cmd_trajectories(args: argparse.Namespace) -> int:
    print(trajectories_report(Puma(), None if args.no_plots else Path(args.out)))
    return 0


def run_comparison(args: argparse.Namespace) -> str:
    """Run the comparison selected by ``args``; write tables and figures to ``args.out``; return the table."""
    import puma_gym
    from puma_gym import compare
    from puma_gym.compare_plots import plot_episode, plot_overlay

    tasks = compare.check_names(args.tasks or list(puma_gym.ENV_IDS), puma_gym.ENV_IDS, "--tasks")
    policies = compare.check_names(
        args.policies or compare.default_policies(), compare.default_policies(), "--policies"
    )
    conditions = compare.check_names(args.conditions, compare.CONDITIONS, "--conditions")
    if args.episodes < 1 or not args.seeds:
        raise ValueError("--episodes must be >= 1 and --seeds must name at least one seed")
    if args.max_steps is not None and args.max_steps < 1:
        raise ValueError(f"--max-steps must be >= 1, got {args.max_steps}")
    if args.jobs < 1:
        raise ValueError(f"--jobs must be >= 1, got {args.jobs}")
    seeds = [seed + 1000 * k for seed in args.seeds for k in range(args.episodes)]
    runs = compare.runs_for(tasks, conditions, policies, seeds)
    if not runs:
        raise ValueError(f"none of the policies {policies} is for the tasks {tasks}")
    out = Path(args.out)
    episodes: dict[tuple[str, str, str], list] = {}
    progress = lambda items, total: _progress(items, "compare", total)  # noqa: E731
    for episode in compare.run_all(runs, args.max_steps, min(args.jobs, len(runs)), progress):
        episodes.setdefault((episode.task, episode.condition, episode.policy), []).append(episode)
    summaries = [compare.summarize(group) for group in episodes.values()]
    compare.write_tables(summaries, out)
    if not args.no_plots:
        for task in tasks:
            for condition in conditions:
                firsts = [episodes[(task, condition, p)][0] for p in policies if (task, condition, p) in episodes]
                if not firsts:
                    continue
                plot_overlay(firsts, out / f"{task}_{condition}_overlay.png")
                if condition == "nominal":
                    for episode in firsts:
                        plot_episode(episode, out / f"{task}_{condition}_{episode.policy}.png")
    if args.video:
        from puma_gym.video import record_rollout

        pairs = sorted({(t, p) for t, _, p, _ in runs})
        for task, policy in _progress(pairs, "video"):
            record_rollout(task, policy, out / f"{task}_{policy}.gif", seed=args.seeds[0], max_steps=args.max_steps)
    return compare.text_table(summaries) + f"\n\ntables and figures written to {out}/"


def _progress(items, description: str, total: int | None = None):
    """A progress bar on stderr (tqdm), quiet when stderr is not a terminal."""
    from tqdm import tqdm

    return tqdm(items, desc=description, total=total, unit="run", disable=not sys.stderr.isatty(), leave=False)


def plan_report(args: argparse.Namespace) -> str:
    """Durations of home -> goal by cubic, CasADi minimum time and path parameterisation (and toppra)."""
    from puma_gym.planning import fastest_feasible_cubic, min_time_point_to_point, time_optimal_path
    from puma_gym.planning.plots import plot_plan
    from puma_gym.trajectories import cubic, min_duration

    robot = Puma()
    named = keyframes()
    if args.start not in named or args.goal not in named:
        raise ValueError(f"--start and --goal must be one of {sorted(named)}")
    start, goal = np.array(named[args.start]), np.array(named[args.goal])
    margin = args.margin
    computetf = min_duration(start, goal, robot.velocity_limits, robot.acceleration_limits)
    fastest = fastest_feasible_cubic(robot, start, goal, torque_margin=margin)
    began = time.perf_counter()
    optimum = min_time_point_to_point(robot, start, goal, intervals=args.intervals, torque_margin=margin)
    optimum_wall = time.perf_counter() - began
    if not optimum.success:
        raise ValueError(f"the minimum-time problem failed: {optimum.status.name} ({optimum.message})")
    line = np.linspace(start, goal, 5)
    grid = 4 * args.intervals + 1
    began = time.perf_counter()
    topp = time_optimal_path(robot, line, gridpoints=grid, torque_margin=margin)
    topp_wall = time.perf_counter() - began
    # Wall time of each whole call (the first CasADi call of a session also builds its NLP).
    rows = [
        ("computeTf cubic (velocity and acceleration limits)", computetf, ""),
        (f"fastest cubic within {margin:.0%} of the torque limits and the velocity limits", fastest, ""),
        (
            f"CasADi minimum time, free path ({args.intervals} intervals)",
            optimum.duration,
            f"{optimum_wall:.3f} ({optimum.iterations} it.)",
        ),
        (
            f"straight joint line, CasADi path parameterisation ({grid} grid points)",
            topp.duration,
            f"{topp_wall:.3f} ({topp.iterations} it.)",
        ),
    ]
    toppra_result = _toppra_line(robot, line, grid, margin)
    if toppra_result is not None:
        rows.append(
            ("straight joint line, toppra (same path, grid and limits)", toppra_result[0], f"{toppra_result[1]:.3f}")
        )
    lines = [f"{args.start} -> {args.goal}: minimum-time motion from rest to rest (torque margin {margin})", ""]
    lines.append(f"  {'trajectory':<76} {'duration (s)':>12} {'vs optimum':>11} {'wall (s)':>10}")
    for name, duration, wall in rows:
        versus = "-" if duration == optimum.duration else f"{100 * (duration / optimum.duration - 1):+.1f} %"
        lines.append(f"  {name:<76} {duration:>12.4f} {versus:>11} {wall:>10}")
    if not args.no_plots:
        out = Path(args.out)
        title = (
            f"minimum time {args.start} -> {args.goal} ({optimum.duration:.3f} s) vs fastest cubic ({fastest:.3f} s)"
        )
        plot_plan(
            optimum, robot, out / "plan_min_time.png", margin=margin, compare=cubic(start, goal, fastest), title=title
        )
        plot_plan(topp, robot, out / "plan_straight_line.png", margin=margin, title="straight joint line, time optimal")
        lines += ["", f"figures written to {out}/: plan_min_time.png, plan_straight_line.png"]
    return "\n".join(lines)


def _toppra_line(robot: Puma, line: np.ndarray, grid: int, margin: float) -> tuple[float, float] | None:
    """toppra's duration and the time of its whole call on the same path, grid and limits; None without toppra."""
    from puma_gym.planning import JointPath
    from puma_gym.planning.toppra_reference import toppra_duration

    try:
        return toppra_duration(robot, JointPath(line), np.linspace(0.0, 1.0, grid), torque_margin=margin)
    except ImportError:
        return None


def _cmd_plan(args: argparse.Namespace) -> int:
    print(plan_report(args))
    return 0


def _cmd_train(args: argparse.Namespace) -> int:
    try:
        from puma_gym.baselines.training import TrainConfig, train
    except ImportError as error:
        hint = "pip install torch==2.13.0 && pip install -e '.[rl]'"
        raise ValueError(f"training needs the rl extra ({hint}): {error}") from None
    config = TrainConfig(
        env_id=args.env,
        base=args.base,
        friction=args.friction,
        timesteps=args.timesteps,
        seed=args.seed,
        scale=args.scale,
        action_repeat=args.action_repeat,
        eval_every=args.eval_every,
        out=args.out,
        progress_bar=not args.no_progress,
    )
    result = train(config)
    best, untrained = result["best"], result["untrained"]
    print(f"{config.run_name}: {config.timesteps} agent steps in {result['minutes']:.1f} min")
    print(f"  untrained (= the base): RMS error {1e3 * untrained['rms_error']:.3f} mm")
    print(f"  best, at step {best['steps']}: RMS error {1e3 * best['rms_error']:.3f} mm, reward {best['reward']:.4f}")
    print(f"  model {result['model']} (+ sidecar .json), learning curve {result['learning_curve']}")
    return 0


def _cmd_compare(args: argparse.Namespace) -> int:
    print(run_comparison(args))
    return 0


def _cmd_robot(args: argparse.Namespace) -> int:
    robot = Puma(args.model) if args.model else Puma()
    print(robot_report(robot))
    return 0


def build_parser() -> argparse.ArgumentParser:
    parser = argparse.ArgumentParser(prog="puma-gym", description=__doc__)
    commands = parser.add_subparsers(dest="command", required=True)
    robot = commands.add_parser("robot", help="print pose, Jacobian, gravity and singularity measures")
    robot.add_argument("--model", default=None, help="an MJCF file with the Puma names (default: bundled)")
    robot.set_defaults(run=_cmd_robot)
    trajectories = commands.add_parser(
        "trajectories", help="print the seed's references (Table 2, blend) and plot them"
    )
    trajectories.add_argument("--out", default="out/trajectories", help="folder for the PNG figures")
    trajectories.add_argument("--no-plots", action="store_true", help="only print")
    trajectories.set_defaults(run=_cmd_trajectories)

    compare = commands.add_parser(
        "compare", help="run every policy on every task (nominal and with friction); table and figures"
    )
    compare.add_argument("--tasks", nargs="+", default=None, help="env ids (default: all of puma_gym.ENV_IDS)")
    compare.add_argument("--policies", nargs="+", default=None, help="policy names (default: all registered)")
    compare.add_argument("--conditions", nargs="+", default=["nominal", "friction"], help="nominal and/or friction")
    compare.add_argument("--seeds", nargs="+", type=int, default=[0, 1, 2], help="reset seeds")
    compare.add_argument("--episodes", type=int, default=1, help="episodes per seed (seeds s, s + 1000, ...)")
    compare.add_argument("--max-steps", type=int, default=None, help="cut every episode after this many steps")
    compare.add_argument("--out", default="out/compare", help="folder for comparison.csv/.md and the figures")
    compare.add_argument("--jobs", type=int, default=min(2, os.cpu_count() or 1), help="processes for the rollouts")
    compare.add_argument("--no-plots", action="store_true", help="only the tables")
    compare.add_argument("--video", action="store_true", help="also write a GIF per task and policy (first seed)")
    compare.set_defaults(run=_cmd_compare)

    train = commands.add_parser("train", help="train a residual (or from-scratch) SAC agent (needs the rl extra)")
    train.add_argument("--env", default="PumaCircle-v0", help="env id")
    train.add_argument("--base", default="task_pd", help="base policy name, or 'none' for SAC from scratch")
    train.add_argument("--friction", action="store_true", help="train with the joint friction on")
    train.add_argument("--timesteps", type=int, default=100_000, help="agent steps")
    train.add_argument("--seed", type=int, default=0)
    train.add_argument(
        "--scale",
        type=float,
        default=None,
        help="action bound, fraction of the torque limits (0.2; 1 with --base none)",
    )
    train.add_argument("--action-repeat", type=int, default=10, help="control steps per agent step")
    train.add_argument("--eval-every", type=int, default=5_000, help="agent steps between evaluations")
    train.add_argument("--out", default="runs/residual", help="folder for the model, sidecar and learning curve")
    train.add_argument("--no-progress", action="store_true", help="no progress bar")
    train.set_defaults(run=_cmd_train)

    plan = commands.add_parser("plan", help="time-optimal home -> ready: cubic vs CasADi vs toppra, and plots")
    plan.add_argument("--start", default="home", help="named start configuration (home, ready)")
    plan.add_argument("--goal", default="ready", help="named goal configuration (home, ready)")
    plan.add_argument("--intervals", type=int, default=100, help="shooting intervals of the minimum-time problem")
    plan.add_argument("--margin", type=float, default=0.95, help="fraction of the torque limits to plan within")
    plan.add_argument("--out", default="out/plan", help="folder for the figures")
    plan.add_argument("--no-plots", action="store_true", help="only print")
    plan.set_defaults(run=_cmd_plan)
    return parser


def main(argv: Sequence[str] | None = None) -> int:
    args = build_parser().parse_args(argv)
    try:
        return args.run(args)
    except ValueError as error:  # bad input: report it like argparse does, without a traceback
        print(f"puma-gym {args.command}: error: {error}", file=sys.stderr)
        return 2


if __name__ == "__main__":
    sys.exit(main())
