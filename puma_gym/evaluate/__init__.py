"""Scoring a policy on a fixed, named, versioned protocol: ``puma-gym evaluate``, the engine's reporting face.

``evaluate(EvaluateConfig(policy=..., protocol=...))`` runs every episode of the protocol's split
(``puma_gym.evaluation.protocols``: the tracking banks' references, the course's episodes, or the
minimum-time task's goal pairs, nominal and with joint friction) through the engine, as compare
and the sweeps do, and writes a scorecard: JSON following the shipped schema (``schema``,
``scorecard.schema.json``) with every aggregate's mean and IQM and their intervals, a Markdown
table and a figure beside the protocol's reference policies. The policy is a registered name, an
SB3 model zip with its algorithm, or ``package.module:factory`` (``puma_gym.evaluation.policies``);
several files of one policy are scored as its training seeds.
"""

from puma_gym.evaluate.command import EvaluateConfig, Evaluation, evaluate, report, selected_episodes
from puma_gym.evaluate.schema import SCHEMA_PATH, SCHEMA_VERSION, scorecard_schema, validate
from puma_gym.evaluate.scorecard import check_comparable, load_scorecard
from puma_gym.evaluation.policies import SB3_ALGORITHMS, PolicySource, parse_policy
from puma_gym.evaluation.protocols import CONDITIONS, PROTOCOLS, EpisodeSpec, Protocol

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
    "check_comparable",
    "evaluate",
    "load_scorecard",
    "parse_policy",
    "report",
    "scorecard_schema",
    "selected_episodes",
    "validate",
]
