"""Options from dataclasses: every command's flags are its config's fields, typed once."""

import argparse
import dataclasses

import pytest

from puma_gym.cli import COMMANDS, _load, build_parser
from puma_gym.config import add_options, from_namespace, option, parse


def flags_of(config_type):
    parser = argparse.ArgumentParser()
    add_options(parser, config_type)
    return {action.dest: action for action in parser._actions if action.dest != "help"}


@pytest.mark.parametrize("name", sorted(COMMANDS))
def test_each_command_takes_exactly_its_config_fields(name):
    config_type = _load(COMMANDS[name].config)
    fields = [f.name for f in dataclasses.fields(config_type) if f.metadata.get("cli", True)]
    assert sorted(flags_of(config_type)) == sorted(fields)
    # No flags: the config's own defaults (the command line adds nothing of its own).
    args = build_parser().parse_args([name])
    assert from_namespace(config_type, args) == config_type()


def test_flag_kinds():
    @dataclasses.dataclass
    class Example:
        count: int = option(3, "how many")
        names: list[str] = option(lambda: ["a"], "which", factory=True)
        seeds: tuple[int, ...] = option((1, 2), "seeds")
        scale: float | None = option(None, "a bound")
        plots: bool = option(True, "only print")
        video: bool = option(False, "record")
        hidden: dict = option(dict, "not a flag", cli=False, factory=True)
        env_id: str = option("x", "an id", flag="--env")

    flags = flags_of(Example)
    assert "--no-plots" in flags["plots"].option_strings and "--video" in flags["video"].option_strings
    assert "--env" in flags["env_id"].option_strings and "hidden" not in flags
    parsed = parse(Example, ["--count", "4", "--names", "b", "c", "--seeds", "5", "--scale", "0.5", "--no-plots"])
    assert parsed == Example(count=4, names=["b", "c"], seeds=(5,), scale=0.5, plots=False)
    assert parse(Example, []) == Example()
    with pytest.raises(SystemExit):
        parse(Example, ["--count", "many"])


def test_train_flags_keep_their_documented_names():
    args = build_parser().parse_args(
        ["train", "--env", "PumaCircle-v0", "--base", "task_pd", "--friction-scale", "1", "--no-progress"]
    )
    config = from_namespace(_load(COMMANDS["train"].config), args)
    assert config.env_id == "PumaCircle-v0" and config.friction_scale == 1.0 and not config.progress
    assert config.scale == 0.2 and config.run_name == "PumaCircle-v0_friction_residual_task_pd_seed0"


@pytest.mark.parametrize(
    ("friction_scale", "condition"), [(0.0, "nominal"), (1.0, "friction"), (2.0, "friction2x"), (0.5, "friction0.5x")]
)
def test_train_runs_are_named_by_their_friction(friction_scale, condition):
    from puma_gym.rl.train_config import TrainConfig

    config = TrainConfig(friction_scale=friction_scale, seed=3)
    assert config.run_name == f"PumaCircle-v0_{condition}_residual_task_pd_seed3"
    assert config.make_env().unwrapped.model.dof_damping[0] == pytest.approx(10.0 * friction_scale)


@pytest.mark.parametrize("bad", [-0.5, 10.5, True, "1"])
def test_train_refuses_a_friction_scale_outside_its_range(bad):
    from puma_gym.rl.train_config import TrainConfig

    with pytest.raises(ValueError, match=r"friction_scale must be a number in \[0, 10\]"):
        TrainConfig(friction_scale=bad)
