"""The ``puma-gym`` command: parses a command's flags from its config dataclass and dispatches.

Each command is (config dataclass, where it lives, what runs it); the work is done by the
library function, so a script can call it with the same config.
"""

from __future__ import annotations

import argparse
import sys
from collections.abc import Callable, Sequence
from dataclasses import dataclass
from importlib import import_module
from typing import Any

from puma_gym.config import add_options, from_namespace


@dataclass(frozen=True)
class Command:
    """A subcommand: its help, its config class and its runner (``module:name`` each, imported on use),
    and how to install what the runner needs beyond the core package (None: nothing)."""

    help: str
    config: str
    run: str
    install: str | None = None


COMMANDS = {
    "robot": Command(
        "print pose, Jacobian, gravity and singularity measures",
        "puma_gym.robot_report:RobotConfig",
        "puma_gym.robot_report:robot_report",
    ),
    "trajectories": Command(
        "print the course's references (Table 2, blend) and plot them",
        "puma_gym.trajectories.report:TrajectoriesConfig",
        "puma_gym.trajectories.report:trajectories_report",
    ),
    "compare": Command(
        "the quick overview: every policy on a few episodes of every task (nominal and with friction), or "
        "the given tasks and seeds; table and figures",
        "puma_gym.compare:CompareConfig",
        "puma_gym.compare:report",
    ),
    "evaluate": Command(
        "score a policy (registered, SB3 zip or module:factory) on a fixed versioned protocol; scorecard",
        "puma_gym.evaluate:EvaluateConfig",
        "puma_gym.evaluate:report",
    ),
    "train": Command(
        "train a residual (or from-scratch) SAC agent (needs the rl extra)",
        "puma_gym.rl.train_config:TrainConfig",
        "puma_gym.rl.training:report",
        "the rl extra: pip install torch==2.13.0 && pip install -e '.[rl]'",
    ),
    "sweep": Command(
        "robustness sweep: every policy against payload, friction, noise and delay (local or Ray)",
        "puma_gym.sweep:SweepConfig",
        "puma_gym.sweep:report",
    ),
    "plan": Command(
        "minimum-time home -> ready: cubic vs CasADi vs toppra, and plots",
        "puma_gym.planning.report:PlanConfig",
        "puma_gym.planning.report:plan_report",
    ),
}


def _load(path: str) -> Any:
    module, name = path.split(":")
    return getattr(import_module(module), name)


def build_parser() -> argparse.ArgumentParser:
    parser = argparse.ArgumentParser(prog="puma-gym", description=__doc__.splitlines()[0])
    commands = parser.add_subparsers(dest="command", required=True)
    for name, command in COMMANDS.items():
        sub = commands.add_parser(name, help=command.help, description=command.help)
        add_options(sub, _load(command.config))
    return parser


def main(argv: Sequence[str] | None = None) -> int:
    args = build_parser().parse_args(argv)
    command = COMMANDS[args.command]
    try:
        try:
            run: Callable[[Any], str] = _load(command.run)
        except ImportError as error:
            if command.install is None:
                raise
            raise ValueError(f"{args.command} needs {command.install} ({error})") from None
        print(run(from_namespace(_load(command.config), args)))
    except ValueError as error:  # bad input: report it like argparse does, without a traceback
        print(f"puma-gym {args.command}: error: {error}", file=sys.stderr)
        return 2
    return 0


if __name__ == "__main__":
    sys.exit(main())
