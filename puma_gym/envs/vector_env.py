"""``PumaVectorEnv``: N arms in one ``gymnasium.vector.VectorEnv``, stepped in one batched MuJoCo call.

The physics of all N arms runs in ``mujoco.batch.Batch`` (its thread pool, each simulation's
whole integration state kept, so every arm's trajectory is bit-identical to a single
``PumaEnv``'s). Everything after the physics is the single env's own code run over the batch
axis: the measurement (``puma_gym.tasks.measurement``), the references on the control grid
(``puma_gym.tasks.reference_tables``), the task's success rule and its objective
(``puma_gym.tasks.objectives``), each written once over the float and the numpy backend. Every
task and objective runs here, a user's own included, the minimum-time task too. Registered as every
id's ``vector_entry_point``:
``gym.make_vec("PumaCircle-v0", num_envs=256, vectorization_mode="vector_entry_point")``.
"""

from __future__ import annotations

import math
import os
from typing import Any

import mujoco
import numpy as np
from gymnasium.error import ResetNeeded
from gymnasium.spaces import Box
from gymnasium.utils import seeding
from gymnasium.vector import AutoresetMode, VectorEnv
from gymnasium.vector.utils import batch_space
from mujoco.batch import Batch, SimulationError

from puma_gym.envs import rendering
from puma_gym.envs.actuation import MotorQueue
from puma_gym.envs.arguments import RANGES, settings_and_task_kwargs
from puma_gym.envs.arm_config import ArmConfig
from puma_gym.envs.step import checked_actions, diverged_step, judge, step_info
from puma_gym.formulas import NUMPY
from puma_gym.tasks import EpisodeReferences, Progress
from puma_gym.tasks.measurement import Measurement, measure, tool_state, with_noise
from puma_gym.tasks.objectives import common_info
from puma_gym.tasks.reference_tables import ReferenceBatch, control_times
from puma_gym.validation import Interval

NUM_ENVS_RANGE = Interval(1, 65_536, integer=True)
THREADS_RANGE = Interval(1, 1024, integer=True)
AUTORESET_MODES = {"next_step": AutoresetMode.NEXT_STEP, "same_step": AutoresetMode.SAME_STEP}


