"""What an env measures after a step, written once for one arm and for a batch of arms.

Every quantity is a list of three components (a joint's, or x, z, alpha): Python floats for one
arm (``formulas.MATH``: the single env's step works on plain floats, which small numpy arrays
cannot beat), arrays of shape (n,) for n arms (``formulas.NUMPY``). The functions here take the
backend ``ops`` and serve both, so ``PumaEnv`` and ``PumaVectorEnv`` share every line of it.
"""

from __future__ import annotations

from typing import NamedTuple

from puma_gym import formulas
from puma_gym.formulas import Scalar, Triple
from puma_gym.parameters import PumaParameters
from puma_gym.trajectories import JOINT, Space

Reference = tuple[Triple, Triple, Triple]  # position, velocity, acceleration


class Measurement(NamedTuple):
    """The state after a step and the references at its time.

    Attributes:
        time: s.
        q, qd: joint angles and velocities, rad and rad/s.
        x, xd: the tool pose (x, z, alpha) and its rate, m m rad and m/s m/s rad/s.
        joint_reference, task_reference: (position, velocity, acceleration) of each reference.
        reference: the position reference of the task's error space (joint or task).
        error, error_rate: actual minus reference in that space.
    """

    time: Scalar
    q: Triple
    qd: Triple
    x: Triple
    xd: Triple
    joint_reference: Reference
    task_reference: Reference
    reference: Triple
    error: Triple
    error_rate: Triple


def tool_state(params: PumaParameters, q: Triple, qd: Triple, ops) -> tuple[Triple, Triple]:
    """The tool pose (x, z, alpha) at ``q`` and its rate J(q) qd, from the analytic kinematics
    (``formulas``, tested against MuJoCo's sites and ``mj_jacSite``): one evaluation serves one arm
    or a batch, and needs no MuJoCo position stage after the step."""
    return formulas.tool_pose_and_rate(params, q, qd, ops)


def measure(
    time: Scalar,
    q: Triple,
    qd: Triple,
    x: Triple,
    xd: Triple,
    references: tuple[Reference, Reference],
    error_space: Space,
) -> Measurement:
    """The ``Measurement`` of a state given its references (joint, task) and the task's error space."""
    joint_reference, task_reference = references
    if error_space is JOINT:
        (reference, rate, _), actual, actual_rate = joint_reference, q, qd
    else:
        (reference, rate, _), actual, actual_rate = task_reference, x, xd
    error = [actual[0] - reference[0], actual[1] - reference[1], actual[2] - reference[2]]
    error_rate = [actual_rate[0] - rate[0], actual_rate[1] - rate[1], actual_rate[2] - rate[2]]
    return Measurement(time, q, qd, x, xd, joint_reference, task_reference, reference, error, error_rate)


def with_noise(state: Measurement, noise: Triple, params: PumaParameters, error_space: Space, ops) -> Measurement:
    """What a policy sees: ``state`` with ``noise`` (6 components: q's, then qd's) added to q and qd,
    and the tool pose, its rate and the errors computed from the noisy joints (the state itself is untouched)."""
    q = [state.q[0] + noise[0], state.q[1] + noise[1], state.q[2] + noise[2]]
    qd = [state.qd[0] + noise[3], state.qd[1] + noise[4], state.qd[2] + noise[5]]
    x, xd = tool_state(params, q, qd, ops)
    return measure(state.time, q, qd, x, xd, (state.joint_reference, state.task_reference), error_space)
