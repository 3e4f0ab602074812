"""Tasks as data (``Task``), the built-in ones by name (``TASKS``), and how they document themselves."""

from puma_gym.tasks import circle, reach
from puma_gym.tasks.base import (
    MAX_EPISODE_TIME,
    EpisodeReferences,
    ReachAndHold,
    StayWithin,
    SuccessRule,
    Task,
    TaskContext,
)
from puma_gym.tasks.circle import circle_task
from puma_gym.tasks.documentation import Argument, TaskDoc
from puma_gym.tasks.reach import reach_task

# name -> builder(context, **kwargs) -> Task; the registered env ids are these with kwargs.
TASKS = {"reach": reach_task, "circle": circle_task}
TASK_DOCS: dict[str, TaskDoc] = {"reach": reach.DOC, "circle": circle.DOC}

__all__ = [
    "MAX_EPISODE_TIME",
    "TASKS",
    "TASK_DOCS",
    "Argument",
    "EpisodeReferences",
    "ReachAndHold",
    "StayWithin",
    "SuccessRule",
    "Task",
    "TaskContext",
    "TaskDoc",
    "circle_task",
    "reach_task",
]
