"""The model a model-based policy is built on: the nominal one by default, the plant's own for an
oracle, or any declared one in between (``make_policy("mpc", env, model={"friction_scale": 0.5})``).

A declared model says what the controller designer believes about the plant: the scale of the
model file's documented joint friction, a payload at the tool (kg) and the fraction of the torque
limits the motors deliver. It never reads the env's plant unless asked to (``"plant"``).
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

from puma_gym.models import FRICTION_SCALE_RANGE, PAYLOAD_RANGE, load_model
from puma_gym.robot import Puma
from puma_gym.validation import Interval

RANGES = {
    "friction_scale": FRICTION_SCALE_RANGE,
    "payload": PAYLOAD_RANGE,
    "torque_limit_scale": Interval(0, 1, open_low=True),
}
PLANT = "plant"  # the declared model that is the env's own plant: the oracle's


@dataclass(frozen=True)
class DeclaredModel:
    """A controller's model of the plant.

    Attributes:
        friction_scale: the model file's documented viscous and Coulomb friction times this.
        payload: kg at the tool point.
        torque_limit_scale: the fraction of the torque limits the controller believes its motors deliver.
    """

    friction_scale: float = 0.0
    payload: float = 0.0
    torque_limit_scale: float = 1.0

    @classmethod
    def checked(cls, model: dict[str, Any] | str | DeclaredModel | None, plant: Any) -> DeclaredModel:
        """The declared model of ``model``: None the nominal one, ``"plant"`` the env's own (its
        settings ``plant``), a dict of ``RANGES``' keys. ValueError naming a bad key or value and
        the accepted ones."""
        if model is None:
            return cls()
        if isinstance(model, DeclaredModel):
            return model
        if model == PLANT:
            return cls(plant.friction_scale, plant.payload, plant.torque_limit_scale)
        if not isinstance(model, dict):
            raise ValueError(f"model must be None, {PLANT!r} or a dict with keys {sorted(RANGES)}, got {model!r}")
        unknown = sorted(set(model) - set(RANGES))
        if unknown:
            raise ValueError(f"model has unknown keys {unknown}: a declared model sets {sorted(RANGES)}")
        return cls(**{name: RANGES[name].check(value, f"model[{name!r}]") for name, value in model.items()})

    def robot(self, xml_file: str | None) -> Puma:
        """The declared rigid-body model: the model file with the declared payload (friction is not in it)."""
        if self.payload == 0.0:
            return Puma(xml_file)
        return Puma.from_model(load_model(xml_file, scene=False, payload=self.payload))

    def as_dict(self) -> dict[str, float]:
        """The declared model in words, for a scorecard."""
        return {name: float(getattr(self, name)) for name in RANGES}
