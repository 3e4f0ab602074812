"""The registered policies by name (``POLICIES``, ``make_policy``), the bundled learned ones among them.

``POLICIES`` is a table a user extends without editing the package, as Gymnasium's ``register``
is for envs: ``register_policy(name, factory, ...)`` adds a policy that ``make_policy``, the
comparison and the sweeps then run like the bundled ones; ``unregister_policy`` removes it.
Importing this module imports neither CasADi, SciPy nor torch. The bundled learned policies are the
rl extra's (``puma_gym.rl``): their entries here name what builds them as "module:function" strings
(``LazyFunction``), imported when one is built, so the core never imports that package.
"""

from __future__ import annotations

import functools
import re
from collections.abc import Callable, Iterable
from dataclasses import dataclass
from importlib import import_module
from importlib.util import find_spec
from typing import Any

import gymnasium as gym
import numpy as np

from puma_gym.baselines import goal_policies
from puma_gym.baselines.adaptive import AdaptiveFriction
from puma_gym.baselines.adaptive_planning import ESTIMATE_STEPS, AdaptivePlanPolicy
from puma_gym.baselines.goal_policies import GoalPolicy, MotionBuilder
from puma_gym.baselines.policies import ControllerPolicy
from puma_gym.baselines.protocol import Policy
from puma_gym.controllers import ComputedTorque, Controller, JointPD, OperationalSpace, TaskPD
from puma_gym.envs.arm_config import ArmConfig
from puma_gym.envs.env import PumaEnv
from puma_gym.registration import REGISTRATIONS
from puma_gym.robot import Puma
from puma_gym.tasks import MIN_TIME, TRACKING
from puma_gym.tasks.objectives import OBJECTIVES, Objective

# The package extras a policy can need beyond the core: (a module it brings, how to install it).
EXTRAS = {"rl": ("stable_baselines3", 'pip install -e ".[rl]"')}


def extra_installed(extra: str) -> bool:
    """Whether the extra ``extra`` (a key of ``EXTRAS``) is installed here: its module can be found."""
    return find_spec(EXTRAS[extra][0]) is not None


@dataclass(frozen=True)
class LazyFunction:
    """The function ``target`` ("package.module:function"), imported when first called, and called with
    ``args`` before the caller's own: how the core names what a package above it (the rl extra) does."""

    target: str
    args: tuple[Any, ...] = ()

    def __call__(self, *more: Any) -> Any:
        module, name = self.target.split(":")
        return getattr(import_module(module), name)(*self.args, *more)


# The tracking ids whose error is in task space: where a residual trained on the task-space bank runs.
TASK_SPACE_TRACKING = tuple(
    env_id for env_id, r in REGISTRATIONS.items() if r.error_space == "task" and not r.objective.arrives
)


def acts_on(objective: str, task: str | Objective) -> bool:
    """Whether a policy of ``objective`` (a name of ``POLICY_OBJECTIVES``) reads the observation of
    ``task`` (a registered id, or its objective): its objective is that one, or one of your own built
    on it (a subclass)."""
    task_objective = REGISTRATIONS[task].objective if isinstance(task, str) else task
    return isinstance(task_objective, type(OBJECTIVES[objective]))


@dataclass(frozen=True)
class PolicySpec:
    """A registered policy: how to build it for an env, what it is, and the tasks it is for.

    ``objective``: the tasks' objective it acts on (``TRACKING``: the reference in the
    observation; ``MIN_TIME``: the goal). ``tasks`` narrows it to some env ids (None: every id of
    its objective); ``available`` says whether it can be built here (a learned policy needs the
    ``rl`` extra and its model file); ``extra`` names the package extra it needs (a key of ``EXTRAS``;
    None: the core alone).
    """

    build: Callable[[gym.Env], Policy]
    description: str
    tasks: tuple[str, ...] | None = None
    available: Callable[[], bool] = lambda: True
    objective: str = TRACKING
    extra: str | None = None
    # Whether ``build(env, model=...)`` takes a declared model (``declared_model.DeclaredModel``).
    declares_model: bool = False
    # The model of the plant it is built on, as the scorecard records it: "nominal" (the model file
    # without friction or payload), "plant" (the episode's own: an oracle), None (a learned policy).
    model: str | None = "nominal"
    # Whether the quick overview of ``puma-gym compare`` runs it: False for a policy that solves an
    # optimisation at every control step (its rows come with --policies, evaluate and the sweeps).
    quick: bool = True

    def why_unavailable(self) -> str | None:
        """Why it cannot be built here, in a few words (None: it can)."""
        if self.available():
            return None
        if self.extra is not None and not extra_installed(self.extra):
            return f"the {self.extra} extra is not installed ({EXTRAS[self.extra][1]})"
        return "its model file is missing" if self.extra is not None else "its available() is false"

    def runs_on(self, env_id: str) -> bool:
        """Whether this policy is for the registered id ``env_id``."""
        return acts_on(self.objective, env_id) and (self.tasks is None or env_id in self.tasks)


