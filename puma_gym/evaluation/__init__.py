"""The evaluation engine: what ``puma-gym compare``, ``puma-gym evaluate`` and ``puma-gym sweep`` share.

- ``protocols``: the one ``CONDITIONS`` table, ``EpisodeSpec`` (the one description of an episode)
  and the versioned protocols (``tracking`` on the reference banks, ``course``, ``min_time``, and
  compare's ``OVERVIEW``).
- ``policies``: the policy to run from what the user typed (a registered name, an SB3 zip, a
  ``module:factory``) and whether it takes batches.
- ``summaries``: one record per episode and the summary of a group of them (the pooled figures and,
  per metric, ``statistics``).
- ``statistics``: the mean and the interquartile mean with their stratified-bootstrap intervals, and
  the sample std.
- ``scheduler``: units of work (batches of the native vector env, or single episodes), run here, on
  spawned worker processes or as Ray tasks, with one progress bar.
- ``store``: the resumable SQLite store, one row per episode.
- ``engine``: ``run(requests, ...)``, the faces' one entry.

Compare (the quick overview), evaluate (a policy on a protocol, its scorecard) and sweep (a grid of
conditions) are the faces: each builds its requests, runs them here and reports the records.
"""
