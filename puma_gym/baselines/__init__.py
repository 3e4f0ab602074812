"""Baselines: the registered policies (analytic controllers and bundled learned ones) by name.

``make_policy(name, env)`` builds one; ``POLICIES`` lists them. Importing this package imports
neither CasADi, SciPy nor torch. The planners live in ``puma_gym.planning``; their names are
also reachable here, imported on first use.
"""

from importlib import import_module
from typing import Any

from puma_gym.baselines.policies import ControllerPolicy
from puma_gym.baselines.protocol import Policy, TorquePolicy
from puma_gym.baselines.registry import POLICIES, PRETRAINED, PolicySpec, make_policy, nominal_robot
from puma_gym.controllers import ComputedTorque, Controller, JointPD, OperationalSpace, TaskPD

_PLANNING = (
    "PathOptions",
    "PathPlanResult",
    "PlanResult",
    "PlanStatus",
    "PointToPointOptions",
    "PointToPointPlanner",
    "fastest_feasible_cubic",
    "min_time_point_to_point",
    "time_optimal_path",
)


def __getattr__(name: str) -> Any:
    # A lazy alias: `from puma_gym.baselines import min_time_point_to_point` imports the planners
    # (CasADi, SciPy) only when asked for.
    if name in _PLANNING:
        return getattr(import_module("puma_gym.planning"), name)
    raise AttributeError(f"module {__name__!r} has no attribute {name!r}")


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
    *_PLANNING,
]
