"""Studies: what was measured with puma_gym, each in its folder with its script, its raw records and its page.

Outside the wheel. Run one from the repository's root as ``python -m studies.<name>``.
"""
