"""One convention for a policy's memory: kept in the policy per row, started afresh with each episode.

Whatever the loop: the README's plain one (no state), SB3's (state and episode_start passed back)
and the package's rollout give every registered policy the same figure, the published one; one
policy object gives a second episode what a fresh one would; a batch restarts only its rows that
began an episode.
"""

import json
from pathlib import Path

import gymnasium as gym
import numpy as np
import pytest

import puma_gym  # noqa: F401  (registers the envs)
from puma_gym.baselines import POLICIES, make_policy
from puma_gym.baselines.protocol import RowMemory, episode_starts, observation_clock
from puma_gym.rl.registry import PRETRAINED, load_residual, residual_from
from puma_gym.rollout import run_episode
from puma_gym.tasks import MIN_TIME
from puma_gym.tasks.objectives import MinTime, Tracking
from puma_gym.tasks.observation import GOAL_OBSERVATION_SIZE, GOAL_OBSERVATION_SLICES, OBSERVATION_SIZE
from puma_gym.tasks.transient import after_start

CIRCLE, MIN_TIME_ID = "PumaCircle-v0", "PumaReachMinTime-v0"
# Run on the whole episode: the policies whose published figures the plain loop used to miss.
FULL_LENGTH = ("osc_adaptive", "residual_sac_osc", "residual_sac_plan", "time_optimal_adaptive")
# The others track a fifth of the lap (500 steps, 0.8 s after the start transient): enough for
# every memory (a residual decides every 10 steps, the estimate converges within a lap).
SHORT = {"laps": 0.2}
# The published figures on the default episode with the documented friction, to their precision: mm
# after the start transient (docs/results/adaptive.md; the bundled tracking residuals' figures are their
# study's records, tests/rl/test_bundled_models.py) or the gap to the plant's optimum on the
# default goal (docs/results/compare.md).
PUBLISHED = {
    "osc_adaptive": (0.028, 3),
    "time_optimal_adaptive": (0.010, 3),
}

# Every minimum-time policy's gap on the default goal with friction, as docs/results/min_time.json recorded it.
MIN_TIME_PAGE = {
    run["policy"]: float(run["default"])  # "inf": never arrived
    for run in json.loads((Path(__file__).resolve().parents[2] / "docs/results/min_time.json").read_text())["records"][
        "gaps"
    ]
    if run["condition"] == "friction"
}


def is_min_time(name):
    return POLICIES[name].objective == MIN_TIME


def env_of(name, **kwargs):
    """The env a policy's figure is on: the circle or the minimum-time default goal, with friction."""
    if is_min_time(name):
        return gym.make(MIN_TIME_ID, friction_scale=1.0, **kwargs)
    return gym.make(CIRCLE, friction_scale=1.0, **({} if name in FULL_LENGTH else SHORT), **kwargs)


def figure(name, errors, times, last_info):
    """RMS tracking error after the start transient (mm), or the optimality gap of the episode."""
    if is_min_time(name):
        return last_info.get("optimality_gap", np.inf)
    errors, times = np.asarray(errors), np.asarray(times)
    return 1e3 * float(np.sqrt(np.mean(errors[after_start(times)] ** 2)))


def episode(name, env, policy, seed=0, options=None, sb3_style=False):
    """(figure, actions) of one episode from ``reset(seed=seed, options=options)``: the README's loop,
    or with ``sb3_style`` the state and episode_start passed back as SB3's evaluate_policy does."""
    observation, info = env.reset(seed=seed, options=options)
    state, start, errors, times, actions = None, True, [], [], []
    while True:
        if sb3_style:
            action, state = policy.predict(observation, state, np.array([start]), deterministic=True)
        else:
            action, _ = policy.predict(observation, deterministic=True)
        start = False
        actions.append(action)
        observation, _, terminated, truncated, info = env.step(action)
        errors.append(info["position_error"])
        times.append(info["time"])
        if terminated or truncated:
            return figure(name, errors, times, info), np.array(actions)