def unwrapped_puma(env: gym.Env) -> PumaEnv:
    """The ``PumaEnv`` under ``env``'s wrappers; a ValueError for another env."""
    unwrapped = env.unwrapped
    if not isinstance(unwrapped, PumaEnv):
        raise ValueError(f"env must be a puma_gym env, got {type(unwrapped).__name__}")
    return unwrapped


def arm_config(env: gym.Env | gym.vector.VectorEnv) -> ArmConfig:
    """The ``ArmConfig`` of a puma_gym env or vector env under any wrappers (what a policy is built
    for: its model file, control period, task and objective); a ValueError for another env."""
    config = getattr(env.unwrapped, "config", None)
    if not isinstance(config, ArmConfig):
        raise ValueError(f"env must be a puma_gym env or vector env, got {type(env.unwrapped).__name__}")
    return config


def nominal_robot(env: gym.Env | gym.vector.VectorEnv) -> Puma:
    """The analytic model a controller designer has: the env's model file without friction or payload."""
    return arm_config(env).nominal_robot


def _analytic(controller_type: type[Controller]) -> Callable[[gym.Env], ControllerPolicy]:
    def build(env: gym.Env) -> ControllerPolicy:
        return ControllerPolicy(controller_type(nominal_robot(env)))

    return build


def _adaptive(env: gym.Env) -> AdaptiveFriction:
    """``osc_adaptive``: ``osc`` on the nominal model and an online friction estimate from zero."""
    config = arm_config(env)
    base = ControllerPolicy(OperationalSpace(config.nominal_robot))
    return AdaptiveFriction(base, config.nominal_robot, config.dt, clock=config.objective.clock)


def _goal_policy(plan: MotionBuilder, controller_type: type[Controller] | None) -> Callable[[gym.Env], GoalPolicy]:
    def build(env: gym.Env) -> GoalPolicy:
        config = arm_config(env)
        robot, clock = config.nominal_robot, config.objective.clock
        return GoalPolicy(robot, config.dt, plan, None if controller_type is None else controller_type(robot), clock)

    return build


def _min_time_plan(oracle: bool = False) -> Callable[..., GoalPolicy]:
    """``time_optimal``: the minimum-time motion planned on a declared model (its friction scale, its
    payload and its motors' torque limit scale), the nominal one unless ``model`` says otherwise; the
    oracle's is the plant the env runs (told all three, not its action delay)."""

    def build(env: gym.Env, model: Any = None) -> GoalPolicy:
        from puma_gym.baselines.declared_model import PLANT, DeclaredModel

        config = arm_config(env)
        declared = DeclaredModel.checked(PLANT if oracle else model, config.settings)
        clock = config.objective.clock
        if declared == DeclaredModel():  # the nominal model: the plan of the nominal robot, as time_optimal's
            return GoalPolicy(config.nominal_robot, config.dt, goal_policies.min_time_goal_motion, clock=clock)
        plan = goal_policies.plant_motion_builder(declared.friction_scale, declared.torque_limit_scale)
        return GoalPolicy(declared.robot(config.settings.xml_file), config.dt, plan, clock=clock)

    return build


def _adaptive_plan(env: gym.Env) -> AdaptivePlanPolicy:
    """``time_optimal_adaptive``: ``time_optimal`` on the nominal model, its friction measured and replanned."""
    config = arm_config(env)
    step = float(config.model.opt.timestep)
    return AdaptivePlanPolicy(config.nominal_robot, config.dt, step, clock=config.objective.clock)


