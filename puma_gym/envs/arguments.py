"""The env's own kwargs: each one's accepted range and meaning, checked from here, documented from here.

``PumaEnv`` checks its numeric kwargs against ``RANGES`` and the env pages' Arguments tables are
generated from ``COMMON_ARGUMENTS`` (defaults read from the signature), so what is accepted, what
is documented and what is checked cannot drift apart. A task's own kwargs are documented by the
task (``puma_gym.tasks.TASK_DOCS``).
"""

from __future__ import annotations

from puma_gym.tasks import Argument
from puma_gym.validation import Interval

# Beyond 10 kg the shoulder cannot hold the stretched arm (about 157 N m of its 156.4).
RANGES = {
    "frame_skip": Interval(1, 20, "physics steps of 1 ms", integer=True),
    "payload": Interval(0, 10, "kg"),
    "friction_scale": Interval(0, 10),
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
    Argument("friction", "bool", "`True`, `False`", "the documented joint friction on (model mismatch)"),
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
        "the documented friction times this (`None`: `friction`)",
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
