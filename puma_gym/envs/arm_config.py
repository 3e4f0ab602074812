"""``ArmConfig``: everything one arm runs with, built once from a task and the env's settings.

``PumaEnv`` (one arm) and ``PumaVectorEnv`` (N arms) are both configured by an ``ArmConfig``:
the checked settings, the MuJoCo model with its variants (friction, payload), the analytic model
read from it, the task and its objective with the env's reward settings. Neither env builds the
other; a policy is built from either env's ``config``.
"""

from __future__ import annotations

from dataclasses import dataclass
from functools import cached_property
from typing import Any

import mujoco

from puma_gym.envs.arguments import EnvSettings
from puma_gym.models import load_model
from puma_gym.robot import Puma
from puma_gym.tasks import TASKS, RewardSettings, Task, TaskContext
from puma_gym.tasks.objectives import Objective


@dataclass(frozen=True, eq=False)
class ArmConfig:
    """What an arm runs with: public, immutable, shared by every arm of a vector env.

    Attributes:
        settings: the env's checked settings (``EnvSettings``).
        model: the compiled MuJoCo model of the plant, its friction and payload applied.
        robot: the plant's analytic model (with the payload; friction is not in the rigid-body model).
        task: the task the arm runs.
        objective: the task's objective with the env's reward settings.
    """

    settings: EnvSettings
    model: mujoco.MjModel
    robot: Puma
    task: Task
    objective: Objective

    @classmethod
    def build(cls, task: str | Task | Any, settings: EnvSettings, task_kwargs: dict[str, Any]) -> ArmConfig:
        """The configuration of ``task`` (a name in ``puma_gym.tasks.TASKS`` built with
        ``task_kwargs``, a builder ``f(context, **kwargs)`` or a ready ``Task``) under ``settings``.

        Raises:
            ValueError: for an unknown task, task arguments given with a ready ``Task``, a builder
                that returns no ``Task``, or a model variant outside its range.
        """
        s = settings
        variants = {"friction_scale": s.friction_scale, "friction_shape": s.friction_shape, "payload": s.payload}
        model = load_model(s.xml_file, **variants)
        robot = Puma.from_model(model)
        dt = float(model.opt.timestep) * settings.frame_skip
        keyframes = {model.key(k).name: tuple(model.key(k).qpos.tolist()) for k in range(model.nkey)}
        # Without a payload the plant's rigid-body model is the nominal one (friction is not in it).
        nominal = robot if settings.payload == 0.0 else Puma(settings.xml_file)
        plant = (s.torque_limit_scale, s.friction_scale, s.action_delay, s.payload, s.friction_shape)
        context = TaskContext(robot, dt, keyframes, nominal, *plant)
        built = _built_task(task, task_kwargs, context)
        config = cls(settings, model, robot, built, _configured_objective(built, settings, dt))
        if nominal is not robot:
            config.__dict__["nominal_robot"] = nominal  # built already: the cached property's value
        return config

    @property
    def dt(self) -> float:
        """The control period, s (``frame_skip`` physics steps)."""
        return float(self.model.opt.timestep) * self.settings.frame_skip

    @property
    def frame_skip(self) -> int:
        """Physics steps per control step."""
        return self.settings.frame_skip

    @cached_property
    def nominal_robot(self) -> Puma:
        """The analytic model a controller designer has: the model file without friction or payload."""
        return Puma(self.settings.xml_file)

    @cached_property
    def reward_keys(self) -> tuple[tuple[str, str], ...]:
        """(term, info key) of every reward term: ``info["reward_<term>"]``."""
        return tuple((term, f"reward_{term}") for term in self.objective.reward_terms)

    @property
    def longest_episode(self) -> int:
        """Control steps of the task's longest episode (each episode may be shorter)."""
        return self.task.steps


def _built_task(task: str | Task | Any, kwargs: dict[str, Any], context: TaskContext) -> Task:
    choices = f"one of {sorted(TASKS)}, a task builder or a Task"
    if isinstance(task, Task):
        if kwargs:
            raise ValueError(f"a ready Task takes no task arguments, got {sorted(kwargs)}")
        return task
    if isinstance(task, str):
        if task not in TASKS:
            raise ValueError(f"task must be {choices}, got {task!r}")
        task = TASKS[task]
    if not callable(task):
        raise ValueError(f"task must be {choices}, got {task!r}")
    built = task(context, **kwargs)
    if not isinstance(built, Task):
        raise ValueError(f"a task builder must return a Task, got {type(built).__name__}")
    return built


def _configured_objective(task: Task, settings: EnvSettings, dt: float) -> Objective:
    """The task's objective with the env's reward settings (the task's normalisers unless overridden)."""
    s = settings
    return task.objective.configured(
        RewardSettings(
            dt=dt,
            tracking_weight=s.tracking_weight,
            velocity_weight=s.velocity_weight,
            control_weight=s.control_weight,
            tracking_scale=tuple(task.tracking_scale if s.tracking_scale is None else s.tracking_scale),
            velocity_scale=tuple(task.velocity_scale if s.velocity_scale is None else s.velocity_scale),
        )
    )
