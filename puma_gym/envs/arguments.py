"""The env's own kwargs: each one's accepted range and meaning, checked from here, documented from here.

``EnvSettings.checked`` checks ``PumaEnv``'s numeric kwargs against ``RANGES`` (the model
variants' ranges, friction and payload, are ``puma_gym.models``' own, which ``load_model`` applies)
and the env pages' Arguments tables are
generated from ``COMMON_ARGUMENTS`` (defaults read from the signature), so what is accepted, what
is documented and what is checked cannot drift apart. A task's own kwargs are documented by the
task (``puma_gym.tasks.TASK_DOCS``).
"""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path

from puma_gym.models import FRICTION_SCALE_RANGE, FRICTION_SHAPE_RANGE, PAYLOAD_RANGE
from puma_gym.tasks import Argument
from puma_gym.validation import Interval, check_vector

RANGES = {
    "frame_skip": Interval(1, 20, "physics steps of 1 ms", integer=True),
    "payload": PAYLOAD_RANGE,
    "friction_scale": FRICTION_SCALE_RANGE,
    "friction_shape": FRICTION_SHAPE_RANGE,
    "observation_noise": Interval(0, 0.1, "rad on q, rad/s on qd (a standard deviation)"),
    "action_delay": Interval(0, 50, "control steps", integer=True),
    "torque_limit_scale": Interval(0, 1, open_low=True),
    "tracking_weight": Interval(0, 100),
    "velocity_weight": Interval(0, 100),
    "control_weight": Interval(0, 100),
    "width": Interval(1, 4096, "px", integer=True),
    "height": Interval(1, 4096, "px", integer=True),
}
# Each entry of tracking_scale and velocity_scale, in the units of the task's error.
SCALE_RANGE = Interval(0, 100, open_low=True)

COMMON_ARGUMENTS = (
    Argument("frame_skip", "int", str(RANGES["frame_skip"]), "physics steps per control step (2: 500 Hz)"),
    Argument(
        "payload",
        "float",
        str(RANGES["payload"]),
        "mass at the tool point (model mismatch); 10 kg is all the arm holds",
    ),
    Argument(
        "friction_scale",
        "float",
        str(RANGES["friction_scale"]),
        "the documented joint friction (model mismatch) times this: 0 none, 1 the documented one",
    ),
    Argument(
        "friction_shape",
        "float",
        str(RANGES["friction_shape"]),
        "the documented velocity-squared and cubic joint friction (outside every viscous + Coulomb "
        "estimator's model) times this: 0 none",
    ),
    Argument(
        "observation_noise",
        "float",
        str(RANGES["observation_noise"]),
        "Gaussian std added to the q and qd the policy sees (and what follows from them), not to the state",
    ),
    Argument("action_delay", "int", str(RANGES["action_delay"]), "control steps between an action and the motors"),
    Argument(
        "torque_limit_scale",
        "float",
        str(RANGES["torque_limit_scale"]),
        "weaker motors: they saturate at this fraction",
    ),
    Argument("tracking_weight", "float", str(RANGES["tracking_weight"]), "weight of reward_tracking"),
    Argument("velocity_weight", "float", str(RANGES["velocity_weight"]), "weight of reward_velocity"),
    Argument("control_weight", "float", str(RANGES["control_weight"]), "weight of reward_control"),
    Argument("tracking_scale", "3 floats", f"each in {SCALE_RANGE}", "error normaliser s_e (`None`: the task's)"),
    Argument("velocity_scale", "3 floats", f"each in {SCALE_RANGE}", "error-rate normaliser s_v (`None`: the task's)"),
    Argument("render_mode", "str", '`None`, `"human"`, `"rgb_array"`, `"depth_array"`', "Gymnasium's render modes"),
    Argument(
        "render_quality",
        "str",
        '`"fast"`, `"pretty"`',
        "fast: no shadows, reflections or multisampling (a few ms per frame); pretty: all three",
    ),
    Argument("width", "int", str(RANGES["width"]), "frame width"),
    Argument("height", "int", str(RANGES["height"]), "frame height"),
    Argument(
        "camera_name", "str", "a camera of the model", '`None`: `"side"` if the model has it, else the free camera'
    ),
    Argument("camera_id", "int", "[-1, cameras - 1]", "overrides camera_name; -1 is MuJoCo's free camera"),
    Argument("xml_file", "str", "an MJCF file with the Puma names", "`None`: the bundled scene"),
)


