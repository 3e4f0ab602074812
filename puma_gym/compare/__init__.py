"""The comparison run: every policy on every task, nominal and with joint friction, over seeds.

``compare(CompareConfig(...))`` rolls out each (task, condition, policy, seed) with
``puma_gym.rollout`` (``scheduling``: which episodes, batched or one by one, on how many
processes), summarises the episodes in one table (``summaries``; written as CSV and Markdown by
``tables``) and draws the seed report's figures (``plots``); ``puma-gym compare`` is ``report``,
this function with the config's fields as its flags (``command``). The tasks are the registered
ids and ``rollout.TASK_VARIANTS`` (the circle at the torque limits); the minimum-time task's rows
add the time to the goal and the optimality gap.
"""

from puma_gym.compare.command import CompareConfig, Comparison, check_names, compare, file_label, report
from puma_gym.compare.scheduling import BATCH_MIN_SEEDS, default_policies, run_all, runs_for, seed_independent
from puma_gym.compare.summaries import Summary, summarize
from puma_gym.compare.tables import COLUMNS, markdown_table, table_rows, text_table, write_tables

__all__ = [
    "BATCH_MIN_SEEDS",
    "COLUMNS",
    "CompareConfig",
    "Comparison",
    "Summary",
    "check_names",
    "compare",
    "default_policies",
    "file_label",
    "markdown_table",
    "report",
    "run_all",
    "runs_for",
    "seed_independent",
    "summarize",
    "table_rows",
    "text_table",
    "write_tables",
]
