"""Each registered id's page in Gymnasium's MuJoCo v5 layout, generated from the code.

The tables (actions, the observation entries, the arguments with their defaults and ranges)
come from the model, ``puma_gym.tasks.observation``, the task's ``TaskDoc`` and the signatures, so
they cannot drift from what the env does; ``docs/environments.md`` is these pages, and a test
keeps it equal to them. ``python -m puma_gym.envs.docs docs/environments.md`` rewrites that part.
"""

from __future__ import annotations

from pathlib import Path

from puma_gym.envs.arguments import COMMON_ARGUMENTS
from puma_gym.envs.env import PumaEnv
from puma_gym.models import ACTUATOR_NAMES, JOINT_NAMES
from puma_gym.registration import REGISTRATIONS
from puma_gym.robot import Puma
from puma_gym.tasks import MIN_TIME, TASK_DOCS, TASKS, Task
from puma_gym.tasks.documentation import arguments_table, defaults_of
from puma_gym.tasks.observation import GOAL_OBSERVATION_SIZE, OBSERVATION_SIZE, goal_observation_rows, observation_rows
from puma_gym.trajectories import Space


def action_table(robot: Puma) -> str:
    """The action table: one row per motor, torque over its limit."""
    lines = ["| Num | Action | Min | Max | Name (in the XML file) | Joint | Unit |", "|---|---|---|---|---|---|---|"]
    for k, (joint, motor, limit) in enumerate(zip(JOINT_NAMES, ACTUATOR_NAMES, robot.torque_limits)):
        lines.append(f"| {k} | {joint} torque / {limit:g} N m | -1 | 1 | {motor} | hinge | torque (N m) / limit |")
    return "\n".join(lines)


def observation_table(error_space: Space | None) -> str:
    """The observation table of a tracking task whose error is measured in ``error_space``, or
    (None) of the minimum-time task."""
    lines = ["| Num | Observation | Min | Max | Name | Unit |", "|---|---|---|---|---|---|"]
    rows = goal_observation_rows() if error_space is None else observation_rows(error_space)
    lines += [f"| {i} | {what} | -Inf | Inf | {name} | {unit} |" for i, (what, name, unit) in enumerate(rows)]
    return "\n".join(lines)


def _tracking_sections(task: Task) -> tuple[list[str], list[str]]:
    """Observation Space, Rewards and Termination of a tracking task."""
    (s0, s1, s2), (v0, v1, v2) = task.tracking_scale, task.velocity_scale
    units = task.error_space.units
    return [
        "### Observation Space",
        f"`Box(-Inf, Inf, ({OBSERVATION_SIZE},), float64)`. Both references are given, so that "
        "joint-space and task-space controllers can run on the observation alone. The bounds are "
        "infinite because the state of a torque-driven arm is not bounded a priori (the joint limits "
        "are soft constraints).",
        "",
        observation_table(task.error_space),
        "",
        "### Rewards",
        "reward = reward_tracking + reward_velocity + reward_control, each in `info`:",
        f"- reward_tracking = -w_tracking tanh(|e / s_e|), e the tracking error in {task.error_space.name} "
        f"space, s_e = `tracking_scale` (default ({s0:g} {units[0]}, {s1:g} {units[1]}, {s2:g} {units[2]}));",
        f"- reward_velocity = -w_velocity tanh(|edot / s_v|), s_v = `velocity_scale` (default ({v0:g}, {v1:g}, "
        f"{v2:g}) per s);",
        "- reward_control = -w_control mean(action^2).",
        "",
        "Each term lies in [-w, 0]: with the default weights (1, 0.1, 0.05) a controller that tracks "
        "well earns about -0.03 to 0 per step, a poor one about -1.",
    ], [
        "#### Termination",
        "Only when the simulation diverges (a non-finite state or a MuJoCo warning): then "
        '`info["diverged"]` is True, the observation is the last finite one and the reward the worst '
        "possible, -(sum of the weights).",
    ]


