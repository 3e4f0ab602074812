"""The evaluation engine: what ``puma-gym compare``, ``puma-gym evaluate`` and ``puma-gym sweep`` share.

``statistics``: the mean and the interquartile mean with their stratified-bootstrap intervals, and
the sample std.
"""
