"""The registered policies by name (``POLICIES``, ``make_policy``) and the bundled trained models.

``POLICIES`` is a table a user extends without editing the package, as Gymnasium's ``register``
is for envs: ``register_policy(name, factory, ...)`` adds a policy that ``make_policy``, the
comparison and the sweeps then run like the bundled ones; ``unregister_policy`` removes it.
Importing this module imports neither CasADi, SciPy nor torch: a learned policy's libraries are
imported when it is built.
"""

from __future__ import annotations

import re
from collections.abc import Callable, Iterable
from dataclasses import dataclass
from importlib.util import find_spec
from pathlib import Path
from typing import Any

import gymnasium as gym

from puma_gym.baselines import goal_policies
from puma_gym.baselines.adaptive import AdaptiveFriction
from puma_gym.baselines.adaptive_planning import ESTIMATE_STEPS, AdaptivePlanPolicy
from puma_gym.baselines.agent_files import sidecar_path
from puma_gym.baselines.error_view import ERROR_VIEW_BOUND, check_error_gain
from puma_gym.baselines.goal_policies import GoalPolicy, MotionBuilder
from puma_gym.baselines.policies import ControllerPolicy
from puma_gym.baselines.protocol import Policy
from puma_gym.controllers import ComputedTorque, Controller, JointPD, OperationalSpace, TaskPD
from puma_gym.envs.env import PumaEnv
from puma_gym.registration import MIN_TIME_IDS, REGISTRATIONS, Registration
from puma_gym.robot import Puma
from puma_gym.tasks import MIN_TIME, TRACKING

PRETRAINED_DIR = Path(__file__).resolve().parent / "pretrained"
# A sidecar's ``acts_on`` for an agent whose action is the friction of its base's replan
# (``baselines.plan_residual``), not a torque added to its base's.
PLAN = "plan"


@dataclass(frozen=True)
class Pretrained:
    """A bundled model: an SB3 zip with its sidecar JSON (sha256-checked when loaded), the id it
    was trained on and that id's objective."""

    path: Path
    description: str
    env_id: str = "PumaCircle-v0"
    objective: str = TRACKING
    tasks: tuple[str, ...] | None = None  # the ids it runs on (None: only ``env_id``)

    def present(self) -> bool:
        return self.path.is_file() and sidecar_path(self.path).is_file()


# The tracking ids whose error is in task space: where a residual trained on the task-space bank runs.
TASK_SPACE_TRACKING = tuple(
    env_id for env_id, r in REGISTRATIONS.items() if r.error_space == "task" and env_id not in MIN_TIME_IDS
)
# residual_sac and residual_sac_osc: `python -m studies.tracking_residuals`, each the seed of three chosen
# on the bank's validation references (docs/results/tracking_residuals.md has every seed on the test
# references). residual_sac_plan: `python -m studies.min_time_plan_residual`, the seed of three chosen on
# the goal bank's validation pairs (docs/results/min_time_plan_residual.md has every seed on the test pairs).
PRETRAINED = {
    "residual_sac": Pretrained(
        PRETRAINED_DIR / "residual_sac_track_friction.zip",
        "SAC residual on task_pd, trained on PumaTrack-v0's train references with joint friction, the seed "
        "chosen on validation references",
        env_id="PumaTrack-v0",
        tasks=TASK_SPACE_TRACKING,
    ),
    "residual_sac_osc": Pretrained(
        PRETRAINED_DIR / "residual_sac_osc_track_friction_axis.zip",
        "SAC residual on osc observing the unexplained torque and the error in mm, trained on PumaTrack-v0's "
        "train references with friction drawn per episode from [0, 2]x, the seed chosen on validation references",
        env_id="PumaTrack-v0",
        tasks=TASK_SPACE_TRACKING,
    ),
    "residual_sac_plan": Pretrained(
        PRETRAINED_DIR / "residual_sac_plan.zip",
        "SAC choosing the friction time_optimal replans with from its first 5 control steps, trained on the goal "
        "bank's train pairs of the nominal and the friction plant, the seed chosen on validation pairs",
        env_id="PumaReachMinTime-v0",
        objective=MIN_TIME,
    ),
}


@dataclass(frozen=True)
class PolicySpec:
    """A registered policy: how to build it for an env, what it is, and the tasks it is for.

    ``objective``: the tasks' objective it acts on (``TRACKING``: the reference in the
    observation; ``MIN_TIME``: the goal). ``tasks`` narrows it to some env ids (None: every id of
    its objective); ``available`` says whether it can be built here (a learned policy needs the
    ``rl`` extra and its model file).
    """

    build: Callable[[gym.Env], Policy]
    description: str
    tasks: tuple[str, ...] | None = None
    available: Callable[[], bool] = lambda: True
    objective: str = TRACKING

    def runs_on(self, env_id: str) -> bool:
        """Whether this policy is for the registered id ``env_id``."""
        objective = MIN_TIME if env_id in MIN_TIME_IDS else TRACKING
        return objective == self.objective and (self.tasks is None or env_id in self.tasks)


