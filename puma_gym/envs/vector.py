"""``PumaVectorEnv``: N arms in one ``gymnasium.vector.VectorEnv``, stepped in one batched MuJoCo call.

The physics of all N arms runs in ``mujoco.batch.Batch`` (its thread pool, each simulation's
whole integration state kept, so every arm's trajectory is bit-identical to a single
``PumaEnv``'s); the references, observations, rewards, success flags and infos are computed with
numpy over the batch axis from the task's data (``puma_gym.tasks.batch``), equal to the single
env's to round-off (numpy's transcendental functions may differ from libm's in the last bit).
Registered as every id's ``vector_entry_point``:
``gym.make_vec("PumaCircle-v0", num_envs=256, vectorization_mode="vector_entry_point")``.
"""

from __future__ import annotations

import math
import os
from typing import Any

import mujoco
import numpy as np
from gymnasium.utils import seeding
from gymnasium.vector import AutoresetMode, VectorEnv
from gymnasium.vector.utils import batch_space
from mujoco.batch import Batch, SimulationError

from puma_gym import formulas
from puma_gym.envs.env import PumaEnv
from puma_gym.envs.observation import OBSERVATION_SIZE
from puma_gym.envs.rendering import FrameRenderer
from puma_gym.models import TOOL_SITE
from puma_gym.tasks import TRACKING
from puma_gym.tasks.batch import ReferenceBatch, success_batch
from puma_gym.trajectories import JOINT
from puma_gym.validation import Interval

NUM_ENVS_RANGE = Interval(1, 65_536, integer=True)
AUTORESET_MODES = {"next_step": AutoresetMode.NEXT_STEP, "same_step": AutoresetMode.SAME_STEP}
# Info entries of a stepped env beside those of a reset one.
_STEP_KEYS = ("reward_tracking", "reward_velocity", "reward_control", "torque")
_COMMON_KEYS = ("position_error", "orientation_error", "joint_error", "reference", "is_success", "diverged", "time")


