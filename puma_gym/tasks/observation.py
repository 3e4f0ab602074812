"""The observations puma_gym envs return: their blocks, and each entry's name and unit.

A tracking task (reach, circle) returns the 37 entries of ``OBSERVATION_BLOCKS``, references
included; the minimum-time task returns the 16 of ``GOAL_OBSERVATION_BLOCKS`` (no reference: the
policy decides how to get to the goal). Policies read their inputs by block
(``OBSERVATION_SLICES``, ``GOAL_OBSERVATION_SLICES``); the docs tables are generated from the rows
here, and the tests compute every entry by its name independently of the env.
"""

from __future__ import annotations

import numpy as np

from puma_gym.trajectories import Space

OBSERVATION_BLOCKS = (
    ("q", 3),  # joint angles, rad
    ("qd", 3),  # joint velocities, rad/s
    ("x", 3),  # tool pose (x, z, alpha), m m rad
    ("xd", 3),  # tool pose velocity, m/s m/s rad/s
    ("joint_reference", 9),  # q_ref, qd_ref, qdd_ref
    ("task_reference", 9),  # x_ref, xd_ref, xdd_ref
    ("error", 3),  # tracking error in the task's own space
    ("error_rate", 3),
    ("time_remaining", 1),  # s
)
GOAL_OBSERVATION_BLOCKS = (
    ("q", 3),  # joint angles, rad
    ("qd", 3),  # joint velocities, rad/s
    ("goal", 3),  # the goal's joint angles, rad
    ("x", 3),  # tool pose (x, z, alpha), m m rad
    ("goal_pose", 3),  # the tool pose at the goal, m m rad
    ("time_elapsed", 1),  # s since the reset
)


def _slices(blocks: tuple[tuple[str, int], ...]) -> dict[str, slice]:
    starts = np.cumsum([0] + [size for _, size in blocks]).tolist()
    return {name: slice(start, start + size) for (name, size), start in zip(blocks, starts)}


OBSERVATION_SIZE = sum(size for _, size in OBSERVATION_BLOCKS)
OBSERVATION_SLICES = _slices(OBSERVATION_BLOCKS)
GOAL_OBSERVATION_SIZE = sum(size for _, size in GOAL_OBSERVATION_BLOCKS)
GOAL_OBSERVATION_SLICES = _slices(GOAL_OBSERVATION_BLOCKS)

# The documented entries (description, name, unit).
_JOINTS, _TASK = ("shoulder", "elbow", "wrist"), (("x", "tool x"), ("z", "tool z"), ("alpha", "hand angle"))
_JOINT_STATE_ROWS = [(f"{j} angle", f"q_{j}", "rad") for j in _JOINTS] + [
    (f"{j} velocity", f"qd_{j}", "rad/s") for j in _JOINTS
]
_POSE_ROWS = [
    ("tool x", "tool_x", "m"),
    ("tool z", "tool_z", "m"),
    ("hand angle alpha = q1 + q2 + q3", "tool_alpha", "rad"),
]
_STATE_ROWS = (
    _JOINT_STATE_ROWS
    + _POSE_ROWS
    + [("tool x velocity", "tool_vx", "m/s"), ("tool z velocity", "tool_vz", "m/s")]
    + [("hand angular velocity", "tool_valpha", "rad/s")]
    + [(f"reference {j} angle", f"ref_q_{j}", "rad") for j in _JOINTS]
    + [(f"reference {j} velocity", f"ref_qd_{j}", "rad/s") for j in _JOINTS]
    + [(f"reference {j} acceleration", f"ref_qdd_{j}", "rad/s^2") for j in _JOINTS]
    + [
        ("reference tool x", "ref_x", "m"),
        ("reference tool z", "ref_z", "m"),
        ("reference hand angle", "ref_alpha", "rad"),
    ]
    + [("reference tool x velocity", "ref_vx", "m/s"), ("reference tool z velocity", "ref_vz", "m/s")]
    + [("reference hand angular velocity", "ref_valpha", "rad/s")]
    + [("reference tool x acceleration", "ref_ax", "m/s^2"), ("reference tool z acceleration", "ref_az", "m/s^2")]
    + [("reference hand angular acceleration", "ref_aalpha", "rad/s^2")]
)
_ERROR_ROWS = {
    "joint": [(f"{j} error q - q_ref", f"err_{j}", "rad") for j in _JOINTS]
    + [(f"{j} velocity error qd - qd_ref", f"err_rate_{j}", "rad/s") for j in _JOINTS],
    "task": [(f"{label} error x - x_ref", f"err_{c}", "rad" if c == "alpha" else "m") for c, label in _TASK]
    + [(f"{label} velocity error", f"err_rate_{c}", "rad/s" if c == "alpha" else "m/s") for c, label in _TASK],
}


_GOAL_ROWS = (
    _JOINT_STATE_ROWS
    + [(f"goal {j} angle", f"goal_q_{j}", "rad") for j in _JOINTS]
    + _POSE_ROWS
    + [("goal tool x", "goal_x", "m"), ("goal tool z", "goal_z", "m"), ("goal hand angle", "goal_alpha", "rad")]
    + [("time since the reset", "time_elapsed", "s")]
)


def observation_rows(error_space: Space) -> list[tuple[str, str, str]]:
    """(description, name, unit) of every entry, in order, for a task whose error is in ``error_space``."""
    rows = [*_STATE_ROWS, *_ERROR_ROWS[error_space.name], ("time left in the episode", "time_remaining", "s")]
    assert len(rows) == OBSERVATION_SIZE
    return rows


def goal_observation_rows() -> list[tuple[str, str, str]]:
    """(description, name, unit) of every entry of the minimum-time task's observation, in order."""
    assert len(_GOAL_ROWS) == GOAL_OBSERVATION_SIZE
    return list(_GOAL_ROWS)