class PumaVectorEnv(VectorEnv):
    """``num_envs`` arms of ``PumaEnv(task, **kwargs)`` stepped as one batch.

    Args:
        num_envs: how many arms, in [1, 65536].
        task, **kwargs: as for ``PumaEnv`` (every id's kwargs: friction_scale, payload, laps,
            profile, reset noise, goal="random", ...); every arm runs the same task, each with its
            own seeded episodes (``reset(seed=s)`` seeds arm i with s + i, as Gymnasium's vector
            envs do).
        autoreset_mode: "next_step" (Gymnasium's default: an arm that ended is reset by the next
            ``step``, which returns its first observation with reward 0) or "same_step" (what
            stable-baselines3 needs: it is reset within the step that ended it, and its last
            observation and info are in ``info["final_obs"]`` and ``info["final_info"]``).
        num_threads: threads of the batch's pool, in [1, 1024] (default: the machine's cores).
            For one process per core (several trainings side by side), pass 1.
        render_mode, width, height, camera_name, camera_id, render_quality: as for ``PumaEnv``
            ("rgb_array" or "depth_array"); ``render()`` returns the first arm's frame.

    Attributes: ``config`` (the ``ArmConfig`` every arm shares: its ``settings``, ``model``,
    ``robot``, ``task`` and ``objective``, also attributes of their own), ``num_threads``.
    """

    def __init__(
        self,
        num_envs: int,
        task: Any = "circle",
        *,
        autoreset_mode: str | AutoresetMode = "next_step",
        num_threads: int | None = None,
        render_mode: str | None = None,
        **kwargs: Any,
    ) -> None:
        self.num_envs = n = NUM_ENVS_RANGE.check(num_envs, "num_envs")
        modes = {**AUTORESET_MODES, **{m.value: m for m in AUTORESET_MODES.values()}}
        mode = autoreset_mode.value if isinstance(autoreset_mode, AutoresetMode) else autoreset_mode
        if mode not in modes:
            raise ValueError(
                f"autoreset_mode must be one of {sorted(AUTORESET_MODES)} (or an AutoresetMode), got {autoreset_mode!r}"
            )
        threads = THREADS_RANGE.check((os.cpu_count() or 1) if num_threads is None else num_threads, "num_threads")
        frames = rendering.pop_render_options(kwargs)
        rendering.check_rendering(render_mode, frames["render_quality"])
        self.config = config = ArmConfig.build(task, *settings_and_task_kwargs(kwargs))
        self.task, self.objective, self.settings = config.task, config.objective, config.settings
        self.robot, self.model, self.dt, self.render_mode = config.robot, config.model, config.dt, render_mode
        fps = int(np.round(1.0 / self.dt))
        self.metadata = {**rendering.PUMA_METADATA, "render_fps": fps, "autoreset_mode": modes[mode]}
        size = self.objective.observation_size
        self.single_observation_space = Box(-np.inf, np.inf, (size,), np.float64)
        self.single_action_space = Box(-1.0, 1.0, (3,), np.float32)
        self.observation_space = batch_space(self.single_observation_space, n)
        self.action_space = batch_space(self.single_action_space, n)
        camera_id = frames["camera_id"]
        self._render = (
            RANGES["width"].check(frames["width"], "width"),
            RANGES["height"].check(frames["height"], "height"),
            rendering.camera_index(self.model, frames["camera_name"] if camera_id is None else None, camera_id),
            frames["render_quality"],
        )
        self._frame_renderer: rendering.FrameRenderer | None = None
        self._batch = Batch(self.model, n, nthread=threads)
        self.num_threads = self._batch.nthread
        self._bind()
        self._ctrl_per_action = self.robot.torque_limits / self.model.actuator_gear[:, 0]
        self._motors = MotorQueue(n, self.settings.action_delay, self.settings.torque_limit_scale)
        self._rngs: list[np.random.Generator] = [np.random.default_rng() for _ in range(n)]
        grid = control_times(float(self.model.opt.timestep), config.frame_skip, config.longest_episode)
        self._references = ReferenceBatch(n, grid)
        self._values = EpisodeValues(n)
        self._steps = np.zeros(n, dtype=np.int64)
        self._episode_steps = np.full(n, self.task.steps, dtype=np.int64)
        self._memory = np.zeros(n)
        self._goals = np.zeros((n, 3))
        self._warnings = np.zeros(n)
        self._observations = np.zeros((n, size))
        self._reset_infos: list[dict[str, Any]] = [{} for _ in range(n)]
        self._autoreset = np.zeros(n, dtype=bool)
        self._started = False
        self._state_copy: tuple[np.ndarray, np.ndarray] | None = None  # (q, qd) of the current state

    def _bind(self) -> None:
        batch = self._batch
        self._qpos, self._qvel, self._ctrl, self._time = (batch.bind(f) for f in ("qpos", "qvel", "ctrl", "time"))

    # ---------------------------------------------------------------- reset
    def reset(self, *, seed: int | list[int] | None = None, options: dict[str, Any] | list | None = None):
        """Reset every arm; ``seed`` s seeds arm i with s + i (or a list gives each arm its seed);
        ``options`` go to every arm's task reset (as ``PumaEnv.reset``'s), or a list gives each arm
        its own (a bank's episode index, say); autoresets take none."""
        if isinstance(options, (list, tuple)) and len(options) != self.num_envs:
            raise ValueError(f"options must be one dict or {self.num_envs} of them, got {len(options)}")
        if seed is not None:
            seeds = (
                list(seed) if isinstance(seed, (list, tuple, np.ndarray)) else [seed + i for i in range(self.num_envs)]
            )
            if len(seeds) != self.num_envs:
                raise ValueError(f"seed must be one int or {self.num_envs} of them, got {len(seeds)}")
            self._rngs = [seeding.np_random(int(s))[0] for s in seeds]
        every = np.ones(self.num_envs, dtype=bool)
        self._reset_envs(every, options)
        self._started = True
        self._autoreset[:] = False
        state = self._measure()
        observations = self._observe(state, keep=~every)
        return observations.copy(), _masked(self._reset_info(state, every), every)

    def _reset_envs(self, mask: np.ndarray, options: dict[str, Any] | list | None = None) -> None:
        """Draw the arms' episodes and put them at rest at their starts (as PumaEnv.reset does)."""
        ids = np.flatnonzero(mask).astype(np.int32)
        each = options if isinstance(options, (list, tuple)) else [options] * self.num_envs
        episodes = [self.task.draw(self._rngs[i], each[i]) for i in ids]
        self._batch.reset(ids, stage=mujoco.mjtStage.mjSTAGE_NONE)
        self._state_copy = None  # the arms' states are set below
        for i, episode in zip(ids, episodes):
            self._start_episode(int(i), episode)
        self._steps[mask] = 0
        self._motors.reset(mask)
        self._memory[mask] = self.task.success.initial()
        self._warnings[mask] = self._warning_counts()[mask]

    def _start_episode(self, i: int, episode: EpisodeReferences) -> None:
        if episode.goal is None and self.task.success.needs_goal:
            raise ValueError(f"the success rule {type(self.task.success).__name__} needs the episode's goal")
        steps = episode.steps or self.task.steps
        if steps > self.config.longest_episode:
            raise ValueError(
                f"an episode of {steps} steps is longer than the task's longest, {self.config.longest_episode}"
            )
        self._references.set(i, episode)
        self._values.set(i, self.objective.episode_values(episode, self.robot))
        self._reset_infos[i] = self.objective.reset_info(episode)
        self._episode_steps[i] = steps
        self._qpos[i], self._qvel[i] = episode.start, 0.0
        self._goals[i] = 0.0 if episode.goal is None else episode.goal

    def _warning_counts(self) -> np.ndarray:
        return self._batch.warning[:, :, 1].sum(axis=1)  # mjWarningStat is (lastinfo, number)

    # ---------------------------------------------------------------- step
    def step(self, actions: np.ndarray):
        if not self._started:
            raise ResetNeeded("call reset() before step(): each arm's episode is drawn at reset")
        actions = checked_actions(actions, self.num_envs)
        n = self.num_envs
        same_step = self.metadata["autoreset_mode"] is AutoresetMode.SAME_STEP
        restarting = np.zeros(n, dtype=bool) if same_step else self._autoreset.copy()
        stepping = ~restarting
        if restarting.any():
            self._reset_envs(restarting)
        commands = self._motors.command(actions, stepping)
        diverged = self._advance(stepping, commands)
        values = self._values.view()
        state = self._measure()
        measured = stepping & ~diverged
        measured = True if measured.all() else measured  # True: the common step, nothing to mask
        goals, steps = list(self._goals.T), (self._steps, self._episode_steps)
        judged = judge(self.config, state, list(commands.T), *steps, self._memory, goals, values, NUMPY, measured)
        self._memory, success, progress = judged.progress.memory, judged.success, judged.progress
        observations = self._observe(state, keep=diverged)
        info = step_info(self.config, state, judged, commands * self.robot.torque_limits, values, NUMPY)
        step_infos = {key: value if type(value) is np.ndarray else np.asarray(value) for key, value in info.items()}
        terminated, truncated, rewards = judged.terminated | diverged, judged.truncated, judged.reward
        if diverged.any():  # the worst reward, infinite errors, the last ctrl: never NaN
            time = np.where(np.isfinite(state.time), state.time, 0.0)
            torque = np.nan_to_num(self._ctrl * self.model.actuator_gear[:, 0])
            lost, worst = diverged_step(self.config, progress, values, time, torque, NUMPY)
            for key, value in lost.items():
                rows = diverged[:, None] if np.ndim(value) == 2 else diverged
                step_infos[key] = np.where(rows, value, step_infos[key])
            rewards = np.where(diverged, worst, rewards)
        rewards = np.where(stepping, rewards, 0.0)
        done = terminated | truncated
        ending = done.any()
        final = self.objective.final_info(progress, values, success, NUMPY) if ending else {}
        if not (ending or restarting.any()):  # the common step: every arm stepped, none ended
            infos = _unmasked(step_infos)
        else:
            infos = _merge(_masked(step_infos, stepping), _masked(final, done))
        if restarting.any():
            infos = _merge(infos, _masked(self._reset_info(state, restarting), restarting))
        if same_step and ending:
            final_observations = np.full(n, None, dtype=object)
            for i in np.flatnonzero(done):
                final_observations[i] = observations[i].copy()
            final_info = _merge(_masked(step_infos, done), _masked(final, done))  # the arms' last step info
            self._reset_envs(done)
            state = self._measure()
            observations = self._observe(state, keep=~done, previous=observations)
            infos = _merge(_masked(step_infos, stepping & ~done), _masked(self._reset_info(state, done), done))
            infos.update(final_obs=final_observations, _final_obs=done.copy(), final_info=final_info)
            infos["_final_info"] = done.copy()
        self._autoreset = done
        return observations.copy(), rewards, terminated, truncated, infos

    def _advance(self, mask: np.ndarray, actions: np.ndarray) -> np.ndarray:
        """One control step of the arms in ``mask``; returns which diverged (they keep their last observation)."""
        diverged = np.zeros(self.num_envs, dtype=bool)
        if mask.all():  # the common step: every arm, no index arrays
            ids = None
            self._ctrl[:] = actions * self._ctrl_per_action
        else:
            ids = np.flatnonzero(mask).astype(np.int32)
            if not ids.size:
                return diverged
            self._ctrl[ids] = actions[ids] * self._ctrl_per_action
        self._state_copy = None  # the state changes now
        try:
            # No stage after the step: the measurement needs only qpos and qvel (the analytic kinematics).
            self._batch.step(ids, nstep=self.config.frame_skip)
        except SimulationError as error:  # MuJoCo failed on those arms: they kept their state
            diverged[error.ids] = True
        # One sum per arm is non-finite iff an entry is (or the state is astronomically large: diverged too).
        q, qd = self._joint_state()
        finite = np.isfinite(q.sum(axis=0) + qd.sum(axis=0))
        # A non-finite state or a new MuJoCo warning (MuJoCo resets a state it cannot integrate).
        diverged |= mask & (~finite | (self._warning_counts() != self._warnings))
        self._steps[mask & ~diverged] += 1
        return diverged

    # ---------------------------------------------------------------- what every arm measures
    def _joint_state(self) -> tuple[np.ndarray, np.ndarray]:
        """Every arm's (q, qd) as two contiguous (3, n) copies, read once per state (the batch's own
        arrays are strided views, slow for every formula below)."""
        if self._state_copy is None:
            self._state_copy = self._qpos.T.copy(), self._qvel.T.copy()
        return self._state_copy

    def _measure(self) -> Measurement:
        """Every arm's state after its last call and its references at its time (``PumaEnv._measure``'s)."""
        # Each joint's column as its own contiguous array: every formula below runs on whole rows.
        positions, velocities = self._joint_state()
        q, qd, time = list(positions), list(velocities), np.array(self._time)
        x, xd = tool_state(self.robot.params, q, qd, NUMPY)
        rows = self._references.values_at(time, self._steps).T
        references = (
            (list(rows[0:3]), list(rows[3:6]), list(rows[6:9])),
            (
                list(rows[9:12]),
                list(rows[12:15]),
                list(rows[15:18]),
            ),
        )
        return measure(time, q, qd, x, xd, references, self.task.error_space)

    def _observe(self, state: Measurement, keep: np.ndarray, previous: np.ndarray | None = None) -> np.ndarray:
        """Every arm's observation from ``state``; the arms in ``keep`` keep their previous one."""
        noise = self.settings.observation_noise
        if noise:  # each arm's draw from its own generator, as its single env would draw it
            draws = np.zeros((self.num_envs, 6))
            for i in np.flatnonzero(~keep):
                draws[i] = self._rngs[i].normal(0.0, noise, 6)
            state = with_noise(state, list(draws.T), self.robot.params, self.task.error_space, NUMPY)
        progress = Progress(self._steps, self._episode_steps, self._memory)
        fresh = NUMPY.pack(self.objective.observe(state, progress, self._values.view(), NUMPY))
        if keep.any():
            previous = self._observations if previous is None else previous
            fresh = np.where(keep[:, None], previous, fresh)
        self._observations = fresh
        return fresh

    def _reset_info(self, state: Measurement, arms: np.ndarray) -> dict[str, np.ndarray]:
        """What a reset arm's info holds (``PumaEnv``'s reset info), for every arm (meaningful in ``arms``)."""
        info = common_info(state, np.zeros(self.num_envs, dtype=bool), NUMPY)
        for key in dict.fromkeys(k for i in np.flatnonzero(arms) for k in self._reset_infos[i]):
            info[key] = _column([self._reset_infos[i].get(key) for i in range(self.num_envs)])
        return info

    # ---------------------------------------------------------------- rendering, closing
    def render(self) -> np.ndarray | None:
        """The first arm's frame (``render_mode`` "rgb_array" or "depth_array"), as its single env draws it."""
        if self.render_mode is None:
            return None
        if self.render_mode == "human":
            raise ValueError("render_mode 'human' is not supported by the vector env: use 'rgb_array'")
        if self._frame_renderer is None:
            width, height, camera, quality = self._render
            self.model.vis.global_.offwidth = max(self.model.vis.global_.offwidth, width)
            self.model.vis.global_.offheight = max(self.model.vis.global_.offheight, height)
            self._frame_data = mujoco.MjData(self.model)
            self._frame_renderer = rendering.FrameRenderer(self.model, width, height, camera, quality)
        data, episode = self._frame_data, self._references.episodes[0]
        data.qpos[:], data.qvel[:], data.time = self._qpos[0], self._qvel[0], float(self._time[0])
        mujoco.mj_forward(self.model, data)
        target = episode.values_at(data.time)[1][0]
        return self._frame_renderer.render(data, episode.outline, target, depth=self.render_mode == "depth_array")

    def close_extras(self, **kwargs: Any) -> None:
        renderer, self._frame_renderer = self._frame_renderer, None
        if renderer is not None:
            renderer.close()