def _min_time_sections(dt: float) -> tuple[list[str], list[str]]:
    """Observation Space, Rewards and Termination of the minimum-time task."""
    return [
        "### Observation Space",
        f"`Box(-Inf, Inf, ({GOAL_OBSERVATION_SIZE},), float64)`: the state, the goal and the time, no "
        "reference (how to get there is the policy's to decide). The bounds are infinite because the "
        "state of a torque-driven arm is not bounded a priori.",
        "",
        observation_table(None),
        "",
        "### Rewards",
        f'reward = -dt = -{dt:g} s per control step (`info["reward_time"]`), the step that reaches the goal '
        "included: an episode's return is minus its time to the goal (or minus its time limit). "
        "`tracking_weight`, `velocity_weight`, `control_weight`, `tracking_scale` and `velocity_scale` "
        "do not enter it. `puma_gym.rl`'s torque residual learns on this reward as it is.",
        "",
        "Info: `optimal_time` (s) and `plan_status` at every step (and `plan_message` at reset); when "
        "the episode ends, `time_to_goal` (s, inf without success) and `optimality_gap` = time_to_goal "
        "/ max(optimal_time, dt) - 1.",
    ], [
        "#### Termination",
        'When the arm is at rest at the goal (the success below): `info["is_success"]` is True. Also '
        'when the simulation diverges: `info["diverged"]` is True, the observation is the last finite '
        "one and the reward -dt times the steps left (the rest of the clock, so that diverging never "
        "ends an episode cheaper than running out of time).",
    ]


def environment_page(env_id: str) -> str:
    """The Markdown page of a registered id."""
    registration = REGISTRATIONS[env_id]
    doc = TASK_DOCS[registration.task]
    builder = TASKS[registration.task]
    task_defaults = {**defaults_of(builder), **registration.kwargs}
    robot = Puma()
    env = PumaEnv(registration.task, **registration.kwargs)
    task, dt = env.task, env.dt
    env.close()
    if task.objective.name == MIN_TIME:
        observation_and_rewards, termination = _min_time_sections(dt)
        length = f"{doc.length} At most {task.steps} control steps of {1e3 * dt:g} ms ({task.steps * dt:g} s)."
    else:
        observation_and_rewards, termination = _tracking_sections(task)
        length = (
            f"{doc.length} With the defaults: {task.steps} control steps of {1e3 * dt:g} ms ({task.steps * dt:g} s)."
        )
    kwargs = ", ".join(f"{k}={v!r}" for k, v in registration.kwargs.items())
    constructor = f'PumaEnv("{registration.task}"{", " + kwargs if kwargs else ""})'
    sections = [
        f"## {env_id}",
        "",
        f'`gym.make("{env_id}")` is `{constructor}`: {doc.summary}; {registration.summary}.',
        "",
        "### Description",
        doc.description,
        "",
        "### Action Space",
        "`Box(-1, 1, (3,), float32)`: the joint torques divided by the torque limits, applied for one "
        "control period. Finite actions outside [-1, 1] are clipped (the motors saturate); NaN, inf "
        "or a wrong shape raise `ValueError` and leave the environment usable.",
        "",
        action_table(robot),
        "",
        *observation_and_rewards,
        "",
        "### Starting State",
        doc.starting_state,
        "",
        "### Episode End",
        *termination,
        "",
        "#### Truncation",
        f"{length} The env truncates itself (registered with `max_episode_steps=None`), "
        "so every configuration runs to its end.",
        "",
        doc.success,
        "",
        "### Arguments",
        "The task's:",
        "",
        arguments_table(doc.arguments, task_defaults),
        "",
        "The env's, common to every id:",
        "",
        arguments_table([a for a in COMMON_ARGUMENTS if a.name not in doc.refused], defaults_of(PumaEnv.__init__)),
        *(f"\n`{name}` is refused on this task: {why}." for name, why in doc.refused.items()),
    ]
    if doc.notes:
        sections += ["", doc.notes]
    return "\n".join(sections) + "\n"


BEGIN, END = "<!-- generated: the id pages -->", "<!-- /generated -->"


def environments_document() -> str:
    """Every registered id's page: the generated part of ``docs/environments.md``."""
    return "\n".join(environment_page(env_id) for env_id in REGISTRATIONS)


def update_document(path: str | Path) -> None:
    """Rewrite the generated part of ``path`` (between ``BEGIN`` and ``END``) from the code."""
    path = Path(path)
    text = path.read_text()
    if BEGIN not in text or END not in text:
        raise ValueError(f"{path} has no {BEGIN} ... {END} block")
    head, rest = text.split(BEGIN, 1)
    _, tail = rest.split(END, 1)
    path.write_text(f"{head}{BEGIN}\n{environments_document()}{END}{tail}")


if __name__ == "__main__":
    # python -m puma_gym.envs.docs docs/environments.md
    import sys

    update_document(sys.argv[1])
