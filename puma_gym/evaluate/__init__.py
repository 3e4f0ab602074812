"""Scoring a policy on a fixed, named, versioned protocol: ``puma-gym evaluate``.

``evaluate(EvaluateConfig(policy=..., protocol=...))`` rolls out every episode of the protocol's
split (``protocols``: the tracking tasks over fixed seeds, or the minimum-time task over a goal
bank's pairs, nominal and with joint friction) with ``puma_gym.rollout`` as the comparison does,
summarises them with the comparison's ``summarize`` and writes a scorecard: JSON following the
shipped schema (``schema``, ``scorecard.schema.json``), a Markdown table and a figure beside the
protocol's reference policies. The policy is a registered name, an SB3 model zip with its
algorithm, or ``package.module:factory`` (``policies``).
"""

from puma_gym.evaluate.command import EvaluateConfig, Evaluation, evaluate, report, run_spec, selected_episodes
from puma_gym.evaluate.policies import SB3_ALGORITHMS, PolicySource, parse_policy
from puma_gym.evaluate.protocols import CONDITIONS, PROTOCOLS, EpisodeSpec, Protocol
from puma_gym.evaluate.schema import SCHEMA_PATH, SCHEMA_VERSION, scorecard_schema, validate

__all__ = [
    "CONDITIONS",
    "PROTOCOLS",
    "SB3_ALGORITHMS",
    "SCHEMA_PATH",
    "SCHEMA_VERSION",
    "EpisodeSpec",
    "EvaluateConfig",
    "Evaluation",
    "PolicySource",
    "Protocol",
    "evaluate",
    "parse_policy",
    "report",
    "run_spec",
    "scorecard_schema",
    "selected_episodes",
    "validate",
]