def rollout_figure(name, build):
    env_id = MIN_TIME_ID if is_min_time(name) else CIRCLE
    kwargs = {} if is_min_time(name) or name in FULL_LENGTH else SHORT
    recorded = run_episode(env_id, name, 0, condition="friction", env_kwargs=kwargs, build=build)
    if is_min_time(name):
        return recorded.optimality_gap
    return figure(name, recorded.error, recorded.time, {})


def available(name):
    if not POLICIES[name].available():
        pytest.skip(f"{name} needs the rl extra and its model file")


def fresh_policies(name):
    """A factory of new policy objects ``name`` for an env: a bundled model's zip is loaded once."""
    if name not in PRETRAINED:
        return lambda env: make_policy(name, env)
    loaded = load_residual(PRETRAINED[name].path)
    return lambda env: residual_from(loaded, env)


@pytest.mark.heavy
@pytest.mark.parametrize("name", sorted(POLICIES))
def test_the_plain_loop_the_rollout_and_sb3s_loop_give_one_figure(name):
    available(name)
    env, build = env_of(name), fresh_policies(name)  # a new policy object for each loop
    plain, plain_actions = episode(name, env, build(env))
    passed_back, sb3_actions = episode(name, env, build(env), sb3_style=True)
    np.testing.assert_array_equal(plain_actions, sb3_actions)  # the same episode, action for action
    assert plain == passed_back == rollout_figure(name, build)
    if name in PUBLISHED:
        published, digits = PUBLISHED[name]
        assert round(plain, digits) == published
    if name in MIN_TIME_PAGE:  # the minimum-time page's default goal with friction, from its records
        assert plain == pytest.approx(MIN_TIME_PAGE[name], rel=1e-9)


@pytest.mark.heavy
@pytest.mark.parametrize("name", ["osc_adaptive", "residual_sac_plan", "time_optimal_adaptive"])
def test_sb3s_evaluate_policy_gives_the_plain_loops_figure(name):
    # SB3's own loop: a VecEnv of one, so a batch (1, size) each step (the batch path), the state and
    # episode_start passed back. The minimum-time episodes whole, the circle's first fifth.
    available(name)
    pytest.importorskip("stable_baselines3")
    from stable_baselines3.common.evaluation import evaluate_policy
    from stable_baselines3.common.vec_env import DummyVecEnv

    kwargs = {} if is_min_time(name) else SHORT
    make = (lambda: gym.make(MIN_TIME_ID, friction_scale=1.0)) if is_min_time(name) else (
        lambda: gym.make(CIRCLE, friction_scale=1.0, **kwargs))  # fmt: skip
    build = fresh_policies(name)
    venv = DummyVecEnv([make])
    venv.seed(0)
    errors, times, last = [], [], {}

    def record(local, _):
        info = local["info"]
        errors.append(info["position_error"])
        times.append(info["time"])
        last.update(info)

    evaluate_policy(build(venv.envs[0]), venv, n_eval_episodes=1, callback=record, warn=False)
    venv.close()
    env = make()
    plain = episode(name, env, build(env))[0]
    # The batch path and one observation's float path differ in round-off, which a closed loop grows.
    assert figure(name, errors, times, last) == pytest.approx(plain, rel=1e-3)


# A policy of every kind of memory: an estimate, a held residual (on a controller, with a disturbance
# observer, on a plan), a plan tracked by its feedforward or by a controller, a window and its replan.
STATEFUL = ("osc_adaptive", "residual_sac", "residual_sac_osc", "residual_sac_plan", "time_optimal",
            "computed_torque_fastest_cubic", "time_optimal_adaptive")  # fmt: skip


