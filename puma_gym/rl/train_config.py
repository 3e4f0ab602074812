"""One training run's options (``puma-gym train``) and its env: no torch needed to build either.

``TrainConfig`` is the run; ``puma_gym.rl.training.train`` runs it (that module needs the
``rl`` extra).
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

import gymnasium as gym
import numpy as np

from puma_gym.baselines.registry import make_policy
from puma_gym.config import option
from puma_gym.envs.arguments import RANGES
from puma_gym.envs.random_friction import RandomFriction
from puma_gym.envs.random_plant import RandomPlant, check_plant_ranges, draw_plant
from puma_gym.registration import ENV_IDS, REGISTRATIONS
from puma_gym.rl.error_view import check_error_gain
from puma_gym.rl.residual_wrapper import ResidualWrapper
from puma_gym.validation import check_count

# Noise on the training and evaluation starts, rad: so that the agent does not learn one episode.
TRAIN_RESET_NOISE = 0.01
# The env's own range for friction_scale, so that a bad value is refused before training starts.
FRICTION_SCALE = RANGES["friction_scale"]
# With a friction range: the scales each validation seed runs at (its ends and middle, equally spaced).
VALIDATION_FRICTION_POINTS = 3
# The splits a training run may read: it learns on train and chooses its checkpoint on validation.
# The test split is for the figures a study reports, so a run that would read it is refused.
TRAINING_SPLITS = ("train", "validation")
# Mixed into a validation episode's index, so that its plant (plant_ranges) is not the training draws'.
_VALIDATION_PLANT_SALT = 0x56414C  # "VAL"


def refuse_test_split(env_id: str, env_kwargs: dict[str, Any], what: str) -> None:
    """ValueError if ``env_kwargs`` would make ``env_id`` draw its episodes from its bank's test split."""
    argument = REGISTRATIONS[env_id].split_argument if env_id in REGISTRATIONS else None
    if argument is not None and env_kwargs.get(argument) not in (None, *TRAINING_SPLITS):
        raise ValueError(
            f"{what}: {argument}={env_kwargs[argument]!r} is not allowed; a training run learns on "
            f"{TRAINING_SPLITS[0]!r} and chooses its checkpoint on {TRAINING_SPLITS[1]!r}, and the "
            "test split is kept for the reported figures"
        )


