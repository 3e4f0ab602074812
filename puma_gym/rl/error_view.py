"""The error as a residual agent can resolve it: magnified, beside the env's observation.

A tracking task's observation holds the error e (m, m, rad on the circle; rad on reach) and its
rate, in the task's units, among poses and angles of order one; the minimum-time task's holds q
and the goal, whose difference e = q - goal (rad), with qd its rate, is what its last approach
must bring to the goal band. What is left of the error under
``osc`` is a tenth of a millimetre: 1e-4 of the inputs the agent's networks read, which they cannot
tell from zero. With ``error_gain`` g the agent also observes g e and g edot (g = 1000: mm, mrad,
mm/s, mrad/s), clipped to +-``ERROR_VIEW_BOUND`` (the start transient and a diverging arm saturate;
their raw values stay in the observation): 6 more entries after the env's (and the disturbance's).
Nothing is learned or estimated here, only a change of unit.
"""

from __future__ import annotations

import numpy as np

from puma_gym.tasks.observation import (
    GOAL_OBSERVATION_SIZE,
    GOAL_OBSERVATION_SLICES,
    OBSERVATION_SIZE,
    OBSERVATION_SLICES,
)
from puma_gym.validation import is_real

ERROR_VIEW_SIZE = 6  # the error (3) and its rate (3)
ERROR_VIEW_BOUND = 50.0  # the magnified entries are clipped to +-this
ERROR_GAIN_RANGE = (1.0, 1e6)  # accepted gains (1: the raw error again, 1e6: micrometres)
# The error and its rate are adjacent blocks of the tracking observation.
_ERROR = slice(OBSERVATION_SLICES["error"].start, OBSERVATION_SLICES["error_rate"].stop)
_Q, _QD, _GOAL = (GOAL_OBSERVATION_SLICES[name] for name in ("q", "qd", "goal"))


def check_error_gain(gain: object, observation_size: int | None = None) -> float | None:
    """``gain`` as a float (None: no view), refused unless in ``ERROR_GAIN_RANGE`` and, given its
    ``observation_size``, the observation is a puma_gym task's (a tracking or the minimum-time task's)."""
    if gain is None:
        return None
    low, high = ERROR_GAIN_RANGE
    if not (is_real(gain) and low <= float(gain) <= high):
        raise ValueError(f"error_gain must be a number in [{low:g}, {high:g}] (or None), got {gain!r}")
    if observation_size is not None and observation_size not in (OBSERVATION_SIZE, GOAL_OBSERVATION_SIZE):
        raise ValueError(
            f"error_gain needs a puma_gym task's observation ({OBSERVATION_SIZE} or {GOAL_OBSERVATION_SIZE} "
            f"entries), got {observation_size}"
        )
    return float(gain)


def magnified_error(observation: np.ndarray, gain: float) -> np.ndarray:
    """(..., 6): the error and its rate of each ``observation`` times ``gain``, clipped to
    +-``ERROR_VIEW_BOUND``, float64: a tracking task's (..., 37) error and error rate, the
    minimum-time task's (..., 16) q - goal and qd."""
    values = np.asarray(observation, dtype=np.float64)
    if values.shape[-1] == GOAL_OBSERVATION_SIZE:
        q, goal = values[..., _Q], values[..., _GOAL]
        values = np.concatenate([q - goal, values[..., _QD]], axis=-1)
    else:
        values = values[..., _ERROR]
    return np.clip(gain * values, -ERROR_VIEW_BOUND, ERROR_VIEW_BOUND)
