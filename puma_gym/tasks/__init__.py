"""Tasks as data (``Task``), the built-in ones by name (``TASKS``), and how they document themselves."""

from puma_gym.tasks import circle, min_time, reach, track
from puma_gym.tasks.base import (
    MAX_EPISODE_TIME,
    MIN_TIME,
    TRACKING,
    EpisodeReferences,
    ReachAndHold,
    SettleAtGoal,
    StayWithin,
    SuccessRule,
    Task,
    TaskContext,
)
from puma_gym.tasks.circle import circle_task
from puma_gym.tasks.documentation import Argument, TaskDoc
from puma_gym.tasks.min_time import min_time_task
from puma_gym.tasks.objectives import OBJECTIVES, MinTime, Objective, Progress, RewardSettings, Tracking
from puma_gym.tasks.reach import reach_task
from puma_gym.tasks.track import track_task

# name -> builder(context, **kwargs) -> Task; the registered env ids are these with kwargs.
TASKS = {"reach": reach_task, "circle": circle_task, "min_time": min_time_task, "track": track_task}
TASK_DOCS: dict[str, TaskDoc] = {
    "reach": reach.DOC,
    "circle": circle.DOC,
    "min_time": min_time.DOC,
    "track": track.DOC,
}

__all__ = [
    "MAX_EPISODE_TIME",
    "MIN_TIME",
    "OBJECTIVES",
    "TASKS",
    "TASK_DOCS",
    "TRACKING",
    "Argument",
    "EpisodeReferences",
    "MinTime",
    "Objective",
    "Progress",
    "ReachAndHold",
    "RewardSettings",
    "SettleAtGoal",
    "StayWithin",
    "SuccessRule",
    "Task",
    "TaskContext",
    "TaskDoc",
    "Tracking",
    "circle_task",
    "min_time_task",
    "reach_task",
    "track_task",
]