ScaleTriple = tuple[float, float, float]  # a per-axis scale, frozen in the settings


@dataclass(frozen=True)
class EnvSettings:
    """A ``PumaEnv``'s own settings, checked: everything beyond the task that decides how it runs.

    Public and immutable: ``PumaVectorEnv`` runs N arms with the settings of one configured env
    (``env.settings``), and ``env.settings.kwargs()`` gives them back as ``PumaEnv`` kwargs.

    Attributes:
        xml_file: the model file, resolved (None: the bundled scene).
        frame_skip: physics steps of 1 ms per control step.
        friction_scale: the documented joint friction times this (0: none).
        friction_shape: the documented velocity-squared and cubic joint friction times this (0: none).
        payload: kg at the tool point.
        observation_noise: std of the Gaussian noise on the q (rad) and qd (rad/s) the policy sees.
        action_delay: control steps between an action and the motors.
        torque_limit_scale: the fraction of the torque limits the motors deliver.
        tracking_weight, velocity_weight, control_weight: the tracking reward's weights.
        tracking_scale, velocity_scale: the reward's normalisers (None: the task's).
    """

    xml_file: str | None = None
    frame_skip: int = 2
    friction_scale: float = 0.0
    friction_shape: float = 0.0
    payload: float = 0.0
    observation_noise: float = 0.0
    action_delay: int = 0
    torque_limit_scale: float = 1.0
    tracking_weight: float = 1.0
    velocity_weight: float = 0.1
    control_weight: float = 0.05
    tracking_scale: ScaleTriple | None = None
    velocity_scale: ScaleTriple | None = None

    @classmethod
    def checked(cls, **kwargs: object) -> EnvSettings:
        """The settings from ``PumaEnv``'s kwargs, each checked against its range (ValueError naming
        the kwarg and the range)."""
        values = dict(kwargs)
        for name, value in kwargs.items():
            if name in RANGES:
                values[name] = RANGES[name].check(value, name)
            elif name in ("tracking_scale", "velocity_scale") and value is not None:
                values[name] = _scale(value, name)
        return cls(**values)

    def kwargs(self) -> dict[str, object]:
        """These settings as ``PumaEnv`` keyword arguments."""
        return {name: getattr(self, name) for name in self.__dataclass_fields__}


def _scale(value: object, name: str) -> ScaleTriple:
    scale = check_vector(value, name, 3)
    if not all(SCALE_RANGE.contains(s) for s in scale):
        raise ValueError(f"{name} must be 3 finite numbers in {SCALE_RANGE}, got {value!r}")
    return tuple(scale.tolist())


def resolved_model_file(xml_file: str | None) -> str | None:
    """``xml_file`` as an absolute path (None: the bundled scene). Resolved at once: Gymnasium
    would look a relative path up in its own assets."""
    return None if xml_file is None else str(Path(xml_file).expanduser().resolve())


def settings_and_task_kwargs(kwargs: dict[str, object]) -> tuple[EnvSettings, dict[str, object]]:
    """``PumaEnv``-style kwargs split into the checked ``EnvSettings`` and the task's own kwargs."""
    fields = EnvSettings.__dataclass_fields__
    own = {name: value for name, value in kwargs.items() if name in fields}
    if "xml_file" in own:
        own["xml_file"] = resolved_model_file(own["xml_file"])
    return EnvSettings.checked(**own), {name: value for name, value in kwargs.items() if name not in fields}
