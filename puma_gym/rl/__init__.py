"""The rl extra (``pip install -e ".[rl]"``: torch, stable-baselines3): the residual wrapper and agent,
their training (``puma-gym train``), the bundled learned models and the policies of saved agents.

It builds on the core and registers nothing of its own: the core registry
(``puma_gym.baselines.POLICIES``) lists the bundled learned policies and builds them through
``puma_gym.rl.registry`` by name, so the core never imports this package. Importing it imports no torch.
"""

from puma_gym.rl.registry import PRETRAINED, Pretrained, load_residual, residual_from, residual_policy

__all__ = ["PRETRAINED", "Pretrained", "load_residual", "residual_from", "residual_policy"]
