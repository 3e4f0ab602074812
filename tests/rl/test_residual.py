"""The residual-RL baseline: the wrapper, the zero-initialised agent, checked loading, the CLI."""

import json

import gymnasium as gym
import numpy as np
import pytest

import puma_gym  # noqa: F401  (registers the envs)
from puma_gym.baselines import make_policy
from puma_gym.rl.residual_wrapper import ResidualWrapper

pytest.importorskip("stable_baselines3")  # the rl extra; the rest of the suite runs without it

from stable_baselines3.common.env_checker import check_env as sb3_check_env

from puma_gym.cli import main
from puma_gym.rl.agent_files import sidecar_path
from puma_gym.rl.registry import PRETRAINED, residual_policy
from puma_gym.rl.residual_agent import ResidualPolicy, load_agent, make_agent, save_agent
from puma_gym.rl.train_config import TrainConfig, wrap
from puma_gym.rollout import run_episode


def circle_env(**kwargs):
    return gym.make("PumaCircle-v0", **kwargs)


class FixedPolicy:
    """A base that always returns the same action and counts its calls."""

    def __init__(self, action):
        self.action, self.calls = np.asarray(action, dtype=np.float32), 0

    def predict(self, observation, state=None, episode_start=None, deterministic=True):
        self.calls += 1
        return self.action, state


# ---------------------------------------------------------------- the wrapper
def test_wrapped_env_passes_both_checkers():
    import warnings

    from gymnasium.utils.env_checker import check_env

    env = wrap(circle_env(), "task_pd", scale=0.2, action_repeat=10)
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        check_env(env, skip_render_check=True)
        sb3_check_env(env, warn=True)
    # Expected: the documented +-inf observation bounds, and Gymnasium's notice that a wrapper is checked.
    expected = ("infinity", "is different from the unwrapped version")
    assert [str(w.message) for w in caught if not any(e in str(w.message) for e in expected)] == []


def test_base_acts_at_every_control_step_and_rewards_are_averaged():
    base = FixedPolicy([0.1, -0.2, 0.05])
    env = ResidualWrapper(circle_env(), base, scale=0.2, action_repeat=7)
    env.reset(seed=0)
    reference = circle_env()
    reference.reset(seed=0)
    rewards = [reference.step(np.array([0.1, -0.2, 0.05], dtype=np.float32))[1] for _ in range(7)]
    _, reward, _, _, info = env.step(np.zeros(3))
    assert base.calls == 7 and info["control_steps"] == 7
    assert reward == pytest.approx(np.mean(rewards), abs=1e-12)
    np.testing.assert_array_equal(info["base_action"], np.array([0.1, -0.2, 0.05], dtype=np.float32))
    np.testing.assert_array_equal(info["residual"], 0.0)


def test_repeat_info_averages_the_reward_terms_and_takes_rms_errors():
    env = ResidualWrapper(circle_env(), FixedPolicy([0.3, 0.1, 0.0]), scale=0.2, action_repeat=5)
    env.reset(seed=0)
    reference = circle_env()
    reference.reset(seed=0)
    infos = [reference.step(np.array([0.3, 0.1, 0.0], dtype=np.float32))[4] for _ in range(5)]
    _, reward, _, _, info = env.step(np.zeros(3))
    assert reward == pytest.approx(
        info["reward_tracking"] + info["reward_velocity"] + info["reward_control"], abs=1e-15
    )
    assert info["reward_tracking"] == pytest.approx(np.mean([i["reward_tracking"] for i in infos]), abs=1e-15)
    expected = np.sqrt(np.mean([i["position_error"] ** 2 for i in infos]))
    assert info["position_error"] == pytest.approx(expected, rel=1e-12)


