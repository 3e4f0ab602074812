"""Baselines: the registered policies (analytic controllers and bundled learned ones) by name.

``make_policy(name, env)`` builds one; ``POLICIES`` lists them. Importing this package imports
neither CasADi, SciPy nor torch. The planners are ``puma_gym.planning``'s.
"""

from puma_gym.baselines.policies import ControllerPolicy
from puma_gym.baselines.protocol import Policy, TorquePolicy
from puma_gym.baselines.registry import POLICIES, PRETRAINED, PolicySpec, make_policy, nominal_robot
from puma_gym.controllers import ComputedTorque, Controller, JointPD, OperationalSpace, TaskPD

__all__ = [
    "POLICIES",
    "PRETRAINED",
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
]