@dataclass
class TrainConfig:
    """One training run. ``base`` is a policy name, or "none" for SAC from scratch."""

    env_id: str = option("PumaCircle-v0", "env id", flag="--env")
    base: str = option("task_pd", "base policy name, or 'none' for SAC from scratch")
    friction_scale: float = option(
        0.0, f"the documented joint friction times this, in {FRICTION_SCALE} (0: none, 1: the documented friction)"
    )
    friction_range: tuple[float, ...] | None = option(
        None,
        "LOW HIGH: draw friction_scale per training episode uniformly from [LOW, HIGH] (tracking tasks; "
        "the checkpoint is chosen at its ends and middle)",
    )
    plant_ranges: dict[str, tuple[float, float]] | None = option(
        None,
        "{axis: (low, high)}: draw every named plant axis (envs.random_plant.PLANT_AXES) per training episode "
        "(tracking tasks; each validation episode at its own plant drawn from the same ranges)",
        cli=False,
    )
    timesteps: int = option(100_000, "agent steps")
    seed: int = option(0, "seed of SAC, the env resets and the action noise")
    scale: float | None = option(None, "action bound, fraction of the torque limits (0.2; 1 with --base none)")
    action_repeat: int = option(10, "control steps per agent step: 10 = the agent acts at 50 Hz")
    observe_disturbance: bool = option(
        False,
        "the agent also observes the torque the nominal model did not explain over its last agent step "
        "(rl.disturbance; one env)",
    )
    error_gain: float | None = option(
        None,
        "the agent also observes the error and its rate times this (tracking: 1000 = mm; minimum time: q - goal "
        "and qd; rl.error_view; one env)",
    )
    eval_every: int = option(5_000, "agent steps between evaluations")
    eval_seeds: tuple[int, ...] = option((1000, 1001, 1002), "reset seeds of the evaluation episodes")
    bank: bool = option(
        False,
        "train on the id's bank's train split (PumaReachMinTime-v0's goal pairs, PumaTrack-v0's references) "
        "and choose the checkpoint on its validation split",
    )
    eval_episodes: int = option(
        25, "with --bank: the validation episodes 0 .. N-1 (goal pairs or references) the checkpoint is chosen on"
    )
    n_envs: int = option(1, "arms trained on at once: above 1, in one native PumaVectorEnv (tracking tasks)")
    gradient_steps: int = option(1, "gradient steps per step of the n_envs arms (n_envs: one per agent step)")
    out: str = option("runs/residual", "folder for the model, sidecar and learning curve")
    progress: bool = option(True, "no progress bar")
    env_kwargs: dict[str, Any] = option(dict, "further env kwargs", cli=False, factory=True)

    def __post_init__(self) -> None:
        if self.env_id not in ENV_IDS:
            raise ValueError(f"env_id must be one of {ENV_IDS}, got {self.env_id!r}")
        self.friction_scale = FRICTION_SCALE.check(self.friction_scale, "friction_scale")
        if self.friction_range is not None:
            self._check_friction_range()
        if self.plant_ranges is not None:
            self._check_plant_ranges()
        registration = REGISTRATIONS[self.env_id]
        if self.bank and not registration.has_bank:
            banked = [env_id for env_id, r in REGISTRATIONS.items() if r.has_bank]
            raise ValueError(f"bank is for the ids with a bank ({', '.join(banked)}), not {self.env_id}")
        if self.bank and registration.split_argument in self.env_kwargs:
            raise ValueError(f"give bank=True or env_kwargs[{registration.split_argument!r}], not both")
        refuse_test_split(self.env_id, self.env_kwargs, "env_kwargs")
        if self.n_envs != 1 and self.min_time:
            # Its episodes end between agent steps: not batched yet.
            raise ValueError(f"n_envs > 1 is for the tracking tasks; {self.env_id} trains on one env (n_envs=1)")
        for name in ("timesteps", "eval_every", "action_repeat", "eval_episodes", "n_envs", "gradient_steps"):
            setattr(self, name, check_count(getattr(self, name), name))
        if not self.eval_seeds:
            raise ValueError("eval_seeds must name at least one seed")
        if self.observe_disturbance and self.n_envs != 1:
            raise ValueError("observe_disturbance trains on one env (n_envs=1): ResidualVecEnv has no observer")
        if self.error_gain is not None:
            if self.n_envs != 1:
                raise ValueError("error_gain trains on one env (n_envs=1): ResidualVecEnv has no error view")
            self.error_gain = check_error_gain(self.error_gain)  # its env's observation is checked by the wrapper
        if self.scale is None:
            # A residual corrects the base; from scratch the agent needs the whole torque range.
            self.scale = 1.0 if self.base == "none" else 0.2

    def _check_friction_range(self) -> None:
        if len(self.friction_range) != 2:
            raise ValueError(f"friction_range must be (low, high), got {self.friction_range!r}")
        low, high = (FRICTION_SCALE.check(v, "friction_range") for v in self.friction_range)
        if low > high:
            raise ValueError(f"friction_range must have low <= high, got {self.friction_range!r}")
        if self.friction_scale != 0.0:
            raise ValueError("give friction_scale or friction_range, not both (the range draws the scale)")
        if self.min_time:
            raise ValueError(
                f"friction_range is for the tracking tasks: {self.env_id}'s optimum depends on the friction"
            )
        if self.n_envs != 1:
            # The native vector env's arms share one model, hence one friction.
            raise ValueError("friction_range trains on one env (n_envs=1): the vector env's arms share one friction")
        self.friction_range = (low, high)

    def _check_plant_ranges(self) -> None:
        self.plant_ranges = check_plant_ranges(self.plant_ranges, "plant_ranges")
        if self.friction_range is not None or self.friction_scale != 0.0:
            raise ValueError(
                "give plant_ranges or friction_scale / friction_range, not both (the ranges draw the plant)"
            )
        if self.min_time:
            raise ValueError(f"plant_ranges is for the tracking tasks: {self.env_id}'s optimum depends on the plant")
        if self.n_envs != 1:
            raise ValueError("plant_ranges trains on one env (n_envs=1): the vector env's arms share one plant")
        both = sorted(set(self.plant_ranges) & set(self.env_kwargs))
        if both:
            raise ValueError(f"give {both} in plant_ranges or in env_kwargs, not both")

    def validation_plant(self, episode: int) -> dict[str, float | int]:
        """The plant validation episode ``episode`` runs at: drawn from ``plant_ranges`` by its index
        alone, so every checkpoint of every seed is chosen on the same plants."""
        return draw_plant(self.plant_ranges, np.random.default_rng([episode, _VALIDATION_PLANT_SALT]))

    @property
    def validation_friction(self) -> tuple[float, ...]:
        """The friction scales every validation seed is run at: the range's ends and middle, or the run's one scale."""
        if self.friction_range is None:
            return (self.friction_scale,)
        points = np.linspace(*self.friction_range, VALIDATION_FRICTION_POINTS)
        return tuple(sorted({float(v) for v in points}))  # a range of one scale: that scale once

    @property
    def min_time(self) -> bool:
        """Whether the run is on the minimum-time task (scored by the optimality gap)."""
        return REGISTRATIONS[self.env_id].objective.arrives

    @property
    def condition(self) -> str:
        """The plant in words: nominal (no friction), friction (the documented one), or friction<scale>x."""
        if self.friction_range is not None:
            return f"friction{self.friction_range[0]:g}-{self.friction_range[1]:g}x"
        if self.plant_ranges is not None:
            return "random_plant"
        if self.friction_scale == 0.0:
            return "nominal"
        return "friction" if self.friction_scale == 1.0 else f"friction{self.friction_scale:g}x"

    @property
    def run_name(self) -> str:
        kind = "pure_sac" if self.base == "none" else f"residual_{self.base}"
        episodes = "_bank" if self.bank else ""
        arms = f"_{self.n_envs}arms" if self.n_envs > 1 else ""
        updates = f"_{self.gradient_steps}gs" if self.gradient_steps != 1 else ""
        views = "_disturbance" if self.observe_disturbance else ""
        views += f"_error{self.error_gain:g}" if self.error_gain is not None else ""
        return f"{self.env_id}_{self.condition}{episodes}_{kind}{views}{arms}{updates}_seed{self.seed}"

    def env_arguments(self, split: str) -> dict[str, Any]:
        """The env kwargs of the ``split`` ("train" or "validation") episodes: with ``bank``, that
        split of the id's bank (a bank episode starts at rest on its own start: no start noise); else
        the start noise, the same for both (the evaluation episodes differ by their seeds).

        Raises:
            ValueError: for any split but "train" and "validation" (``refuse_test_split``).
        """
        if split not in TRAINING_SPLITS:
            raise ValueError(f"split must be one of {TRAINING_SPLITS} for a training run, got {split!r}")
        if self.bank:
            argument = REGISTRATIONS[self.env_id].split_argument
            arguments = {"friction_scale": self.friction_scale, argument: split, **self.env_kwargs}
        else:
            noise = {"reset_noise_scale": TRAIN_RESET_NOISE}
            arguments = {"friction_scale": self.friction_scale, **noise, **self.env_kwargs}
        refuse_test_split(self.env_id, arguments, f"the {split} env")
        return arguments

    def evaluation_env(self) -> gym.Env:
        """The env the checkpoints are chosen on: the task's own reward, the validation episodes."""
        env = self._randomised(self.env_arguments("validation"))
        return wrap(env, self.base, self.scale, self.action_repeat, self.observe_disturbance, self.error_gain)

    def evaluation_episodes(self) -> list[dict[str, Any]]:
        """The ``reset`` keyword arguments of each validation episode: the bank's validation episodes
        0 .. eval_episodes - 1 (goal pairs or references), or the evaluation seeds; with
        ``friction_range``, each of them at every scale of ``validation_friction``; with
        ``plant_ranges``, episode k at its own ``validation_plant(k)``."""
        if self.bank:
            option = REGISTRATIONS[self.env_id].episode_option
            episodes = [{"seed": 0, "options": {option: k}} for k in range(self.eval_episodes)]
        else:
            episodes = [{"seed": seed} for seed in self.eval_seeds]
        if self.plant_ranges is not None:
            return [
                {**episode, "options": {**episode.get("options", {}), "plant": self.validation_plant(k)}}
                for k, episode in enumerate(episodes)
            ]
        if self.friction_range is None:
            return episodes
        return [
            {**episode, "options": {**episode.get("options", {}), "friction_scale": scale}}
            for scale in self.validation_friction
            for episode in episodes
        ]

    def make_env(self) -> gym.Env:
        """The training env: the train episodes (``env_arguments("train")``) in a ``ResidualWrapper``
        around ``base``, with the env's own reward: on the minimum-time task minus the time (-dt per
        control step, so -dt per agent step, the mean over its repeat)."""
        env = self._randomised(self.env_arguments("train"))
        return wrap(env, self.base, self.scale, self.action_repeat, self.observe_disturbance, self.error_gain)

    def _randomised(self, arguments: dict[str, Any]) -> gym.Env:
        """The env ``arguments`` make; with ``friction_range`` its friction drawn per episode
        (``RandomFriction``), with ``plant_ranges`` its plant (``RandomPlant``)."""
        if self.plant_ranges is not None:
            fixed = {name: value for name, value in arguments.items() if name not in self.plant_ranges}
            return RandomPlant(self.env_id, self.plant_ranges, **fixed)
        env = gym.make(self.env_id, **arguments)
        return env if self.friction_range is None else RandomFriction(env, *self.friction_range)

    def make_vec_env(self) -> Any:
        """The training env of ``n_envs`` arms: a ``PumaVectorEnv`` of the train episodes, its SB3 face,
        in a ``ResidualVecEnv`` around ``base`` (needs the rl extra)."""
        from puma_gym.rl.residual_vec_env import ResidualVecEnv
        from puma_gym.vector import as_sb3_vec_env, make_vector_env

        if self.observe_disturbance:  # refused at construction; a config changed since is refused here
            raise ValueError("observe_disturbance trains on one env (n_envs=1): ResidualVecEnv has no observer")
        if self.error_gain is not None:
            raise ValueError("error_gain trains on one env (n_envs=1): ResidualVecEnv has no error view")

        venv = make_vector_env(self.env_id, self.n_envs, autoreset_mode="same_step", **self.env_arguments("train"))
        base = None if self.base in (None, "none") else make_policy(self.base, venv)
        return ResidualVecEnv(as_sb3_vec_env(venv), base, scale=self.scale, action_repeat=self.action_repeat)


def wrap(
    env: gym.Env,
    base: str | None,
    scale: float,
    action_repeat: int,
    observe_disturbance: bool = False,
    error_gain: float | None = None,
) -> ResidualWrapper:
    """``env`` with the named base policy (or none, SAC from scratch) in a ``ResidualWrapper``."""
    base_policy = None if base in (None, "none") else make_policy(base, env)
    return ResidualWrapper(
        env,
        base_policy,
        scale=scale,
        action_repeat=action_repeat,
        observe_disturbance=observe_disturbance,
        error_gain=error_gain,
    )
