"""The study's one table of the mismatch axes: the grid each is scored along and the range the learned
policy is trained across (each axis from its grid's least to its greatest value, all at once)."""

from __future__ import annotations

# Scored along each axis with every other axis at its nominal value (the grid's first entry).
GRID: dict[str, list[float]] = {
    "friction_scale": [0.0, 0.5, 1.0, 1.5, 2.0, 3.0],  # times the documented viscous + Coulomb joint friction
    "friction_shape": [0.0, 0.5, 1.0, 1.5, 2.0, 3.0],  # times the documented velocity-squared and cubic friction
    "payload": [0.0, 1.0, 2.0, 3.0, 4.0, 5.0],  # kg at the tool
    # The motors deliver this fraction of their limits: the test references need about 0.3-0.4 of them
    # (mostly to hold the arm against gravity), so the grid is finer there.
    "torque_limit_scale": [1.0, 0.7, 0.5, 0.4, 0.35, 0.3],
    "action_delay": [0, 1, 2, 3, 4, 5],  # control steps of 2 ms between an action and the motors
    "observation_noise": [0.0, 1e-4, 2e-4, 5e-4, 1e-3],  # std on q (rad) and qd (rad/s)
}
NOMINAL = {axis: values[0] for axis, values in GRID.items()}
LABELS = {
    "friction_scale": "joint friction, viscous + Coulomb [x documented]",
    "friction_shape": "joint friction, velocity-squared + cubic [x documented]",
    "payload": "payload [kg]",
    "torque_limit_scale": "motor strength [x nominal torque limits]",
    "action_delay": "action delay [control steps of 2 ms]",
    "observation_noise": "observation noise std [rad, rad/s]",
}
# What the learned policy trains across: each episode's plant drawn from every axis's range at once.
TRAINING_RANGES: dict[str, tuple[float, float]] = {axis: (min(v), max(v)) for axis, v in GRID.items()}


def conditions(axes: list[str] | None = None, points: int | None = None) -> dict[str, dict[str, float]]:
    """{label: env kwargs} of the grid's points: the nominal plant once, then each of ``axes`` (None:
    all) at its other values (with ``points``, its first ``points`` values only)."""
    unknown = sorted(set(axes or ()) - set(GRID))
    if unknown:
        raise ValueError(f"axes must be among {list(GRID)}, got {unknown}")
    if points is not None and points < 2:
        raise ValueError(f"points must be at least 2 (the nominal value and one more), got {points}")
    out: dict[str, dict[str, float]] = {"nominal": {}}
    for axis in axes or GRID:
        for value in GRID[axis][1:points]:
            out[f"{axis}={value:g}"] = {axis: value}
    return out