@pytest.mark.parametrize("name", STATEFUL)
def test_a_second_episode_on_one_policy_is_a_fresh_policys(name):
    available(name)
    # Two episodes: starts off the circle's (seeds 1, 2); or the default move, then another start to
    # the same goal, so that only the clock can tell a plan that its episode is over.
    if is_min_time(name):
        make = lambda: gym.make(MIN_TIME_ID, friction_scale=1.0)  # noqa: E731
        goal = make().reset(seed=0)[0][GOAL_OBSERVATION_SLICES["goal"]]
        runs = [(1, None), (2, {"start": np.array([0.1, 0.0, 0.0]), "goal": goal})]
    else:  # 249 steps: not a multiple of a residual's 10, so a step count carried over would shift its decisions
        make = lambda: gym.make(CIRCLE, friction_scale=1.0, reset_noise_scale=0.01, laps=0.0994)  # noqa: E731
        runs = [(1, None), (2, None)]
    build = fresh_policies(name)
    env = make()
    policy = build(env)
    first = episode(name, env, policy, *runs[0])[0]
    # Something to forget: the memory has moved from its start (a plan, an estimate, a residual's count).
    if isinstance(policy, RowMemory):
        memory = policy._memory
        assert np.any(memory.steps > 0) if hasattr(memory, "steps") else np.any(memory.estimate != 0.0)
    else:
        assert policy._motions[0] is not None
    second = episode(name, env, policy, *runs[1])[0]
    assert [first, second] == [episode(name, make(), build(make()), *run)[0] for run in runs]


def batch_episodes(policy, envs, resets, steps):
    """Actions (steps, n, 3) of the plain loop on the batch of ``envs``' observations, env i reset at
    the control steps of ``resets[i]`` ({step: seed})."""
    observations, actions = [None] * len(envs), []
    for k in range(steps):
        for i, env in enumerate(envs):
            if k in resets[i]:
                observations[i], _ = env.reset(seed=resets[i][k])
        batch, _ = policy.predict(np.stack(observations), deterministic=True)
        actions.append(batch)
        for i, env in enumerate(envs):
            observations[i] = env.step(batch[i])[0]
    return np.array(actions)


@pytest.mark.parametrize("name", ["osc_adaptive", "residual_sac"])
def test_a_batch_restarts_only_its_rows_that_begin_an_episode(name):
    available(name)
    # Three arms over 240 steps: one episode; a second from step 85; a second from step 165 (between
    # a residual's decisions).
    steps, resets = 240, [{0: 0}, {0: 10, 85: 11}, {0: 20, 165: 21}]
    make = lambda: gym.make(CIRCLE, friction_scale=1.0, reset_noise_scale=0.01, **SHORT)  # noqa: E731
    envs, build = [make() for _ in resets], fresh_policies(name)
    together = batch_episodes(build(envs[0]), envs, resets, steps)
    # Each row's second episode is a fresh policy's first (its memory restarted, the others' kept) ...
    for row, (start, seed) in ((1, (85, 11)), (2, (165, 21))):
        fresh = batch_episodes(build(envs[0]), [envs[row]], [{0: seed}], steps - start)[:, 0]
        np.testing.assert_allclose(together[start:, row], fresh, rtol=0, atol=1e-6)
    # ... and each row is its env alone, on a batch of one.
    for row in range(3):
        alone = batch_episodes(build(envs[0]), [envs[row]], [resets[row]], steps)[:, 0]
        np.testing.assert_allclose(together[:, row], alone, rtol=0, atol=1e-6)