def test_applied_action_is_clipped_and_saturation_flagged():
    env = ResidualWrapper(circle_env(), FixedPolicy([0.95, 0.0, -0.5]), scale=0.2, action_repeat=1)
    env.reset(seed=0)
    _, _, _, _, info = env.step(np.array([1.0, 0.5, 0.0]))
    assert info["saturated"]  # 0.95 + 0.2 > 1
    np.testing.assert_allclose(
        info["torque"], np.array([1.0, 0.1, -0.5]) * env.unwrapped.robot.torque_limits, rtol=1e-6
    )
    _, _, _, _, info = env.step(np.array([0.0, 0.5, 0.0]))
    assert not info["saturated"]
    _, _, _, _, info = env.step(np.array([5.0, 0.0, 0.0]))  # the agent's own action is bounded first
    np.testing.assert_allclose(info["residual"], [0.2, 0.0, 0.0])


def test_residual_is_held_and_episodes_end_inside_a_repeat():
    env = ResidualWrapper(circle_env(laps=0.01), None, scale=1.0, action_repeat=7)  # 25 control steps
    env.reset(seed=0)
    steps = []
    while True:
        *_, terminated, truncated, info = env.step(np.zeros(3))
        steps.append(info["control_steps"])
        if terminated or truncated:
            break
    assert steps == [7, 7, 7, 4] and sum(steps) == env.unwrapped.episode_steps


@pytest.mark.parametrize(
    ("kwargs", "message"),
    [
        ({"scale": 0.0}, r"scale must be a number in \(0, 2\]"),
        ({"action_repeat": 0}, "action_repeat must be an integer >= 1"),
        ({"base_policy": "task_pd"}, "base_policy must have predict"),
    ],
)
def test_wrapper_arguments_are_checked(kwargs, message):
    arguments = {"base_policy": None, **kwargs}
    with pytest.raises(ValueError, match=message):
        ResidualWrapper(circle_env(), **arguments)


def test_bad_agent_actions_raise():
    env = wrap(circle_env(), "task_pd", 0.2, 1)
    env.reset(seed=0)
    with pytest.raises(ValueError, match="action must be finite"):
        env.step(np.array([np.nan, 0.0, 0.0]))


# ---------------------------------------------------------------- the agent
def test_untrained_zero_initialised_agent_is_its_base():
    wrapped = wrap(circle_env(friction_scale=1.0), "task_pd", scale=0.2, action_repeat=10)
    agent = make_agent(wrapped, seed=0)
    observation, _ = wrapped.reset(seed=0)
    base_env = circle_env(friction_scale=1.0)
    base = make_policy("task_pd", base_env)
    base_observation, _ = base_env.reset(seed=0)
    for _ in range(25):
        action, _ = agent.predict(observation, deterministic=True)
        np.testing.assert_array_equal(action, 0.0)
        observation, reward, *_ = wrapped.step(action)
        base_rewards = []
        for _ in range(10):
            base_observation, base_reward, *_ = base_env.step(base.predict(base_observation)[0])
            base_rewards.append(base_reward)
        np.testing.assert_array_equal(observation, base_observation)  # bit-identical rollout
        assert reward == pytest.approx(np.mean(base_rewards), abs=1e-15)
    # ... and its exploration is calm: the stochastic residual is a few percent of the limits.
    noisy = np.array([agent.predict(observation, deterministic=False)[0] for _ in range(200)])
    assert 0.01 < noisy.std() < 0.15


def perturbed_agent(env, seed=3):
    """An agent with a non-zero policy, as if trained (random last layer)."""
    import torch

    agent = make_agent(env, seed=seed)
    with torch.no_grad():
        generator = torch.Generator().manual_seed(seed)
        agent.policy.actor.mu.weight.copy_(0.05 * torch.randn(agent.policy.actor.mu.weight.shape, generator=generator))
    return agent