class EpisodeValues:
    """The objective's episode constants of n arms (``Objective.episode_values``), each set at its
    arm's reset, read back over the batch: a float as (n,), three floats as three (n,) columns, a
    string as an (n,) object array."""

    def __init__(self, count: int) -> None:
        self._count = count
        self._arrays: dict[str, np.ndarray] = {}
        self._view: dict[str, Any] | None = None

    def set(self, index: int, values: dict[str, Any]) -> None:
        for key, value in values.items():
            if key not in self._arrays:
                if isinstance(value, str):
                    self._arrays[key] = np.full(self._count, "", dtype=object)
                else:
                    self._arrays[key] = np.zeros((self._count, *np.shape(value)))
            self._arrays[key][index] = value
        self._view = None

    def view(self) -> dict[str, Any]:
        if self._view is None:
            self._view = {key: list(array.T) if array.ndim == 2 else array for key, array in self._arrays.items()}
        return self._view


def _column(values: list[Any]) -> np.ndarray:
    """One info entry of every arm as an array: numbers as float (None as nan), anything else as objects."""
    if all(v is None or (isinstance(v, (int, float)) and not isinstance(v, bool)) for v in values):
        return np.array([math.nan if v is None else float(v) for v in values])
    return np.array(values, dtype=object)


def _unmasked(values: dict[str, np.ndarray]) -> dict[str, Any]:
    """Gymnasium's vector info when every arm has every key."""
    info = dict(values)
    mask = np.ones(len(values["time"]), dtype=bool)
    for key in values:
        info[f"_{key}"] = mask.copy()
    return info