def _osc(oracle: bool = False) -> Callable[..., Policy]:
    """``osc`` on the nominal model, or on a declared one (its payload in the model, its friction as a
    feedforward, its motors' limit as the clip); the oracle's is the plant the env runs."""

    def build(env: gym.Env, model: Any = None) -> Policy:
        if model is None and not oracle:
            return ControllerPolicy(OperationalSpace(nominal_robot(env)))
        from puma_gym.baselines.adaptive import COULOMB_WIDTH
        from puma_gym.baselines.declared_model import PLANT, DeclaredModel
        from puma_gym.baselines.policies import FrictionCompensated

        config = arm_config(env)
        declared = DeclaredModel.checked(PLANT if oracle else model, config.settings)
        base = ControllerPolicy(OperationalSpace(declared.robot(config.settings.xml_file)))
        params, scale = config.nominal_robot.params, declared.friction_scale
        viscous, coulomb = scale * np.array(params.friction_viscous), scale * np.array(params.friction_coulomb)
        return FrictionCompensated(base, viscous, coulomb, COULOMB_WIDTH, declared.torque_limit_scale)

    return build


def _mpc(offset_free: bool, oracle: bool = False) -> Callable[..., Policy]:
    """``mpc`` (or its offset-free variant) on a declared model: the nominal one unless ``model`` says
    otherwise; the oracle's is the plant the env runs."""

    def build(env: gym.Env, model: Any = None) -> Policy:
        # Imported here: the MPC pulls in CasADi and SciPy, which importing the registry does not.
        from puma_gym.baselines.declared_model import PLANT, DeclaredModel
        from puma_gym.baselines.mpc import TrackingMpc

        config = arm_config(env)
        declared = DeclaredModel.checked(PLANT if oracle else model, config.settings)
        return TrackingMpc(
            config.nominal_robot,
            config.dt,
            declared,
            xml_file=config.settings.xml_file,
            offset_free=offset_free,
            clock=config.objective.clock,
        )

    return build


def _learned(name: str, description: str, tasks: tuple[str, ...], objective: str = TRACKING) -> PolicySpec:
    """A bundled learned policy: ``puma_gym.rl.registry`` builds it from its model file."""
    return PolicySpec(
        build=LazyFunction("puma_gym.rl.registry:build_bundled", (name,)),
        description=description + " (bundled model)",
        tasks=tasks,
        available=functools.partial(learned_available, name),
        objective=objective,
        extra="rl",
        model=None,
    )


def learned_available(name: str) -> bool:
    """Whether the bundled learned policy ``name`` can be built here: the rl extra and its model file."""
    return extra_installed("rl") and LazyFunction("puma_gym.rl.registry:bundled_present", (name,))()