def test_save_load_round_trip_and_tamper_check(tmp_path):
    env = wrap(circle_env(), "task_pd", 0.2, 10)
    agent = perturbed_agent(env)
    path = save_agent(agent, tmp_path / "agent.zip", {"env_id": "PumaCircle-v0", "base_policy": "task_pd", "scale": 0.2,
                                                      "action_repeat": 10})  # fmt: skip
    sidecar = json.loads(path.with_suffix(".json").read_text())
    assert {"sha256", "versions", "env_id", "scale", "action_repeat", "base_policy"} <= set(sidecar)
    loaded, _ = load_agent(path)
    observation, _ = env.reset(seed=0)
    for _ in range(5):
        expected = agent.predict(observation, deterministic=True)[0]
        np.testing.assert_array_equal(loaded.predict(observation, deterministic=True)[0], expected)
        assert np.any(expected != 0.0)
        observation, *_ = env.step(expected)
    data = bytearray(path.read_bytes())
    data[len(data) // 2] ^= 0xFF
    path.write_bytes(bytes(data))
    with pytest.raises(ValueError, match="refusing to load"):
        load_agent(path)
    path.with_suffix(".json").unlink()
    with pytest.raises(ValueError, match="needs both"):
        load_agent(path)


def _refuse_constant(name):
    raise ValueError(f"not strict JSON: {name}")


def test_a_sidecar_is_strict_json_with_null_for_a_number_that_is_not_finite(tmp_path):
    env = wrap(circle_env(), "task_pd", 0.2, 10)
    info = {"base_policy": "task_pd", "eval": {"gap": float("nan"), "score": 0.5, "curve": [1.0, float("inf")]}}
    path = save_agent(make_agent(env, seed=0), tmp_path / "agent.zip", info)
    sidecar = json.loads(path.with_suffix(".json").read_text(), parse_constant=_refuse_constant)
    assert sidecar["eval"] == {"gap": None, "score": 0.5, "curve": [1.0, None]}


@pytest.mark.parametrize("name", sorted(PRETRAINED))
def test_bundled_sidecars_are_strict_json(name):
    json.loads(sidecar_path(PRETRAINED[name].path).read_text(), parse_constant=_refuse_constant)


def test_residual_policy_step_by_step_equals_the_wrapper(tmp_path):
    env = wrap(circle_env(), "task_pd", 0.2, 10)
    agent = perturbed_agent(env)
    path = save_agent(agent, tmp_path / "agent.zip", {"base_policy": "task_pd", "scale": 0.2, "action_repeat": 10})
    observation, _ = env.reset(seed=0)
    wrapped_trace = []
    for _ in range(30):
        observation, *_ = env.step(agent.predict(observation, deterministic=True)[0])
        wrapped_trace.append(observation)
    policy = residual_policy(path, circle_env())
    assert isinstance(policy, ResidualPolicy)
    episode = run_episode("PumaCircle-v0", "residual", 0, max_steps=300, policy=policy)
    np.testing.assert_allclose(episode.q[9::10], np.array(wrapped_trace)[:, :3], rtol=0, atol=1e-12)


class RecordingAgent:
    """An agent that keeps every batch of observations it is asked to decide on."""

    def __init__(self, agent):
        self.agent, self.seen = agent, []
        self.observation_space = agent.observation_space

    def predict(self, observation, deterministic=True):
        self.seen.append(np.array(observation, copy=True))
        return self.agent.predict(observation, deterministic=deterministic)


def training_trace(env, agent, decisions=30):
    """What ``agent`` saw in the wrapped ``env`` from seed 0 over ``decisions`` decisions (and the one
    after), and q after each: (decisions + 1, n) and (decisions, 3)."""
    observation, _ = env.reset(seed=0)
    seen, trace = [observation], []
    for _ in range(decisions):
        observation, *_ = env.step(agent.predict(observation, deterministic=True)[0])
        seen.append(observation)
        trace.append(observation[:3])
    return np.array(seen), np.array(trace)


def test_a_disturbance_observing_policy_sees_what_the_agent_saw_in_training(tmp_path):
    env = wrap(circle_env(friction_scale=1.0), "osc", 0.2, 10, observe_disturbance=True)
    agent = perturbed_agent(env)
    sidecar = {"base_policy": "osc", "scale": 0.2, "action_repeat": 10, "observe_disturbance": True}
    path = save_agent(agent, tmp_path / "agent.zip", sidecar)
    trained_on, trace = training_trace(env, agent)
    policy = residual_policy(path, circle_env())
    assert policy.observer is not None and policy.observation_size == 37
    policy.agent = RecordingAgent(policy.agent)
    episode = run_episode("PumaCircle-v0", "residual", 0, max_steps=300, policy=policy, condition="friction")
    seen = np.concatenate(policy.agent.seen)
    assert seen.shape == (30, 40)
    np.testing.assert_array_equal(seen, np.array(trained_on[:30]))  # the feature included, bit for bit
    assert np.abs(seen[5:, 37:]).max() > 1e-3  # and it is there: the friction
    np.testing.assert_allclose(episode.q[9::10], np.array(trace), rtol=0, atol=1e-12)


class StubAgent:
    """An agent whose residual is the next row of ``residuals`` at each decision (a (n, 37) batch in)."""

    def __init__(self, residuals):
        self.residuals, self.calls = [np.asarray(r, dtype=np.float32) for r in residuals], 0
        self.observation_space = gym.spaces.Box(-np.inf, np.inf, (37,))

    def predict(self, observation, deterministic=True):
        residual = self.residuals[self.calls]
        self.calls += 1
        return np.tile(residual, (len(observation), 1)), None


def test_residual_policy_demands_base_plus_residual_before_the_clip():
    limits = np.array([100.0, 50.0, 10.0])
    agent = StubAgent([[1.0, 0.5, -1.0], [-1.0, 0.0, 0.25]])
    base = FixedPolicy([0.95, 0.0, -0.5])
    policy = ResidualPolicy(agent=agent, base_policy=base, scale=0.2, action_repeat=2, torque_limits=limits)
    observation, state = np.zeros(37), None
    expected = [[1.15, 0.1, -0.7], [1.15, 0.1, -0.7], [0.75, 0.0, -0.45]]  # base + 0.2 * the held residual
    for k, want in enumerate(expected):
        action, state, demanded = policy.predict_torque(observation, state, np.array([k == 0]))
        np.testing.assert_allclose(demanded, np.array(want) * limits, rtol=1e-6)
        np.testing.assert_allclose(action, np.clip(want, -1, 1), rtol=1e-6)
    assert agent.calls == 2 and base.calls == 3  # the agent decides every 2 steps, the base every step
    policy = ResidualPolicy(StubAgent([[1.0, 0.5, -1.0]]), base, 0.2, 2, limits)
    action, state = policy.predict(observation)  # predict: the same action, without the torque
    np.testing.assert_allclose(action, [1.0, 0.1, -0.7], rtol=1e-6)
    assert state.steps.tolist() == [1]


# ---------------------------------------------------------------- the CLI and the bundled model
@pytest.mark.heavy
def test_train_command_smoke_run(tmp_path, capsys):
    argv = ["train", "--timesteps", "200", "--eval-every", "100", "--friction-scale", "1", "--eval-seeds", "1000"]
    argv += ["--out", str(tmp_path)]
    argv.append("--no-progress")
    assert main(argv) == 0
    out = capsys.readouterr().out
    assert "untrained (= the base)" in out
    run = tmp_path / "PumaCircle-v0_friction_residual_task_pd_seed0"
    sidecar = json.loads((run / "best_model.json").read_text())
    assert sidecar["env_id"] == "PumaCircle-v0" and sidecar["env_kwargs"] == {"friction_scale": 1.0}
    assert sidecar["base_policy"] == "task_pd" and sidecar["scale"] == 0.2 and sidecar["action_repeat"] == 10
    load_agent(run / "best_model.zip")  # the sha256 matches
    assert (run / "learning_curve.csv").read_text().startswith("steps,minutes,score,rms_error")


@pytest.mark.parametrize("name", sorted(PRETRAINED))
def test_bundled_sidecars_name_the_plant_they_were_trained_on_in_the_envs_words(name):
    model = PRETRAINED[name]
    if not model.present():
        pytest.skip("no bundled model in this checkout")
    _, sidecar = load_agent(model.path)  # the zip still matches the sidecar's sha256
    assert sidecar["env_id"] == model.env_id
    env = gym.make(sidecar["env_id"], **sidecar["env_kwargs"])  # the kwargs replay on today's env
    if sidecar.get("friction_range"):  # drawn per episode from the range: the env's own scale stays 0
        assert sidecar["friction_range"] == [0.0, 2.0] and sidecar["env_kwargs"]["friction_scale"] == 0.0
        env = gym.make(sidecar["env_id"], **{**sidecar["env_kwargs"], "friction_scale": 1.0})
    elif sidecar.get("friction_scales"):  # a plan residual: each episode on one of these plants
        assert sidecar["friction_scales"] == [0.0, 1.0] and "friction_scale" not in sidecar["env_kwargs"]
        env = gym.make(sidecar["env_id"], **{**sidecar["env_kwargs"], "friction_scale": 1.0})
    else:
        assert sidecar["env_kwargs"] == {"friction_scale": 1.0}
    np.testing.assert_array_equal(env.unwrapped.model.dof_damping, [10, 5, 0.5])


def test_a_tracking_checkpoint_is_scored_by_its_rms_after_the_start_transient():
    from puma_gym.rl.train_config import TRAIN_RESET_NOISE, TrainConfig
    from puma_gym.rl.training import evaluate
    from puma_gym.tasks.transient import START_TRANSIENT

    class Untrained:  # a residual of zero: the base alone
        def predict(self, observation, deterministic=True):
            return np.zeros(3, dtype=np.float32), None

    config = TrainConfig(friction_scale=1.0)
    scored = evaluate(Untrained(), config.evaluation_env(), config.evaluation_episodes()[:1])
    # The same episode by hand, control step by control step: task_pd on the validation seed's start.
    env = gym.make("PumaCircle-v0", friction_scale=1.0, reset_noise_scale=TRAIN_RESET_NOISE)
    policy = make_policy("task_pd", env)
    observation, _ = env.reset(seed=config.eval_seeds[0])
    errors, times = [], []
    while True:
        observation, _, terminated, truncated, info = env.step(policy.predict(observation)[0])
        errors.append(info["position_error"])
        times.append(info["time"])
        if terminated or truncated:
            break
    errors, times = np.array(errors), np.array(times)
    assert scored["rms_error"] == pytest.approx(np.sqrt(np.mean(errors**2)), rel=1e-9)
    after = errors[
        times > START_TRANSIENT + 1e-9
    ]  # the step at 0.2 s (0.2 + 3e-17 on MuJoCo's clock) is the transient's
    assert scored["score"] == scored["rms_after_start"] == pytest.approx(np.sqrt(np.mean(after**2)), rel=1e-9)


def test_a_tracking_checkpoint_whose_validation_episode_diverges_is_never_the_best():
    # A diverged step reports MuJoCo's reset clock (t = 0.002 s) and an infinite error: the score must
    # not leave it out as "before the start", it must be inf.
    from puma_gym.rl.train_config import TrainConfig
    from puma_gym.rl.training import evaluate

    config = TrainConfig(friction_scale=1.0)
    env = config.evaluation_env()

    class DivergesAtAgentStep30:
        calls = 0

        def predict(self, observation, deterministic=True):
            DivergesAtAgentStep30.calls += 1
            if DivergesAtAgentStep30.calls == 30:
                env.unwrapped.data.qvel[0] = np.inf
            return np.zeros(3, dtype=np.float32), None

    scored = evaluate(DivergesAtAgentStep30(), env, config.evaluation_episodes()[:1])
    assert DivergesAtAgentStep30.calls == 30  # it ended there
    assert scored["score"] == scored["rms_after_start"] == scored["rms_error"] == np.inf


def test_a_stateful_base_is_refused_rather_than_run_without_its_state():
    from puma_gym.rl.train_config import TrainConfig

    with pytest.raises(ValueError, match="carries a state between control steps"):
        TrainConfig(base="osc_adaptive", friction_scale=1.0).make_env()
    with pytest.raises(ValueError, match="carries a state between control steps"):
        TrainConfig(base="osc_adaptive", friction_scale=1.0, n_envs=2).make_vec_env()


# ---------------------------------------------------------------- a sidecar of an older version
def test_a_sidecar_with_a_fade_radius_is_refused_and_a_null_one_loads(tmp_path):
    # Older versions wrote "fade_radius" (null unless the residual was weighed down near the goal):
    # a null one is a residual as this version runs it, a number one is a policy it cannot run.
    env = wrap(gym.make("PumaReachMinTime-v0"), "time_optimal", 0.2, 10)
    sidecar = {"env_id": "PumaReachMinTime-v0", "base_policy": "time_optimal", "scale": 0.2, "action_repeat": 10}
    agent = make_agent(env, seed=0)
    kept = save_agent(agent, tmp_path / "null" / "agent.zip", {**sidecar, "fade_radius": None})
    assert isinstance(residual_policy(kept, gym.make("PumaReachMinTime-v0")), ResidualPolicy)
    faded = save_agent(agent, tmp_path / "faded" / "agent.zip", {**sidecar, "fade_radius": 0.1})
    with pytest.raises(ValueError, match=r"faded near the goal \(fade_radius 0.1\); this version has no fade"):
        residual_policy(faded, gym.make("PumaReachMinTime-v0"))


@pytest.mark.parametrize("error_gain", [None, 1000.0])
def test_a_disturbance_observing_policy_on_a_batch_is_its_rows_and_a_new_episode_forgets(tmp_path, error_gain):
    env = wrap(circle_env(), "osc", 0.2, 3, observe_disturbance=True, error_gain=error_gain)
    sidecar = {"base_policy": "osc", "scale": 0.2, "action_repeat": 3, "observe_disturbance": True,
               "error_gain": error_gain}  # fmt: skip
    path = save_agent(perturbed_agent(env), tmp_path / "agent.zip", sidecar)

    def run(policy, frictions, steps, restart_at=None):
        envs = [circle_env(friction_scale=f) for f in frictions]
        observations = np.array([e.reset(seed=0)[0] for e in envs])
        state, actions = None, []
        for k in range(steps):
            start = np.array([k == 0 or k == restart_at] * len(envs))
            action, state = policy.predict(observations, state, start)
            actions.append(action)
            observations = np.array([e.step(a)[0] for e, a in zip(envs, action)])
        return np.array(actions), state

    policy = residual_policy(path, circle_env())
    both, _ = run(policy, [0.0, 1.0], 12)
    for row, friction in enumerate([0.0, 1.0]):
        alone, _ = run(policy, [friction], 12)
        np.testing.assert_allclose(both[:, row], alone[:, 0], rtol=0, atol=1e-6)
    _, state = run(policy, [1.0], 6)  # decisions at steps 0 and 3: steps 3-4 and 4-5 summed since
    assert state.observed.count.tolist() == [2] and state.steps.tolist() == [6]
    _, state = run(policy, [1.0], 6, restart_at=5)  # a new episode at step 5: a decision, from nothing
    assert state.observed.count.tolist() == [0] and state.steps.tolist() == [1]


def test_a_saved_disturbance_unit_comes_back_and_a_mismatched_observation_is_refused(tmp_path):
    env = wrap(circle_env(), "osc", 0.2, 10, observe_disturbance=True)
    sidecar = {"base_policy": "osc", "scale": 0.2, "action_repeat": 10, "observe_disturbance": True}
    recorded = save_agent(make_agent(env, seed=0), tmp_path / "recorded.zip", {**sidecar, "disturbance_scale": 0.2})
    assert residual_policy(recorded, circle_env()).observer.scale == 0.2  # the unit it was trained in
    unrecorded = save_agent(make_agent(env, seed=0), tmp_path / "unrecorded.zip", sidecar)
    assert residual_policy(unrecorded, circle_env()).observer.scale == 1.0  # the torque limits
    blind = save_agent(make_agent(env, seed=0), tmp_path / "blind.zip", {**sidecar, "observe_disturbance": False})
    with pytest.raises(ValueError, match=r"the model observes \(40,\) entries, \(37,\) here"):
        residual_policy(blind, circle_env())


def test_an_error_viewing_policy_sees_what_the_agent_saw_in_training(tmp_path):
    # Both views at once: the env's 37 entries, the disturbance's 3, then the magnified error's 6.
    env = wrap(circle_env(friction_scale=1.0), "osc", 0.2, 10, observe_disturbance=True, error_gain=1000.0)
    assert env.observation_space.shape == (46,)
    agent = perturbed_agent(env)
    sidecar = {"base_policy": "osc", "scale": 0.2, "action_repeat": 10, "observe_disturbance": True,
               "error_gain": 1000.0}  # fmt: skip
    path = save_agent(agent, tmp_path / "agent.zip", sidecar)
    trained_on, trace = training_trace(env, agent)
    # The view is the observation's own error and rate (entries 30-35) in mm, not a copy of the raw ones.
    np.testing.assert_allclose(trained_on[:, 40:], np.clip(1000.0 * trained_on[:, 30:36], -50, 50), rtol=1e-6)
    assert np.abs(trained_on[1:, 40:43]).max() > 0.1  # a tenth of a millimetre is now a tenth
    policy = residual_policy(path, circle_env())
    assert policy.error_gain == 1000.0 and policy.observation_size == 37
    policy.agent = RecordingAgent(policy.agent)
    episode = run_episode("PumaCircle-v0", "residual", 0, max_steps=300, policy=policy, condition="friction")
    seen = np.concatenate(policy.agent.seen)
    assert seen.shape == (30, 46)
    np.testing.assert_array_equal(seen, trained_on[:30])  # bit for bit
    np.testing.assert_allclose(episode.q[9::10], np.array(trace), rtol=0, atol=1e-12)
    blind = save_agent(perturbed_agent(env), tmp_path / "blind.zip", {**sidecar, "error_gain": None})
    with pytest.raises(ValueError, match=r"the model observes \(46,\) entries, \(40,\) here"):
        residual_policy(blind, circle_env())
    other = save_agent(perturbed_agent(env), tmp_path / "other.zip", {**sidecar, "error_bound": 20.0})
    with pytest.raises(ValueError, match=r"clipped to \+-20.0, this version clips to \+-50.0"):
        residual_policy(other, circle_env())


def test_an_error_gain_is_refused_out_of_range_and_on_a_foreign_observation():
    from puma_gym.rl.error_view import check_error_gain

    with pytest.raises(ValueError, match=r"error_gain must be a number in \[1, 1e\+06\]"):
        wrap(circle_env(), "osc", 0.2, 10, error_gain=0.5)
    with pytest.raises(ValueError, match=r"error_gain needs a puma_gym task's observation \(37 or 16 entries\)"):
        check_error_gain(1000.0, 10)
    with pytest.raises(ValueError, match="error_gain trains on one env"):
        TrainConfig(error_gain=1000.0, n_envs=4)
    assert TrainConfig(error_gain=1000.0).run_name.endswith("_error1000_seed0")


def test_the_minimum_time_error_view_is_the_distance_to_the_goal_and_the_speed():
    env = ResidualWrapper(gym.make("PumaReachMinTime-v0"), None, action_repeat=5, error_gain=100.0)
    assert env.observation_space.shape == (22,)
    observation, _ = env.reset(seed=0)
    for _ in range(3):
        observation, *_ = env.step(np.array([0.5, -0.5, 0.2]))
    q, qd, goal = observation[0:3], observation[3:6], observation[6:9]
    expected = np.clip(100.0 * np.concatenate([q - goal, qd]).astype(np.float64), -50, 50)
    np.testing.assert_allclose(observation[16:], expected, rtol=1e-6)
    assert np.abs(observation[19:]).max() > 1.0  # it moves: the speed is in the view
    assert TrainConfig(env_id="PumaReachMinTime-v0", base="time_optimal", error_gain=100.0).error_gain == 100.0
