"""The shared base of the puma_gym tasks: stepping, observation, reward terms, divergence, rendering.

A task subclass provides its starting state and its references (``reset_model``,
``_references``), the space its tracking error is measured in, and its success test; everything
else is common, so the three tasks observe, reward and end the same way.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from pathlib import Path
from typing import Any, ClassVar

import mujoco
import numpy as np
from gymnasium.envs.mujoco import MujocoEnv
from gymnasium.spaces import Box
from gymnasium.utils import EzPickle

from puma_gym.envs.arguments import MAX_EPISODE_TIME, RANGES, SCALE_RANGE, Argument, arguments_table
from puma_gym.envs.rendering import RENDER_QUALITIES, FrameRenderer, camera_index, human_markers
from puma_gym.models import SCENE_XML, TOOL_SITE, load_model
from puma_gym.robot import Puma
from puma_gym.trajectories import JOINT, TASK, Space
from puma_gym.validation import Interval, finite_vector, is_real

# Observation layout shared by every task (see each env's docstring for the entry-by-entry table).
OBSERVATION_BLOCKS = (
    ("q", 3),  # joint angles, rad
    ("qd", 3),  # joint velocities, rad/s
    ("x", 3),  # tool pose (x, z, alpha), m m rad
    ("xd", 3),  # tool pose velocity, m/s m/s rad/s
    ("joint_reference", 9),  # q_ref, qd_ref, qdd_ref
    ("task_reference", 9),  # x_ref, xd_ref, xdd_ref
    ("error", 3),  # tracking error in the task's own space
    ("error_rate", 3),
    ("time_remaining", 1),  # s
)
OBSERVATION_SIZE = sum(size for _, size in OBSERVATION_BLOCKS)
OBSERVATION_SLICES = {
    name: slice(start, start + size)
    for (name, size), start in zip(
        OBSERVATION_BLOCKS, np.cumsum([0] + [size for _, size in OBSERVATION_BLOCKS]).tolist()
    )
}
DEFAULT_SIZE = 480


# The documented entries (description, name, unit): the tests compute each by name independently.
_JOINTS, _TASK = ("shoulder", "elbow", "wrist"), (("x", "tool x"), ("z", "tool z"), ("alpha", "hand angle"))
_STATE_ROWS = (
    [(f"{j} angle", f"q_{j}", "rad") for j in _JOINTS]
    + [(f"{j} velocity", f"qd_{j}", "rad/s") for j in _JOINTS]
    + [("tool x", "tool_x", "m"), ("tool z", "tool_z", "m"), ("hand angle alpha = q1 + q2 + q3", "tool_alpha", "rad")]
    + [("tool x velocity", "tool_vx", "m/s"), ("tool z velocity", "tool_vz", "m/s")]
    + [("hand angular velocity", "tool_valpha", "rad/s")]
    + [(f"reference {j} angle", f"ref_q_{j}", "rad") for j in _JOINTS]
    + [(f"reference {j} velocity", f"ref_qd_{j}", "rad/s") for j in _JOINTS]
    + [(f"reference {j} acceleration", f"ref_qdd_{j}", "rad/s^2") for j in _JOINTS]
    + [
        ("reference tool x", "ref_x", "m"),
        ("reference tool z", "ref_z", "m"),
        ("reference hand angle", "ref_alpha", "rad"),
    ]
    + [("reference tool x velocity", "ref_vx", "m/s"), ("reference tool z velocity", "ref_vz", "m/s")]
    + [("reference hand angular velocity", "ref_valpha", "rad/s")]
    + [("reference tool x acceleration", "ref_ax", "m/s^2"), ("reference tool z acceleration", "ref_az", "m/s^2")]
    + [("reference hand angular acceleration", "ref_aalpha", "rad/s^2")]
)
_ERROR_ROWS = {
    "joint": [(f"{j} error q - q_ref", f"err_{j}", "rad") for j in _JOINTS]
    + [(f"{j} velocity error qd - qd_ref", f"err_rate_{j}", "rad/s") for j in _JOINTS],
    "task": [(f"{label} error x - x_ref", f"err_{c}", "rad" if c == "alpha" else "m") for c, label in _TASK]
    + [(f"{label} velocity error", f"err_rate_{c}", "rad/s" if c == "alpha" else "m/s") for c, label in _TASK],
}
_ACTION_TABLE = """| Num | Action | Min | Max | Name (in the XML file) | Joint | Unit |
|---|---|---|---|---|---|---|
| 0 | shoulder torque / 156.4 N m | -1 | 1 | shoulder_motor | hinge | torque (N m) / limit |
| 1 | elbow torque / 89.4 N m | -1 | 1 | elbow_motor | hinge | torque (N m) / limit |
| 2 | wrist torque / 20.1 N m | -1 | 1 | wrist_motor | hinge | torque (N m) / limit |"""


def observation_table(error_space: Space) -> str:
    """The observation table of an env whose tracking error is measured in ``error_space``."""
    rows = [*_STATE_ROWS, *_ERROR_ROWS[error_space.name], ("time left in the episode", "time_remaining", "s")]
    assert len(rows) == OBSERVATION_SIZE
    lines = ["| Num | Observation | Min | Max | Name | Unit |", "|---|---|---|---|---|---|"]
    lines += [f"| {i} | {what} | -Inf | Inf | {name} | {unit} |" for i, (what, name, unit) in enumerate(rows)]
    return "\n".join(lines)


def documented(cls: type) -> type:
    """Fill the generated tables into an env's docstring (its ACTION_TABLE, OBSERVATION_TABLE and
    ARGUMENTS_TABLE lines)."""
    if cls.__doc__ is None:  # python -OO strips docstrings
        return cls
    indent = "    "
    tables = {
        "ACTION_TABLE": _ACTION_TABLE,
        "OBSERVATION_TABLE": observation_table(cls.primary_space),
        "ARGUMENTS_TABLE": arguments_table(cls),
    }
    for marker, table in tables.items():
        cls.__doc__ = cls.__doc__.replace(f"{indent}{marker}", "\n".join(indent + line for line in table.splitlines()))
    return cls


Values = list[float]
Reference = tuple[Values, Values, Values]  # position, velocity, acceleration


@dataclass
class Measurement:
    """The state after a step and the references at that time, as lists of 3 floats.

    Lists rather than arrays: they are built and read a few times per step, and small numpy arrays
    cost more than the arithmetic on them.
    """

    time: float
    q: Values
    qd: Values
    x: Values
    xd: Values
    joint_reference: Reference
    task_reference: Reference
    error: Values
    error_rate: Values


class PumaEnv(MujocoEnv, EzPickle):
    """Common machinery of the puma_gym tasks; see ``PumaReachEnv`` and ``PumaCircleEnv``."""

    metadata: ClassVar[dict[str, Any]] = {"render_modes": ["human", "rgb_array", "depth_array"]}
    # The task's own space (where its error and reward are measured) and the scales that
    # normalise that error and its rate in the reward (units of that space).
    primary_space: ClassVar[Space] = TASK
    default_tracking_scale: ClassVar[tuple[float, float, float]] = (0.05, 0.05, 0.5)
    default_velocity_scale: ClassVar[tuple[float, float, float]] = (0.25, 0.25, 2.5)
    # The task's own kwargs, documented before the common ones in its Arguments table.
    task_arguments: ClassVar[tuple[Argument, ...]] = ()

    def __init__(
        self,
        *,
        xml_file: str | None = None,
        frame_skip: int = 2,
        friction: bool = False,
        payload: float = 0.0,
        reset_noise_scale: float = 0.0,
        tracking_weight: float = 1.0,
        velocity_weight: float = 0.1,
        control_weight: float = 0.05,
        tracking_scale: tuple[float, float, float] | None = None,
        velocity_scale: tuple[float, float, float] | None = None,
        render_mode: str | None = None,
        width: int = DEFAULT_SIZE,
        height: int = DEFAULT_SIZE,
        camera_name: str | None = None,
        camera_id: int | None = None,
        render_quality: str = "fast",
    ) -> None:
        frame_skip = RANGES["frame_skip"].check(frame_skip, "frame_skip")
        if not isinstance(friction, bool):
            raise ValueError(f"friction must be True or False, got {friction!r}")
        payload = RANGES["payload"].check(payload, "payload")
        if render_mode is not None and render_mode not in self.metadata["render_modes"]:
            raise ValueError(f"render_mode must be None or one of {self.metadata['render_modes']}, got {render_mode!r}")
        if render_quality not in RENDER_QUALITIES:
            raise ValueError(f"render_quality must be one of {RENDER_QUALITIES}, got {render_quality!r}")
        width, height = RANGES["width"].check(width, "width"), RANGES["height"].check(height, "height")
        # Checked against the task's start by _check_reset_noise, once the task knows it.
        if not (is_real(reset_noise_scale) and reset_noise_scale >= 0.0):
            raise ValueError(f"reset_noise_scale must be a number >= 0 rad, got {reset_noise_scale!r}")
        self._reset_noise_scale = float(reset_noise_scale)
        self._weights = {
            "tracking": RANGES["tracking_weight"].check(tracking_weight, "tracking_weight"),
            "velocity": RANGES["velocity_weight"].check(velocity_weight, "velocity_weight"),
            "control": RANGES["control_weight"].check(control_weight, "control_weight"),
        }
        self._tracking_scale = self._scale(tracking_scale, self.default_tracking_scale, "tracking_scale").tolist()
        self._velocity_scale = self._scale(velocity_scale, self.default_velocity_scale, "velocity_scale").tolist()
        # None: the bundled scene. Resolved now: Gymnasium would look a relative path up in its own assets.
        self.xml_file = None if xml_file is None else str(Path(xml_file).expanduser().resolve())
        self._friction, self._payload = friction, payload

        MujocoEnv.__init__(
            self,
            str(SCENE_XML if self.xml_file is None else self.xml_file),
            frame_skip,
            observation_space=Box(-np.inf, np.inf, (OBSERVATION_SIZE,), np.float64),
            render_mode=render_mode,
            width=width,
            height=height,
            # Validated and resolved below, once the model is loaded (Gymnasium's renderer takes
            # an unknown name for the free camera, and an id out of range ends the process).
            camera_name=None,
            camera_id=-1,
        )
        self._camera = camera_index(self.model, camera_name if camera_id is None else None, camera_id)
        self.mujoco_renderer.camera_id = self._camera  # the "human" window's view
        self._render_quality = render_quality
        self._frame_renderer: FrameRenderer | None = None
        self.metadata = {**self.metadata, "render_fps": int(np.round(1.0 / self.dt))}
        self._dt = self.dt  # the property reads model.opt through the bindings each time
        self.action_space = Box(-1.0, 1.0, (3,), np.float32)
        self.robot = Puma.from_model(self.model)
        self._params = self.robot.params
        self._torque_limit_list = self.robot.torque_limits.tolist()
        # ctrl per unit of normalised action: the torque limit over the motor's gear.
        self._ctrl_per_action = (self.robot.torque_limits / self.model.actuator_gear[:, 0]).tolist()
        # Views into MjData, looked up once: the bindings' attribute access costs per call.
        self._qpos, self._qvel, self._ctrl = self.data.qpos, self.data.qvel, self.data.ctrl
        self._warning_stats = self.data.warning
        self._tool_xpos = self.data.site_xpos[self.model.site(TOOL_SITE).id]
        self._joint_anchors = self.data.xanchor  # the model's only joints, in JOINT_NAMES order
        self._alpha_offset = self._params.link_angle_at_zero[2] + self._params.tool_angle
        self._steps = 0
        self._warnings = 0
        self._last_observation = np.zeros(OBSERVATION_SIZE)
        self._path_markers = np.zeros((0, 3))

    @staticmethod
    def _scale(value, default, name: str) -> np.ndarray:
        scale = finite_vector(default if value is None else value)
        if scale is None or not all(SCALE_RANGE.contains(s) for s in scale):
            raise ValueError(f"{name} must be 3 finite numbers in {SCALE_RANGE}, got {value!r}")
        return scale

    def _check_reset_noise(self, start: np.ndarray) -> None:
        """Refuse start noise that could put the arm outside its joint limits from ``start`` (3,) rad."""
        limits = self.robot.joint_limits
        room = float(np.min(np.minimum(start - limits[:, 0], limits[:, 1] - start)))
        allowed = Interval(0, max(0.0, math.floor(room * 1e4) / 1e4), "rad")  # stated to 0.1 mrad, rounded down
        if not allowed.contains(self._reset_noise_scale):
            raise ValueError(
                f"reset_noise_scale must be in {allowed} for this task: the start {np.round(start, 4).tolist()} rad "
                f"is that far from its nearest joint limit, got {self._reset_noise_scale!r}"
            )

    @staticmethod
    def _check_episode_time(duration: float, what: str) -> None:
        if duration > MAX_EPISODE_TIME:
            raise ValueError(f"{what} lasts {duration:.6g} s, longer than the longest episode, {MAX_EPISODE_TIME:g} s")

    def _initialize_simulation(self) -> tuple[mujoco.MjModel, mujoco.MjData]:
        # The variants (friction, payload) are applied to the model file, never to a copy of it.
        model = load_model(self.xml_file, friction=self._friction, payload=self._payload)
        model.vis.global_.offwidth = max(model.vis.global_.offwidth, self.width)
        model.vis.global_.offheight = max(model.vis.global_.offheight, self.height)
        return model, mujoco.MjData(model)

    # ---------------------------------------------------------------- what a task provides
    @property
    def episode_steps(self) -> int:
        """Control steps in one episode (the task truncates itself after this many)."""
        raise NotImplementedError

    @property
    def seed_independent(self) -> bool:
        """Whether episodes do not depend on the reset seed: the seeded generator only draws the
        start noise (and Reach's random goal), so without them every seed gives the same episode."""
        return self._reset_noise_scale == 0.0

    def _references(self, time: float) -> tuple[Reference, Reference]:
        """Joint-space and task-space reference at ``time`` (s): (position, velocity, acceleration) lists."""
        raise NotImplementedError

    def _is_success(self, state: Measurement) -> bool:
        raise NotImplementedError

    # ---------------------------------------------------------------- the step
    def step(self, action: np.ndarray) -> tuple[np.ndarray, float, bool, bool, dict[str, Any]]:
        action = self._validated_action(action)
        self._ctrl[:] = [a * scale for a, scale in zip(action, self._ctrl_per_action)]
        mujoco.mj_step(self.model, self.data, nstep=self.frame_skip)
        mujoco.mj_kinematics(self.model, self.data)  # refresh site poses after the step
        q, qd = self._qpos.tolist(), self._qvel.tolist()
        if self._diverged(q, qd):
            return self._diverged_step()
        self._steps += 1
        state = self._measure(q, qd)
        observation = self._get_obs(state)
        reward, reward_info = self._get_rew(state, action)
        torque = np.array([a * limit for a, limit in zip(action, self._torque_limit_list)])
        info = {**reward_info, **self._get_info(state), "torque": torque}
        if self.render_mode == "human":
            self.render()
        return observation, reward, False, self._steps >= self.episode_steps, info

    def _validated_action(self, action: np.ndarray) -> Values:
        """The action as 3 floats clipped to [-1, 1]; ValueError for a wrong shape or NaN/inf."""
        array = np.asarray(action)
        if array.shape != (3,) or array.dtype.kind not in "iuf":
            raise ValueError(f"action must be 3 real numbers in [-1, 1], got shape {array.shape} {array.dtype}")
        a0, a1, a2 = array.tolist()
        if not (math.isfinite(a0) and math.isfinite(a1) and math.isfinite(a2)):
            raise ValueError(f"action must be finite, got {array}")
        # Finite out-of-range actions saturate, as the motors would (documented).
        return [min(1.0, max(-1.0, a0)), min(1.0, max(-1.0, a1)), min(1.0, max(-1.0, a2))]

    def _get_rew(self, state: Measurement, action: Values) -> tuple[float, dict[str, float]]:
        """Bounded penalties: each term lies in [-weight, 0], so a good controller earns about [-1, 0]."""
        (e0, e1, e2), (s0, s1, s2) = state.error, self._tracking_scale
        tracking = math.tanh(math.hypot(e0 / s0, e1 / s1, e2 / s2))
        (e0, e1, e2), (s0, s1, s2) = state.error_rate, self._velocity_scale
        velocity = math.tanh(math.hypot(e0 / s0, e1 / s1, e2 / s2))
        a0, a1, a2 = action
        control = (a0 * a0 + a1 * a1 + a2 * a2) / 3.0
        terms = {
            "reward_tracking": -self._weights["tracking"] * tracking,
            "reward_velocity": -self._weights["velocity"] * velocity,
            "reward_control": -self._weights["control"] * control,
        }
        return terms["reward_tracking"] + terms["reward_velocity"] + terms["reward_control"], terms

    def _measure(self, q: Values, qd: Values) -> Measurement:
        # The refreshed MuJoCo kinematics already hold the tool point and the joint axes, from
        # which x and xd = J qd follow (the Jacobian's columns are perp(tool - joint axis)).
        tx, _, tz = self._tool_xpos.tolist()
        (o0x, _, o0z), (o1x, _, o1z), (o2x, _, o2z) = self._joint_anchors.tolist()
        x = [tx, tz, q[0] + q[1] + q[2] + self._alpha_offset]
        xd = [
            (tz - o0z) * qd[0] + (tz - o1z) * qd[1] + (tz - o2z) * qd[2],
            (o0x - tx) * qd[0] + (o1x - tx) * qd[1] + (o2x - tx) * qd[2],
            qd[0] + qd[1] + qd[2],
        ]
        joint_reference, task_reference = self._references(self.data.time)
        if self.primary_space is JOINT:
            (reference, rate, _), actual, actual_rate = joint_reference, q, qd
        else:
            (reference, rate, _), actual, actual_rate = task_reference, x, xd
        error = [a - r for a, r in zip(actual, reference)]
        error_rate = [a - r for a, r in zip(actual_rate, rate)]
        return Measurement(self.data.time, q, qd, x, xd, joint_reference, task_reference, error, error_rate)

    def _get_obs(self, state: Measurement) -> np.ndarray:
        (jq, jqd, jqdd), (tq, tqd, tqdd) = state.joint_reference, state.task_reference
        remaining = (self.episode_steps - self._steps) * self._dt
        observation = np.array(
            state.q + state.qd + state.x + state.xd + jq + jqd + jqdd + tq + tqd + tqdd
            + state.error + state.error_rate + [remaining]
        )  # fmt: skip
        self._last_observation = observation
        return observation.copy()

    def _get_info(self, state: Measurement) -> dict[str, Any]:
        reference = state.joint_reference if self.primary_space is JOINT else state.task_reference
        (tx, tz, talpha), (jq0, jq1, jq2) = state.task_reference[0], state.joint_reference[0]
        q0, q1, q2 = state.q
        return {
            "position_error": math.hypot(state.x[0] - tx, state.x[1] - tz),
            "orientation_error": abs(state.x[2] - talpha),
            "joint_error": math.hypot(q0 - jq0, q1 - jq1, q2 - jq2),
            "reference": np.array(reference[0]),
            "is_success": self._is_success(state),
            "diverged": False,
            "time": state.time,
        }

    # ---------------------------------------------------------------- divergence
    def _diverged(self, q: Values, qd: Values) -> bool:
        """A non-finite state or a new MuJoCo warning (MuJoCo resets a state it cannot integrate)."""
        # One sum is non-finite iff an entry is (or the state is astronomically large: diverged too).
        return self._warning_count() != self._warnings or not math.isfinite(sum(q) + sum(qd))

    def _warning_count(self) -> int:
        return sum(self._warning_stats.number.tolist())

    def _diverged_step(self) -> tuple[np.ndarray, float, bool, bool, dict[str, Any]]:
        """Terminate with the last finite observation and the worst reward; never NaN."""
        terms = {f"reward_{name}": -weight for name, weight in self._weights.items()}
        info = {
            **terms,
            "position_error": math.inf,
            "orientation_error": math.inf,
            "joint_error": math.inf,
            "reference": np.zeros(3),
            "is_success": False,
            "diverged": True,
            "time": float(self.data.time) if math.isfinite(self.data.time) else 0.0,
            "torque": np.nan_to_num(self._ctrl * self.model.actuator_gear[:, 0]),
        }
        return self._last_observation.copy(), float(sum(terms.values())), True, False, info

    # ---------------------------------------------------------------- reset
    def _noisy(self, qpos: np.ndarray) -> np.ndarray:
        """``qpos`` plus seeded uniform noise of half-width ``reset_noise_scale`` on each joint."""
        return qpos + self.np_random.uniform(-self._reset_noise_scale, self._reset_noise_scale, size=3)

    def _start(self, qpos: np.ndarray) -> np.ndarray:
        """Put the arm at rest at ``qpos`` and start the episode; return the first observation."""
        self.set_state(qpos, np.zeros(3))
        self._steps = 0
        self._warnings = self._warning_count()
        return self._get_obs(self._measure(self._qpos.tolist(), self._qvel.tolist()))

    def _get_reset_info(self) -> dict[str, Any]:
        info = self._get_info(self._measure(self._qpos.tolist(), self._qvel.tolist()))
        info["is_success"] = False
        return info

    # ---------------------------------------------------------------- rendering
    def render(self) -> np.ndarray | None:
        """The frame in ``render_mode``, with the reference path (blue) and the current target (green).

        "rgb_array": (height, width, 3) uint8; "depth_array": (height, width) float32, m; "human"
        draws in a window (needs a display) and returns None.
        """
        if self.render_mode is None:
            return None
        target = self._references(self.data.time)[1][0]
        if self.render_mode == "human":
            viewer = self.mujoco_renderer._get_viewer(self.render_mode)
            for marker in human_markers(self._path_markers[:, :2], target):
                viewer.add_marker(**marker)
            return self.mujoco_renderer.render(self.render_mode)
        if self._frame_renderer is None:
            quality = self._render_quality
            self._frame_renderer = FrameRenderer(self.model, self.width, self.height, self._camera, quality)
        depth = self.render_mode == "depth_array"
        return self._frame_renderer.render(self.data, self._path_markers[:, :2], target, depth=depth)

    def close(self) -> None:
        if self._frame_renderer is not None:
            self._frame_renderer.close()
            self._frame_renderer = None
        super().close()
