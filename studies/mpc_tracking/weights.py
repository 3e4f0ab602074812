"""The MPC of one weight design, as a policy factory that pickles to the evaluation's workers."""

from __future__ import annotations

from typing import Any

from puma_gym.baselines.mpc import MpcWeights, TrackingMpc
from puma_gym.baselines.registry import arm_config


def weighted_mpc(env: Any, position: float, velocity: float) -> TrackingMpc:
    """``mpc`` on the nominal model with the QP's weights (position rad, velocity rad/s)."""
    config = arm_config(env)
    weights = MpcWeights(position=position, velocity=velocity)
    return TrackingMpc(config.nominal_robot, config.dt, weights=weights, clock=config.objective.clock)