def _puma_env(env: gym.Env) -> PumaEnv:
    unwrapped = env.unwrapped
    if not isinstance(unwrapped, PumaEnv):
        raise ValueError(f"env must be a puma_gym env, got {type(unwrapped).__name__}")
    return unwrapped


def nominal_robot(env: gym.Env) -> Puma:
    """The analytic model a controller designer has: the env's model file without friction or payload."""
    return _puma_env(env).nominal_robot


def _analytic(controller_type: type[Controller]) -> Callable[[gym.Env], ControllerPolicy]:
    def build(env: gym.Env) -> ControllerPolicy:
        return ControllerPolicy(controller_type(nominal_robot(env)))

    return build


def residual_policy(path: str | Path, env: gym.Env) -> Any:
    """The policy of a saved residual agent for ``env``: its base policy built by name for ``env``.

    Raises:
        ValueError: when the model was trained on another task than ``env``'s, or the rl extra is
            missing (see ``residual_agent.load_agent`` for the file checks).
    """
    return residual_from(load_residual(path), env)


def load_residual(path: str | Path) -> tuple[Any, dict[str, Any]]:
    """(agent, sidecar) of a residual agent saved by ``puma-gym train`` (its sha256 checked): load it
    once, then ``residual_from`` builds its policy for each env. A ValueError without the rl extra."""
    try:
        from puma_gym.baselines.residual_agent import load_agent
    except ImportError as error:
        raise ValueError(f"a residual agent needs the rl extra (pip install -e '.[rl]'): {error}") from None
    return load_agent(path)


def compatible(trained_on: Registration, env: PumaEnv) -> bool:
    """Whether an agent trained on the id ``trained_on`` reads ``env``'s observation as it learned to:
    the same objective, and its tracking error in the same space. A tracking agent trained on the
    task-space bank (PumaTrack-v0) so runs on the course's circles too; the plan of a minimum-time
    agent is the same task's."""
    objective = env.objective.name
    if objective == MIN_TIME:
        return trained_on.task == env.task.name
    minimum_time = any(trained_on == REGISTRATIONS[env_id] for env_id in MIN_TIME_IDS)
    return not minimum_time and trained_on.error_space == env.task.error_space.name


def residual_from(loaded: tuple[Any, dict[str, Any]], env: gym.Env) -> Any:
    """The ``ResidualPolicy`` of a loaded (agent, sidecar) for ``env``, its base built by name for ``env``;
    a ValueError when the agent was trained on another task than ``env``'s."""
    from puma_gym.baselines.residual_agent import ResidualPolicy
    from puma_gym.baselines.residual_wrapper import view_size

    agent, sidecar = loaded
    puma_env = _puma_env(env)
    trained_on = sidecar.get("env_id")
    if trained_on in REGISTRATIONS and not compatible(REGISTRATIONS[trained_on], puma_env):
        raise ValueError(
            f"the model was trained on {trained_on} (its error in {REGISTRATIONS[trained_on].error_space} space), "
            f"not for the {puma_env.task.name} task (its error in {puma_env.task.error_space.name} space)"
        )
    if sidecar.get("acts_on") == PLAN:
        from puma_gym.baselines.plan_residual import plan_residual_from

        return plan_residual_from(agent, sidecar, puma_env)
    base_name = sidecar.get("base_policy")
    base = None if base_name in (None, "none") else make_policy(base_name, env)
    observer = _observer(sidecar, env)
    error_gain = check_error_gain(sidecar.get("error_gain"), puma_env.observation_space.shape[0])
    bound = sidecar.get("error_bound")
    if error_gain is not None and bound is not None and float(bound) != ERROR_VIEW_BOUND:
        raise ValueError(
            f"the model saw its error view clipped to +-{bound}, this version clips to +-{ERROR_VIEW_BOUND}"
        )
    expected = puma_env.observation_space.shape[0] + view_size(observer is not None, error_gain)
    if agent.observation_space.shape != (expected,):
        raise ValueError(
            f"the model observes {agent.observation_space.shape} entries, ({expected},) here: this env's observation"
            + (" and the disturbance" if observer is not None else "")
            + (" and the magnified error" if error_gain is not None else "")
        )
    return ResidualPolicy(
        agent=agent,
        base_policy=base,
        scale=float(sidecar["scale"]),
        action_repeat=int(sidecar["action_repeat"]),
        torque_limits=puma_env.robot.torque_limits,
        fade_radius=sidecar.get("fade_radius"),
        observer=observer,
        error_gain=error_gain,
        clock=puma_env.objective.clock,
    )


def _observer(sidecar: dict[str, Any], env: gym.Env) -> Any:
    """The disturbance observer a saved agent was trained with (None if it observed none), its feature in
    the unit the sidecar records (``disturbance_scale``, times the torque limits; ``DISTURBANCE_UNIT`` if none)."""
    from puma_gym.baselines.disturbance import DISTURBANCE_UNIT
    from puma_gym.baselines.residual_wrapper import disturbance_observer

    if not sidecar.get("observe_disturbance"):
        return None
    return disturbance_observer(env, float(sidecar.get("disturbance_scale") or DISTURBANCE_UNIT))


