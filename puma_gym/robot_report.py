"""``puma-gym robot``: the analytic model at the named configurations and the course's singularity check."""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from puma_gym.config import option
from puma_gym.models import keyframes
from puma_gym.robot import Puma


@dataclass
class RobotConfig:
    """What ``puma-gym robot`` takes."""

    model: str | None = option(None, "an MJCF file with the Puma names (default: bundled)")


# The three configurations of the course report's singularity question (section 1.5).
SEED_SINGULARITY_CONFIGURATIONS = {
    "(0, 0, -pi/2)": (0.0, 0.0, -math.pi / 2),
    "(-pi/2, pi/3, 0.1)": (-math.pi / 2, math.pi / 3, 0.1),
    "(-pi/2, pi/2, 0)": (-math.pi / 2, math.pi / 2, 0.0),
}


def _matrix(array: np.ndarray, indent: str = "    ") -> str:
    return "\n".join(indent + " ".join(f"{v:+9.4f}" for v in row) for row in np.atleast_2d(array))


def robot_report(config: RobotConfig) -> str:
    """The analytic model at the named configurations and the course's singularity check."""
    robot = Puma(config.model) if config.model else Puma()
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
