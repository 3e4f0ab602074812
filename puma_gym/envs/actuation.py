"""What reaches the motors: the action of ``action_delay`` control steps ago, saturated at the
weaker motors' limit. One implementation for one arm and for a batch (``PumaEnv`` is a batch of one)."""

from __future__ import annotations

import numpy as np


class MotorQueue:
    """The actions in flight to the motors of ``count`` arms, and the motors' saturation.

    Args:
        count: arms.
        delay: control steps between an action and the motors (0: none). The motors are off
            (zero torque) until the first action arrives.
        limit_scale: the fraction of the torque limits the motors deliver, in (0, 1].
    """

    def __init__(self, count: int, delay: int, limit_scale: float) -> None:
        self.delay, self.limit_scale = delay, limit_scale
        self.passthrough = delay == 0 and limit_scale == 1.0  # the action is the command
        self._queue = np.zeros((count, max(1, delay), 3))  # each arm's actions in flight, a ring
        self._head = np.zeros(count, dtype=np.int64)  # each arm's oldest action

    def reset(self, arms: np.ndarray) -> None:
        """Empty the queues of ``arms`` (a mask or indices): their motors are off until the first action arrives."""
        self._queue[arms], self._head[arms] = 0.0, 0

    def command(self, actions: np.ndarray, arms: np.ndarray) -> np.ndarray:
        """What reaches the motors of ``arms`` (n,) bool this step, for actions (n, 3) in [-1, 1];
        the other rows are returned as given (they do not step)."""
        if self.delay:
            stepping = np.flatnonzero(arms)
            every = np.arange(len(actions))
            queued = self._queue[every, self._head]
            self._queue[stepping, self._head[stepping]] = actions[stepping]
            self._head[stepping] = (self._head[stepping] + 1) % self.delay
            actions = np.where(arms[:, None], queued, actions)
        if self.limit_scale != 1.0:
            actions = np.clip(actions, -self.limit_scale, self.limit_scale)
        return actions