POLICIES: dict[str, PolicySpec] = {
    "joint_pd": PolicySpec(_analytic(JointPD), "joint PD + gravity compensation (the course's gains)"),
    "task_pd": PolicySpec(
        _analytic(TaskPD), "task-space J^T PD + gravity compensation (the course's gains, hand damping 100 for 500 Hz)"
    ),
    "osc": PolicySpec(
        _osc(),
        "operational-space control (Khatib), damped near singularities; on the nominal model or a declared one",
        declares_model=True,
    ),
    "osc_oracle": PolicySpec(
        _osc(oracle=True),
        "osc on the episode's plant: its payload in the model, its friction as a feedforward",
        model="plant",
    ),
    "computed_torque": PolicySpec(_analytic(ComputedTorque), "joint-space computed torque"),
    "osc_adaptive": PolicySpec(
        _adaptive,
        "osc + each joint's viscous and Coulomb friction estimated online (recursive least squares, "
        "forgetting 0.998), never told the friction",
    ),
    "mpc": PolicySpec(
        _mpc(offset_free=False),
        "model-predictive tracking: a 20 ms preview of the reference, the dynamics linearised along it, one QP "
        "per control step within the torque limits, on the nominal model (or a declared one)",
        declares_model=True,
        quick=False,
    ),
    "mpc_offset_free": PolicySpec(
        _mpc(offset_free=True),
        "mpc + a disturbance observer: the joint torque its model misses, integrated from its one-step "
        "prediction errors and added to the model; never told the friction",
        declares_model=True,
        quick=False,
    ),
    "mpc_oracle": PolicySpec(
        _mpc(offset_free=False, oracle=True),
        "mpc on the episode's plant: told its friction, payload and torque limit scale (not its action delay, "
        "observation noise or friction shape)",
        quick=False,
        model="plant",
    ),
    # residual_sac and residual_sac_osc: `python -m studies.tracking_residuals`, each the seed of three chosen
    # on the bank's validation references (docs/results/tracking_residuals.md has every seed on the test
    # references); their files are puma_gym.rl.registry.PRETRAINED's.
    "residual_sac": _learned(
        "residual_sac",
        "SAC residual on task_pd, trained on PumaTrack-v0's train references with joint friction, the seed "
        "chosen on validation references",
        TASK_SPACE_TRACKING,
    ),
    "residual_sac_osc": _learned(
        "residual_sac_osc",
        "SAC residual on osc observing the unexplained torque and the error in mm, trained on PumaTrack-v0's "
        "train references with friction drawn per episode from [0, 2]x, the seed chosen on validation references",
        TASK_SPACE_TRACKING,
    ),
    # The minimum-time task: a motion planned at the episode's start, tracked (goal_policies).
    "time_optimal": PolicySpec(
        _min_time_plan(),
        "the CasADi minimum-time motion at 98 % of the torque limits, zero-order-hold feedforward "
        "+ computed-torque feedback, clipped to the limits; on the nominal model or a declared one",
        objective=MIN_TIME,
        declares_model=True,
    ),
    "time_optimal_oracle": PolicySpec(
        _min_time_plan(oracle=True),
        "time_optimal planned on the episode's plant: told its friction, payload and torque limit scale "
        "(not its action delay), the upper bound of what model knowledge gives",
        objective=MIN_TIME,
        model="plant",
    ),
    "time_optimal_adaptive": PolicySpec(
        _adaptive_plan,
        f"time_optimal + the scale of the model file's friction fitted over its first {ESTIMATE_STEPS} control "
        "steps (least squares), the rest replanned with it if the fit explains the torque; never told the friction",
        objective=MIN_TIME,
    ),
    "computed_torque_fastest_cubic": PolicySpec(
        _goal_policy(goal_policies.fastest_cubic, ComputedTorque),
        "computed torque on the fastest cubic within 98 % of the torque limits",
        objective=MIN_TIME,
    ),
    "computed_torque_computetf": PolicySpec(
        _goal_policy(goal_policies.computetf_cubic, ComputedTorque),
        "computed torque on the course's computeTf cubic (velocity and acceleration limits)",
        objective=MIN_TIME,
    ),
    "joint_pd_fastest_cubic": PolicySpec(
        _goal_policy(goal_policies.fastest_cubic, JointPD),
        "joint PD + gravity compensation (the course's gains) on the fastest cubic within 98 % of the torque limits",
        objective=MIN_TIME,
    ),
    "joint_pd_computetf": PolicySpec(
        _goal_policy(goal_policies.computetf_cubic, JointPD),
        "joint PD + gravity compensation (the course's gains) on the course's computeTf cubic",
        objective=MIN_TIME,
    ),
    # `python -m studies.min_time_plan_residual`, the seed of three chosen on the goal bank's validation pairs
    # (docs/results/min_time_plan_residual.md has every seed on the test pairs).
    "residual_sac_plan": _learned(
        "residual_sac_plan",
        "SAC choosing the friction time_optimal replans with from its first 5 control steps, trained on the goal "
        "bank's train pairs of the nominal and the friction plant, the seed chosen on validation pairs",
        ("PumaReachMinTime-v0",),
        MIN_TIME,
    ),
}


# What importing the package registered: ``policy_changes`` tells a worker process what differs.
_BUNDLED: dict[str, PolicySpec] = dict(POLICIES)
BUNDLED_NAMES = frozenset(_BUNDLED)


def policy_changes() -> tuple[dict[str, PolicySpec], tuple[str, ...]]:
    """What ``register_policy`` and ``unregister_policy`` changed in ``POLICIES`` since the package
    was imported: (the policies added or replaced, by name; the bundled names removed)."""
    changed = {name: spec for name, spec in POLICIES.items() if _BUNDLED.get(name) is not spec}
    return changed, tuple(name for name in _BUNDLED if name not in POLICIES)


# The objectives a policy can be for: the observation it reads (the references, or the goal).
POLICY_OBJECTIVES = (TRACKING, MIN_TIME)
# A name is a flag value and part of the comparison's file names: no spaces, no "/".
_NAME = re.compile(r"[A-Za-z][A-Za-z0-9_.-]*")
# Means "no base policy" to ``puma-gym train --base``.
_RESERVED = ("none",)