def _masked(values: dict[str, np.ndarray], mask: np.ndarray) -> dict[str, Any]:
    """Gymnasium's vector info for the arms in ``mask``: each value zeroed elsewhere, with its ``_key`` mask."""
    info = {}
    for key, value in values.items():
        value = np.asarray(value)
        if value.dtype == object:
            info[key] = np.where(mask, value, None)
        else:
            info[key] = np.where(mask[:, None] if value.ndim == 2 else mask, value, np.zeros_like(value))
        info[f"_{key}"] = mask.copy()
    return info


def _merge(first: dict[str, Any], second: dict[str, Any]) -> dict[str, Any]:
    """The vector infos of two disjoint sets of arms in one, key by key (masks or-ed); a key no arm has is left out."""
    merged = {}
    for key in dict.fromkeys([k for k in (*first, *second) if not k.startswith("_")]):
        parts = [(info[key], info[f"_{key}"]) for info in (first, second) if key in info and info[f"_{key}"].any()]
        if not parts:
            continue
        value, mask = parts[0][0].copy(), parts[0][1].copy()
        for other, other_mask in parts[1:]:
            value = value.astype(np.result_type(value.dtype, other.dtype))
            value[other_mask] = other[other_mask]
            mask |= other_mask
        merged[key], merged[f"_{key}"] = value, mask
    return merged
