"""The start transient of a tracking episode, which the figures that compare policies leave out."""

from __future__ import annotations

import numpy as np

# s: the start transient a tracking episode's RMS after the start leaves out (compare's
# ``rms_after_start``, the training score). Every tracking episode starts with the references'
# first step ahead of the arm at rest, and every policy pays the same transient for it (osc's
# whole-episode RMS on the nominal circle is 0.48 mm, 0.017 mm after it): what differs between
# policies, e.g. what an unmodelled friction costs, is measured after it.
START_TRANSIENT = 0.2


def after_start(time: np.ndarray | float) -> np.ndarray | bool:
    """Whether a step at ``time`` (s, info["time"]) is after ``START_TRANSIENT``. MuJoCo's clock
    is a sum of physics steps, so the step at 0.2 s may read 0.2 + 3e-17: 1e-9 s absorbs that
    round-off, and the step at the boundary is the transient's, whatever its last bit."""
    return np.asarray(time) > START_TRANSIENT + 1e-9