def register_policy(
    name: str,
    factory: Callable[[gym.Env], Policy],
    *,
    objective: str = TRACKING,
    description: str = "",
    tasks: Iterable[str] | None = None,
    available: Callable[[], bool] | None = None,
    overwrite: bool = False,
) -> PolicySpec:
    """Add a policy to ``POLICIES``: ``make_policy(name, env)``, ``puma-gym compare`` and the sweeps
    then build and run it like the bundled ones.

    Args:
        name: the policy's name: a letter, then letters, digits, ``_``, ``.`` or ``-``.
        factory: ``factory(env) -> policy`` builds the policy for an env of its tasks; the policy
            has SB3's ``predict`` (``puma_gym.baselines.Policy``), and ``predict_torque`` too if it
            can say the torque it asked for (``TorquePolicy``).
        objective: the tasks it acts on, one of ``POLICY_OBJECTIVES``: ``"tracking"`` (the
            reference in the observation) or ``"min_time"`` (the goal).
        description: one line for the tables and ``POLICIES``.
        tasks: the env ids it is for (None: every id of its objective).
        available: whether it can be built here (None: always).
        overwrite: replace a policy of the same name instead of refusing it.

    Returns:
        The ``PolicySpec`` now in ``POLICIES[name]``.

    Raises:
        ValueError: for a name that is taken (unless ``overwrite``) or malformed, a factory or
            ``available`` that is not callable, an unknown objective, or tasks that are not env ids.
    """
    if not isinstance(name, str) or not _NAME.fullmatch(name) or name in _RESERVED:
        raise ValueError(
            f"name must start with a letter and hold only letters, digits, '_', '.' and '-' (not {_RESERVED}), "
            f"got {name!r}"
        )
    if name in POLICIES and not overwrite:
        raise ValueError(f"a policy named {name!r} is registered already: pass overwrite=True to replace it")
    if not callable(factory):
        raise ValueError(f"factory must be callable as factory(env) -> policy, got {factory!r}")
    if objective not in POLICY_OBJECTIVES:
        raise ValueError(f"objective must be one of {POLICY_OBJECTIVES}, got {objective!r}")
    if not isinstance(description, str):
        raise ValueError(f"description must be a string, got {description!r}")
    if available is not None and not callable(available):
        raise ValueError(f"available must be None or callable as available() -> bool, got {available!r}")
    if tasks is not None:
        tasks = tuple(tasks) if not isinstance(tasks, str) else (tasks,)
        if not tasks or not all(isinstance(task, str) and task for task in tasks):
            raise ValueError(f"tasks must be None or a non-empty sequence of env ids, got {tasks!r}")
        other = [t for t in tasks if t in REGISTRATIONS and not acts_on(objective, t)]
        if other:
            raise ValueError(f"tasks {other} are not {objective} tasks: a policy's tasks share its objective")
    spec = PolicySpec(factory, description, tasks, available or (lambda: True), objective)
    POLICIES[name] = spec
    return spec


def unregister_policy(name: str) -> PolicySpec:
    """Remove ``name`` from ``POLICIES`` (a bundled one too, until the package is imported anew);
    return its spec. ValueError if no policy has that name."""
    if name not in POLICIES:
        raise ValueError(f"no policy named {name!r} is registered: the names are {sorted(POLICIES)}")
    return POLICIES.pop(name)


def make_policy(name: str, env: gym.Env | gym.vector.VectorEnv, model: Any = None) -> Policy:
    """A ready policy ``name`` (a key of ``POLICIES``) for ``env``, a puma_gym env or vector env (its
    ``predict`` then takes the batch of observations); its ``predict`` follows SB3. ``model``: the
    declared model of a policy built on one (``PolicySpec.declares_model``; a dict of
    ``declared_model.RANGES``' keys, or "plant"); None: its default (the nominal model)."""
    if name not in POLICIES:
        raise ValueError(f"policy must be one of {sorted(POLICIES)}, got {name!r}")
    spec = POLICIES[name]
    unwrapped = env.unwrapped
    config = getattr(unwrapped, "config", None)
    objective = config.task.objective if isinstance(config, ArmConfig) else None
    if objective is not None and not acts_on(spec.objective, objective):
        fitting = sorted(n for n, s in POLICIES.items() if acts_on(s.objective, objective))
        raise ValueError(
            f"policy {name!r} is for the {spec.objective} tasks, not a {objective.name} one: use one of {fitting}"
        )
    task = getattr(getattr(unwrapped, "spec", None), "id", None)
    if spec.tasks is not None and task is not None and task not in spec.tasks:
        raise ValueError(f"policy {name!r} is for {spec.tasks}, not {task!r}")
    if model is not None and not spec.declares_model:
        takes = sorted(n for n, s in POLICIES.items() if s.declares_model)
        raise ValueError(f"policy {name!r} is not built on a declared model: model= is for {takes}")
    policy = spec.build(env) if model is None else spec.build(env, model=model)
    if not isinstance(policy, Policy):
        raise ValueError(f"policy {name!r}'s factory returned {type(policy).__name__}, which has no predict")
    return policy