def _adaptive(env: gym.Env) -> AdaptiveFriction:
    """``osc_adaptive``: ``osc`` on the nominal model and an online friction estimate from zero."""
    robot, puma_env = nominal_robot(env), _puma_env(env)
    base = ControllerPolicy(OperationalSpace(robot))
    return AdaptiveFriction(base, robot, puma_env.dt, clock=puma_env.objective.clock)


def _goal_policy(plan: MotionBuilder, controller_type: type[Controller] | None) -> Callable[[gym.Env], GoalPolicy]:
    def build(env: gym.Env) -> GoalPolicy:
        puma_env = _puma_env(env)
        robot, clock = puma_env.nominal_robot, puma_env.objective.clock
        return GoalPolicy(robot, puma_env.dt, plan, None if controller_type is None else controller_type(robot), clock)

    return build


def _oracle_policy(env: gym.Env) -> GoalPolicy:
    """``time_optimal`` planned on the plant ``env`` runs: told its friction scale, its torque limit
    scale and its payload (the env's ``robot`` carries it), not its action delay."""
    puma_env = _puma_env(env)
    settings = puma_env.settings
    plan = goal_policies.plant_motion_builder(settings.friction_scale, settings.torque_limit_scale)
    return GoalPolicy(puma_env.robot, puma_env.dt, plan, clock=puma_env.objective.clock)


def _adaptive_plan(env: gym.Env) -> AdaptivePlanPolicy:
    """``time_optimal_adaptive``: ``time_optimal`` on the nominal model, its friction measured and replanned."""
    puma_env = _puma_env(env)
    step = float(puma_env.model.opt.timestep)
    return AdaptivePlanPolicy(puma_env.nominal_robot, puma_env.dt, step, clock=puma_env.objective.clock)


def _pretrained(name: str) -> PolicySpec:
    model = PRETRAINED[name]
    return PolicySpec(
        build=lambda env: residual_policy(model.path, env),
        description=model.description + " (bundled model)",
        tasks=model.tasks or (model.env_id,),
        available=lambda: find_spec("stable_baselines3") is not None and model.present(),
        objective=model.objective,
    )


POLICIES: dict[str, PolicySpec] = {
    "joint_pd": PolicySpec(_analytic(JointPD), "joint PD + gravity compensation (the course's gains)"),
    "task_pd": PolicySpec(
        _analytic(TaskPD), "task-space J^T PD + gravity compensation (the course's gains, hand damping 100 for 500 Hz)"
    ),
    "osc": PolicySpec(_analytic(OperationalSpace), "operational-space control (Khatib), damped near singularities"),
    "computed_torque": PolicySpec(_analytic(ComputedTorque), "joint-space computed torque"),
    "osc_adaptive": PolicySpec(
        _adaptive,
        "osc + each joint's viscous and Coulomb friction estimated online (recursive least squares, "
        "forgetting 0.998), never told the friction",
    ),
    "residual_sac": _pretrained("residual_sac"),
    "residual_sac_osc": _pretrained("residual_sac_osc"),
    # The minimum-time task: a motion planned at the episode's start, tracked (goal_policies).
    "time_optimal": PolicySpec(
        _goal_policy(goal_policies.time_optimal_motion, None),
        "the CasADi minimum-time motion at 98 % of the torque limits, zero-order-hold feedforward "
        "+ computed-torque feedback, clipped to the limits",
        objective=MIN_TIME,
    ),
    "time_optimal_oracle": PolicySpec(
        _oracle_policy,
        "time_optimal planned on the episode's plant: told its friction, payload and torque limit scale "
        "(not its action delay), the upper bound of what model knowledge gives",
        objective=MIN_TIME,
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
    "residual_sac_plan": _pretrained("residual_sac_plan"),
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
        other = [t for t in tasks if t in REGISTRATIONS and (t in MIN_TIME_IDS) != (objective == MIN_TIME)]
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


def make_policy(name: str, env: gym.Env) -> Policy:
    """A ready policy ``name`` (a key of ``POLICIES``) for ``env``; its ``predict`` follows SB3."""
    if name not in POLICIES:
        raise ValueError(f"policy must be one of {sorted(POLICIES)}, got {name!r}")
    spec = POLICIES[name]
    unwrapped = env.unwrapped
    objective = unwrapped.task.objective.name if isinstance(unwrapped, PumaEnv) else None
    if objective is not None and objective != spec.objective:
        fitting = sorted(n for n, s in POLICIES.items() if s.objective == objective)
        raise ValueError(
            f"policy {name!r} is for the {spec.objective} tasks, not a {objective} one: use one of {fitting}"
        )
    task = getattr(getattr(unwrapped, "spec", None), "id", None)
    if spec.tasks is not None and task is not None and task not in spec.tasks:
        raise ValueError(f"policy {name!r} is for {spec.tasks}, not {task!r}")
    policy = spec.build(env)
    if not isinstance(policy, Policy):
        raise ValueError(f"policy {name!r}'s factory returned {type(policy).__name__}, which has no predict")
    return policy
