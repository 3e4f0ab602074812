"""Baselines: the registered policies (analytic controllers, planning policies and bundled learned ones) by name.

``make_policy(name, env)`` builds one; ``POLICIES`` lists them; ``register_policy`` adds a user's
own (``unregister_policy`` removes it). Importing this package imports neither CasADi, SciPy nor
torch. The planners are ``puma_gym.planning``'s; the learned policies' code and models are the rl
extra's (``puma_gym.rl``), built through their entries here when the extra is installed.
"""

from puma_gym.baselines.policies import ControllerPolicy
from puma_gym.baselines.protocol import Policy, TorquePolicy
from puma_gym.baselines.registry import (
    POLICIES,
    POLICY_OBJECTIVES,
    PolicySpec,
    make_policy,
    nominal_robot,
    register_policy,
    unregister_policy,
)
from puma_gym.controllers import ComputedTorque, Controller, JointPD, OperationalSpace, TaskPD

__all__ = [
    "POLICIES",
    "POLICY_OBJECTIVES",
    "ComputedTorque",
    "Controller",
    "ControllerPolicy",
    "JointPD",
    "OperationalSpace",
    "Policy",
    "PolicySpec",
    "TaskPD",
    "TorquePolicy",
    "make_policy",
    "nominal_robot",
    "register_policy",
    "unregister_policy",
]