def test_the_native_vector_env_restarts_each_arm_with_its_own_episode():
    name = "time_optimal_adaptive"  # its memory: a plan, a window of measurements, a replan
    # A goal bank's pairs: the arms' episodes end, and start again (the vector env's autoreset), at different steps.
    arms, episodes = 2, 2
    venv = gym.make_vec(MIN_TIME_ID, num_envs=arms, vectorization_mode="vector_entry_point", num_threads=1,
                        friction_scale=1.0, bank="train")  # fmt: skip
    build = fresh_policies(name)
    policy = build(gym.make(MIN_TIME_ID, friction_scale=1.0, bank="train"))
    observations, _ = venv.reset(seed=5)
    gaps, ends = [[] for _ in range(arms)], [[] for _ in range(arms)]
    for k in range(5000):
        actions, _ = policy.predict(observations)
        observations, _, terminated, truncated, info = venv.step(actions)
        for i in np.flatnonzero(terminated | truncated):
            gaps[i].append(info["optimality_gap"][i] if info["_optimality_gap"][i] else np.inf)
            ends[i].append(k)
        if min(len(g) for g in gaps) >= episodes:
            break
    venv.close()
    assert len({tuple(e[:episodes]) for e in ends}) == arms  # the arms restarted at different steps
    for i in range(arms):  # arm i is a single env seeded 5 + i, its two episodes in a row on a fresh policy
        env = gym.make(MIN_TIME_ID, friction_scale=1.0, bank="train")
        single = build(env)
        alone = [episode(name, env, single, seed=5 + i)[0]]
        alone.append(episode_without_reseeding(name, env, single))
        np.testing.assert_allclose(gaps[i][:episodes], alone, rtol=1e-9)


def episode_without_reseeding(name, env, policy):
    """``episode``'s figure of the next episode of ``env`` (its reset unseeded, as an autoreset is)."""
    observation, _ = env.reset()
    while True:
        action, _ = policy.predict(observation)
        observation, _, terminated, truncated, info = env.step(action)
        if terminated or truncated:
            return figure(name, [], [], info)


def test_which_rows_begin_an_episode_is_read_from_the_objectives_clock():
    tracking, goal = Tracking.clock, MinTime.clock
    assert observation_clock(OBSERVATION_SIZE) == tracking and observation_clock(GOAL_OBSERVATION_SIZE) == goal
    assert observation_clock(5) is None
    env = gym.make(CIRCLE, laps=0.01)  # 25 steps
    first, _ = env.reset(seed=0)
    second = env.step(np.zeros(3, dtype=np.float32))[0]
    assert first[tracking.entry] == pytest.approx(0.05) and second[tracking.entry] == pytest.approx(0.048)
    rows = np.stack([second, first, second])
    last = np.array([first[tracking.entry], second[tracking.entry], np.nan])
    # The time left ran on, jumped up (a reset), or has no last reading (a row unseen: not told by the clock).
    assert episode_starts(tracking, rows, last).tolist() == [False, True, False]
    assert episode_starts(tracking, rows, last, np.array([False, False, True])).tolist() == [False, True, True]
    assert episode_starts(None, rows, last, True).tolist() == [True, True, True]
    same = np.array([second[tracking.entry]])
    assert episode_starts(tracking, rows[:1], same).tolist() == [False]  # the same time twice: the same episode
    min_time = gym.make(MIN_TIME_ID)
    start, _ = min_time.reset(seed=0)
    later = min_time.step(np.zeros(3, dtype=np.float32))[0]
    rows = np.stack([start, later])
    assert episode_starts(goal, rows, np.full(2, np.nan)).tolist() == [True, False]  # the time elapsed reads 0
    # later ran on from 0; start (0) and later (0.002 s) each after a later time: both ran backwards.
    assert episode_starts(goal, rows[::-1], np.array([0.0, 0.002])).tolist() == [False, True]
    assert episode_starts(goal, rows[1:], np.array([0.01])).tolist() == [True]
    with pytest.raises(ValueError, match="episode_start must hold one bool or 2"):
        episode_starts(goal, rows, np.zeros(2), np.zeros(3, dtype=bool))


def test_a_batch_of_another_size_starts_every_row_afresh_and_a_foreign_state_is_refused():
    env = gym.make(CIRCLE, friction_scale=1.0)
    policy = make_policy("osc_adaptive", env)
    observation, _ = env.reset(seed=0)
    for _ in range(50):
        action, state = policy.predict(observation)
        observation = env.step(action)[0]
    assert np.any(state.estimate != 0.0)
    _, two = policy.predict(np.stack([observation] * 2))  # a new batch size: no estimate carried over
    assert np.all(two.estimate == 0.0) and two.started.all()
    with pytest.raises(ValueError, match="state must be the AdaptiveState that predict returned for these 1"):
        policy.predict(observation, two)
