"""``puma-gym trajectories``: the course's part B and C references, printed and plotted."""

from __future__ import annotations

import math
from dataclasses import dataclass
from fractions import Fraction
from pathlib import Path

import numpy as np

from puma_gym.config import option
from puma_gym.models import keyframes
from puma_gym.robot import Puma
from puma_gym.trajectories import course, plots
from puma_gym.trajectories.base import JOINT
from puma_gym.trajectories.joint_space import to_joint_space
from puma_gym.trajectories.polynomial import cubic_via, min_duration_cubic


@dataclass
class TrajectoriesConfig:
    """What ``puma-gym trajectories`` takes."""

    out: str = option("out/trajectories", "folder for the PNG figures")
    plots: bool = option(True, "only print")


def _pi_fraction(value: float) -> str:
    """``value`` as a fraction of pi when it is one (within round-off), else as a decimal."""
    fraction = Fraction(value / math.pi).limit_denominator(1000)
    if abs(float(fraction) * math.pi - value) > 1e-12:
        return f"{value:+.6f}"
    if fraction == 0:
        return "0"
    numerator = {1: "", -1: "-"}.get(fraction.numerator, str(fraction.numerator))
    return f"{numerator}pi" + (f"/{fraction.denominator}" if fraction.denominator != 1 else "")


def trajectories_report(config: TrajectoriesConfig) -> str:
    """The course's part B and C references: Table 2, computeTf, the blend's key values; figures to ``config.out``."""
    robot = Puma()
    out = Path(config.out) if config.plots else None

    spline = cubic_via(course.VIA_POINTS, course.VIA_TIMES)
    points = ", ".join("(" + ", ".join(_pi_fraction(v) for v in p) + ")" for p in course.VIA_POINTS)
    lines = [f"via-point spline (the course's Table 2): points {points}"]
    lines.append(f"  at t = {course.VIA_TIMES} s; rows a0..a3 (first segment) and b0..b3 (second), rad and s")
    lines.append(f"  {'':4}" + "".join(f"{name:>22}" for name in JOINT.coordinates))
    for segment, letter in zip(spline.coefficients, "ab"):
        for power, row in enumerate(segment):
            cells = "".join(f"{f'{v:+.4f} ({_pi_fraction(v)})':>22}" for v in row)
            lines.append(f"  {letter}{power:<3}{cells}")

    home, ready = np.zeros(3), np.array(keyframes()["ready"])
    reach = min_duration_cubic(home, ready, robot.velocity_limits, robot.acceleration_limits)
    lines.append(
        f"min-duration cubic home -> ready (computeTf, limits {robot.velocity_limits.tolist()} rad/s, "
        f"{robot.acceleration_limits.tolist()} rad/s^2): tf = {reach.duration:.4f} s"
    )

    speed = 2 * math.pi / course.CIRCLE_PERIOD
    blend = course.course_blend_law()
    knots = ", ".join(f"{k:g}" for k in blend.knots)
    lines.append(
        f"parabolic blend ({course.BLEND_LAPS} laps, cruise {speed:.4f} rad/s, |beta_ddot| <= "
        f"{course.BLEND_ACCELERATION:.4f} rad/s^2): knots {knots} s"
    )
    for t in (2.5, 5.0, 10.0, 15.0, 17.5, 20.0):
        point = blend.at(t)
        lines.append(f"  beta({t:g}) = {point.q[0] / math.pi:.4f} pi, beta_dot = {point.qd[0]:.4f} rad/s")

    circle = course.course_circle(robot)
    lines.append(
        f"circle: x_d(0) = {np.round(circle.at(0.0).q[:2], 4).tolist()}, "
        f"x_d(1.25 s) = {np.round(circle.at(1.25).q[:2], 4).tolist()} (counter-clockwise, z up)"
    )
    if out is not None:
        blended = course.course_blend_circle(robot)
        figures = {
            "via_spline_joints.png": lambda p: plots.plot_positions(
                spline, p, title="via-point spline (course figures 4-6)"
            ),
            "via_spline_derivatives.png": lambda p: plots.plot_derivatives(spline, p, title="via-point spline"),
            "reach_cubic.png": lambda p: plots.plot_derivatives(reach, p, title="min-duration cubic home -> ready"),
            "blend_beta.png": lambda p: plots.plot_path_parameter(
                blend, p, title="parabolic blend (course figures 15-16)", acceleration_bound=course.BLEND_ACCELERATION
            ),
            "circle_path.png": lambda p: plots.plot_task_path(circle, p, title="circle (counter-clockwise)"),
            "blend_circle_task.png": lambda p: plots.plot_derivatives(blended, p, title="blended circle, task space"),
            "blend_circle_joints.png": lambda p: plots.plot_derivatives(
                to_joint_space(blended, robot), p, title="blended circle, joint space (elbow down)"
            ),
        }
        for name, draw in figures.items():
            draw(out / name)
        lines.append(f"figures written to {out}/: " + ", ".join(figures))
    return "\n".join(lines)