class PumaVectorEnv(VectorEnv):
    """``num_envs`` copies of ``PumaEnv(task, **kwargs)`` stepped as one batch.

    Args:
        num_envs: how many arms, in [1, 65536].
        task, **kwargs: as for ``PumaEnv`` (every id's kwargs: friction, payload, laps, profile,
            reset noise, goal="random", ...); every arm runs the same task, each with its own
            seeded episodes (``reset(seed=s)`` seeds arm i with s + i, as Gymnasium's vector envs do).
        autoreset_mode: "next_step" (Gymnasium's default: an arm that ended is reset by the next
            ``step``, which returns its first observation with reward 0) or "same_step" (what
            stable-baselines3 needs: it is reset within the step that ended it, and its last
            observation and info are in ``info["final_obs"]`` and ``info["final_info"]``).
        num_threads: threads of the batch's pool (default: the machine's cores). For one process
            per core (several trainings side by side), pass 1.
        render_mode: as for ``PumaEnv``; ``render()`` returns the first arm's frame.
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
        self.num_envs = NUM_ENVS_RANGE.check(num_envs, "num_envs")
        modes = {**AUTORESET_MODES, **{m.value: m for m in AUTORESET_MODES.values()}}
        mode = autoreset_mode.value if isinstance(autoreset_mode, AutoresetMode) else autoreset_mode
        if mode not in modes:
            raise ValueError(
                f"autoreset_mode must be one of {sorted(AUTORESET_MODES)} (or an AutoresetMode), got {autoreset_mode!r}"
            )
        threads = (os.cpu_count() or 1) if num_threads is None else num_threads
        threads = Interval(1, 1024, integer=True).check(threads, "num_threads")
        # One PumaEnv holds what every arm shares: the checked kwargs, the model, the task, the renderer.
        self.env = PumaEnv(task, render_mode=render_mode, **kwargs)
        env = self.env
        if env.task.objective != TRACKING:
            env.close()
            raise ValueError(
                f"the native vector env runs the tracking tasks, not the {env.task.objective!r} objective: "
                "use gymnasium.make_vec(env_id, n, vectorization_mode='sync') or 'async'"
            )
        self.task, self.robot, self.dt = env.task, env.robot, env.dt
        self.render_mode = render_mode
        self.metadata = {**env.metadata, "autoreset_mode": modes[mode]}
        self.single_observation_space, self.single_action_space = env.observation_space, env.action_space
        self.observation_space = batch_space(self.single_observation_space, self.num_envs)
        self.action_space = batch_space(self.single_action_space, self.num_envs)
        self._batch = Batch(env.model, self.num_envs, nthread=threads)
        self.num_threads = self._batch.nthread
        self._bind()
        self._params = self.robot.params
        self._alpha_offset = self._params.link_angle_at_zero[2] + self._params.tool_angle
        self._ctrl_per_action = self.robot.torque_limits / env.model.actuator_gear[:, 0]
        self._torque_limits = self.robot.torque_limits
        self._weights = np.array([env._weights[k] for k in ("tracking", "velocity", "control")])
        self._scales = np.array(env._tracking_scale), np.array(env._velocity_scale)
        self._joint_errors = self.task.error_space is JOINT
        self._noise, self._delay, self._limit_scale = env._noise, env._delay, env._limit_scale
        self._queue = np.zeros((self.num_envs, max(1, self._delay), 3))  # each arm's actions in flight
        self._head = np.zeros(self.num_envs, dtype=np.int64)
        n = self.num_envs
        self._rngs: list[np.random.Generator] = [np.random.default_rng() for _ in range(n)]
        self._references = ReferenceBatch(n)
        self._steps = np.zeros(n, dtype=np.int64)
        self._memory = np.zeros(n)
        self._goals = np.zeros((n, 3))
        self._warnings = np.zeros(n)
        self._observations = np.zeros((n, OBSERVATION_SIZE))
        self._autoreset = np.zeros(n, dtype=bool)
        self._started = False
        self._renderer: FrameRenderer | None = None

    def _bind(self) -> None:
        batch = self._batch
        self._qpos, self._qvel, self._ctrl, self._time = (batch.bind(f) for f in ("qpos", "qvel", "ctrl", "time"))
        site = self.env.model.site(TOOL_SITE).id
        self._tool = batch.bind("site_xpos")[:, site]  # (n, 3), refreshed by each call's position stage
        self._anchors = batch.bind("xanchor")  # (n, 3 joints, 3)

    # ---------------------------------------------------------------- reset
    def reset(self, *, seed: int | list[int] | None = None, options: dict[str, Any] | None = None):
        """Reset every arm; ``seed`` s seeds arm i with s + i (or a list gives each arm its seed)."""
        if seed is not None:
            seeds = (
                list(seed) if isinstance(seed, (list, tuple, np.ndarray)) else [seed + i for i in range(self.num_envs)]
            )
            if len(seeds) != self.num_envs:
                raise ValueError(f"seed must be one int or {self.num_envs} of them, got {len(seeds)}")
            self._rngs = [seeding.np_random(int(s))[0] for s in seeds]
        every = np.ones(self.num_envs, dtype=bool)
        self._reset_envs(every)
        self._started = True
        self._autoreset[:] = False
        state = self._measure()
        observations = self._observe(state, keep=~every)
        return observations.copy(), _masked(self._reset_values(state), every)

    def _reset_envs(self, mask: np.ndarray) -> None:
        """Draw the arms' episodes and put them at rest at their starts (as PumaEnv.reset does)."""
        ids = np.flatnonzero(mask).astype(np.int32)
        episodes = [self.task.reset(self._rngs[i]) for i in ids]
        self._batch.reset(ids, stage=mujoco.mjtStage.mjSTAGE_NONE)
        for i, episode in zip(ids, episodes):
            if episode.goal is None and self.task.success.needs_goal:
                raise ValueError(f"the success rule {type(self.task.success).__name__} needs the episode's goal")
            self._references.set(int(i), episode)
            self._qpos[i], self._qvel[i] = episode.start, 0.0
            self._goals[i] = 0.0 if episode.goal is None else episode.goal
        self._batch.forward(ids, stage=mujoco.mjtStage.mjSTAGE_POS)
        self._steps[mask] = 0
        self._queue[mask], self._head[mask] = 0.0, 0  # the motors are off until the first action arrives
        self._memory[mask] = self.task.success.initial()
        self._warnings[mask] = self._warning_counts()[mask]

    def _warning_counts(self) -> np.ndarray:
        return self._batch.warning[:, :, 1].sum(axis=1)  # mjWarningStat is (lastinfo, number)

    # ---------------------------------------------------------------- step
    def step(self, actions: np.ndarray):
        if not self._started:
            raise RuntimeError("call reset() before step()")
        actions = self._checked(actions)
        n = self.num_envs
        same_step = self.metadata["autoreset_mode"] is AutoresetMode.SAME_STEP
        restarting = np.zeros(n, dtype=bool) if same_step else self._autoreset.copy()
        stepping = ~restarting
        if restarting.any():
            self._reset_envs(restarting)
        actions = self._motor_commands(actions, stepping)
        diverged = self._advance(stepping, actions)
        state = self._measure()
        observations = self._observe(state, keep=diverged)
        rewards, terms = self._rewards(state, actions)
        success, memory = success_batch(self.task.success, self._memory, state["time"], state["error"],
                                        state["q"], state["qd"], self._goals)  # fmt: skip
        measured = stepping & ~diverged
        self._memory = np.where(measured, memory, self._memory)
        terminated, truncated = diverged, measured & (self._steps >= self.task.steps)
        step_info = self._step_info(state, terms, success & measured, diverged, actions)
        rewards = np.where(stepping, rewards, 0.0)
        if diverged.any():
            rewards[diverged] = -self._weights.sum()
        if restarting.any():
            infos = _merge(_masked(step_info, stepping), _masked(self._reset_values(state), restarting))
        else:
            infos = _unmasked(step_info)
        done = terminated | truncated
        if same_step and done.any():
            final_observations = np.full(n, None, dtype=object)
            for i in np.flatnonzero(done):
                final_observations[i] = observations[i].copy()
            final_info = _masked(step_info, done)  # the arms' last step info
            self._reset_envs(done)
            state = self._measure()
            observations = self._observe(state, keep=~done, previous=observations)
            infos = _merge(_masked(step_info, stepping & ~done), _masked(self._reset_values(state), done))
            infos.update(final_obs=final_observations, _final_obs=done.copy(), final_info=final_info)
            infos["_final_info"] = done.copy()
        self._autoreset = done
        return observations.copy(), rewards, terminated, truncated, infos

    def _step_info(self, state, terms, success, diverged, actions) -> dict[str, np.ndarray]:
        """What a stepped arm's info holds (``PumaEnv.step``'s) for every arm; a diverged arm's as PumaEnv has it."""
        info = {
            "reward_tracking": terms[0],
            "reward_velocity": terms[1],
            "reward_control": terms[2],
            "position_error": state["position_error"],
            "orientation_error": state["orientation_error"],
            "joint_error": state["joint_error"],
            "reference": state["reference"],
            "is_success": success,
            "diverged": diverged.copy(),
            "time": state["time"],
            "torque": actions * self._torque_limits,
        }
        if diverged.any():  # the worst reward, infinite errors, the last ctrl: never NaN
            rows = diverged
            for k, key in enumerate(("reward_tracking", "reward_velocity", "reward_control")):
                info[key] = np.where(rows, -self._weights[k], info[key])
            for key in ("position_error", "orientation_error", "joint_error"):
                info[key] = np.where(rows, math.inf, info[key])
            info["reference"] = np.where(rows[:, None], 0.0, info["reference"])
            info["time"] = np.where(rows & ~np.isfinite(info["time"]), 0.0, info["time"])
            ctrl = np.nan_to_num(self._ctrl * self.env.model.actuator_gear[:, 0])
            info["torque"] = np.where(rows[:, None], ctrl, info["torque"])
        return info

    def _checked(self, actions: object) -> np.ndarray:
        array = np.asarray(actions)
        shape = (self.num_envs, 3)
        if array.shape != shape or array.dtype.kind not in "iuf":
            raise ValueError(f"actions must be a real array of shape {shape}, got {array.shape} {array.dtype}")
        array = array.astype(np.float64)
        bad = np.flatnonzero(~np.isfinite(array).all(axis=1))
        if bad.size:
            raise ValueError(f"actions must be finite: envs {bad.tolist()} are not")
        return np.clip(array, -1.0, 1.0)  # finite out-of-range actions saturate, as the motors would

    def _motor_commands(self, actions: np.ndarray, stepping: np.ndarray) -> np.ndarray:
        """What reaches each stepping arm's motors: its action of ``action_delay`` steps ago, clipped
        to the weaker limits (as ``PumaEnv._motor_command``)."""
        if self._delay:
            arms = np.flatnonzero(stepping)
            queued = self._queue[np.arange(self.num_envs), self._head]  # the oldest action of each arm
            self._queue[arms, self._head[arms]] = actions[arms]
            self._head[arms] = (self._head[arms] + 1) % self._delay
            actions = np.where(stepping[:, None], queued, actions)
        if self._limit_scale != 1.0:
            actions = np.clip(actions, -self._limit_scale, self._limit_scale)
        return actions

    def _advance(self, mask: np.ndarray, actions: np.ndarray) -> np.ndarray:
        """One control step of the arms in ``mask``; returns which diverged (they keep their last observation)."""
        ids = np.flatnonzero(mask).astype(np.int32)
        diverged = np.zeros(self.num_envs, dtype=bool)
        if not ids.size:
            return diverged
        self._ctrl[ids] = actions[ids] * self._ctrl_per_action
        try:
            self._batch.step(ids, nstep=self.env.frame_skip, stage=mujoco.mjtStage.mjSTAGE_POS)
        except SimulationError as error:  # MuJoCo failed on those arms: they kept their state
            diverged[error.ids] = True
        finite = np.isfinite(self._qpos).all(axis=1) & np.isfinite(self._qvel).all(axis=1)
        # A non-finite state or a new MuJoCo warning (MuJoCo resets a state it cannot integrate).
        diverged |= mask & (~finite | (self._warning_counts() != self._warnings))
        self._steps[mask & ~diverged] += 1
        return diverged

    # ---------------------------------------------------------------- what every arm measures
    def _measure(self) -> dict[str, np.ndarray]:
        """Every arm's state after its last call, its references at its time and its errors (as PumaEnv._measure)."""
        q, qd, time = self._qpos.copy(), self._qvel.copy(), np.array(self._time)
        tool, anchors = self._tool, self._anchors
        tx, tz = tool[:, 0], tool[:, 2]
        x = np.column_stack([tx, tz, q[:, 0] + q[:, 1] + q[:, 2] + self._alpha_offset])
        xd = np.column_stack(
            [
                (tz - anchors[:, 0, 2]) * qd[:, 0]
                + (tz - anchors[:, 1, 2]) * qd[:, 1]
                + (tz - anchors[:, 2, 2]) * qd[:, 2],
                (anchors[:, 0, 0] - tx) * qd[:, 0]
                + (anchors[:, 1, 0] - tx) * qd[:, 1]
                + (anchors[:, 2, 0] - tx) * qd[:, 2],
                qd[:, 0] + qd[:, 1] + qd[:, 2],
            ]
        )
        joint, task = self._references.values_at(time)
        if self._joint_errors:
            (reference, rate, _), actual, actual_rate = joint, q, qd
        else:
            (reference, rate, _), actual, actual_rate = task, x, xd
        return {
            "time": time,
            "q": q,
            "qd": qd,
            "x": x,
            "xd": xd,
            "joint": joint,
            "task": task,
            "error": actual - reference,
            "error_rate": actual_rate - rate,
            "reference": reference,
            "position_error": np.hypot(x[:, 0] - task[0][:, 0], x[:, 1] - task[0][:, 1]),
            "orientation_error": np.abs(x[:, 2] - task[0][:, 2]),
            "joint_error": np.sqrt(((q - joint[0]) ** 2).sum(axis=1)),
        }

    def _rewards(self, state: dict[str, np.ndarray], actions: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        tracking = np.tanh(np.sqrt(((state["error"] / self._scales[0]) ** 2).sum(axis=1)))
        velocity = np.tanh(np.sqrt(((state["error_rate"] / self._scales[1]) ** 2).sum(axis=1)))
        control = (actions**2).sum(axis=1) / 3.0
        terms = -self._weights[:, None] * np.stack([tracking, velocity, control])
        return terms[0] + terms[1] + terms[2], terms

    def _observe(self, state: dict[str, np.ndarray], keep: np.ndarray, previous: np.ndarray | None = None):
        """Every arm's observation from ``state``; the arms in ``keep`` keep their previous one."""
        if self._noise:
            state = self._seen(state, ~keep)
        (jq, jqd, jqdd), (tq, tqd, tqdd) = state["joint"], state["task"]
        remaining = ((self.task.steps - self._steps) * self.dt)[:, None]
        fresh = np.concatenate(
            [state["q"], state["qd"], state["x"], state["xd"], jq, jqd, jqdd, tq, tqd, tqdd,
             state["error"], state["error_rate"], remaining], axis=1
        )  # fmt: skip
        previous = self._observations if previous is None else previous
        self._observations = np.where(keep[:, None], previous, fresh)
        return self._observations

    def _seen(self, state: dict[str, np.ndarray], fresh: np.ndarray) -> dict[str, np.ndarray]:
        """``state`` as the policies see it: observation noise on q and qd of the arms in ``fresh``,
        each drawn from that arm's generator (as ``PumaEnv._seen``), and x, xd and errors from them."""
        noise = np.zeros((self.num_envs, 6))
        for i in np.flatnonzero(fresh):
            noise[i] = self._rngs[i].normal(0.0, self._noise, 6)
        q, qd = state["q"] + noise[:, :3], state["qd"] + noise[:, 3:]
        kin = formulas.kinematics(self._params, list(q.T), formulas.NUMPY)
        x = np.column_stack([kin.tool[0], kin.tool[1], kin.alpha])
        xd = np.column_stack(np.broadcast_arrays(*formulas.matvec_3x3(formulas.jacobian_at(kin), list(qd.T))))
        (reference, rate, _) = state["joint"] if self._joint_errors else state["task"]
        actual, actual_rate = (q, qd) if self._joint_errors else (x, xd)
        return {
            **state,
            "q": q,
            "qd": qd,
            "x": x,
            "xd": xd,
            "error": actual - reference,
            "error_rate": actual_rate - rate,
        }

    def _reset_values(self, state: dict[str, np.ndarray]) -> dict[str, np.ndarray]:
        """What a reset arm's info holds (``PumaEnv``'s reset info), for every arm."""
        n = self.num_envs
        return {
            "position_error": state["position_error"],
            "orientation_error": state["orientation_error"],
            "joint_error": state["joint_error"],
            "reference": state["reference"],
            "is_success": np.zeros(n, dtype=bool),
            "diverged": np.zeros(n, dtype=bool),
            "time": state["time"],
        }

    # ---------------------------------------------------------------- rendering, closing
    def render(self) -> np.ndarray | None:
        """The first arm's frame (``render_mode`` "rgb_array" or "depth_array")."""
        if self.render_mode is None:
            return None
        if self.render_mode == "human":
            raise ValueError("render_mode 'human' is not supported by the vector env: use 'rgb_array'")
        env = self.env
        self._batch.get_data(0, env.data)
        mujoco.mj_forward(env.model, env.data)
        env._episode = self._references.episodes[0]
        return env.render()

    def close_extras(self, **kwargs: Any) -> None:
        self.env.close()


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
