"""osc_adaptive's friction estimate: how fast it converges, and what it buys across the friction axis.

On PumaCircle-v0 (one lap, the default episode: one deterministic episode per policy and scale, so
no figure is a mean and none has an interval) at each friction scale, runs ``osc_adaptive``
(never told the friction: it starts from zero) and records its estimate of every joint's viscous
and Coulomb friction at every control step, against the plant's (the documented friction times the
scale, read from the model file for this page only). Reports the time each estimate first stays
within 5 % of the plant's value, the estimate at the end of the lap, and the RMS tracking error
after the start transient of ``osc`` and ``osc_adaptive`` at every scale. Writes
``docs/results/adaptive.md`` and the convergence figure ``docs/results/adaptive_convergence.png``.

    python -m studies.adaptive_friction [--scales 0 0.5 1 2 3] [--laps 1]
"""

from __future__ import annotations

from dataclasses import asdict, dataclass, field
from pathlib import Path
from typing import Any

import gymnasium as gym
import numpy as np
from matplotlib.figure import Figure

import puma_gym  # noqa: F401  (registers the envs)
from benchmarks import pages
from puma_gym.baselines import make_policy
from puma_gym.baselines.adaptive import COULOMB_WIDTH, FORGETTING, estimates
from puma_gym.config import parse
from puma_gym.models import load_model
from puma_gym.robot import Puma
from puma_gym.tasks.transient import START_TRANSIENT, after_start
from studies.adaptive_friction.report import ENV_ID, JOINTS, TOLERANCE


@dataclass
class Args:
    scales: list[float] = field(default_factory=lambda: [0.0, 0.5, 1.0, 2.0, 3.0])
    laps: float = 1.0
    out: str = ""  # folder for the results page (default docs/results, and README's headline)


# The plants of the friction-shape section: the documented friction, a friction outside the
# estimator's viscous + Coulomb model (the envs' friction_shape), and both.
SHAPES = {"documented friction": {"friction_scale": 1.0}, "friction shape": {"friction_shape": 1.0},
          "both": {"friction_scale": 1.0, "friction_shape": 1.0}}  # fmt: skip


def run(name: str, plant: dict[str, float], laps: float) -> dict[str, np.ndarray]:
    """One episode of ``name``: time (s), position error (m), joint velocities (rad/s) and, for
    osc_adaptive, the estimates per step."""
    env = gym.make(ENV_ID, laps=laps, **plant)
    policy = make_policy(name, env)
    observation, _ = env.reset(seed=0)
    state, times, errors, viscous, coulomb, speeds = None, [], [], [], [], []
    while True:
        action, state = policy.predict(observation, state)
        observation, _, terminated, truncated, info = env.step(action)
        times.append(info["time"])
        errors.append(info["position_error"])
        speeds.append(observation[3:6].copy())
        if state is not None:
            found = estimates(state)
            viscous.append(found["viscous"][0])
            coulomb.append(found["coulomb"][0])
        if terminated or truncated:
            break
    env.close()
    return {"time": np.array(times), "error": np.array(errors), "viscous": np.array(viscous),
            "coulomb": np.array(coulomb), "qd": np.array(speeds)}  # fmt: skip


def plant_friction(qd: np.ndarray, plant: dict[str, float], numbers: dict[str, np.ndarray]) -> np.ndarray:
    """The plant's joint friction torque at the velocities qd (n, 3), N m, from the model file's
    documented numbers: viscous and Coulomb times friction_scale, velocity-squared and cubic times
    friction_shape (MuJoCo's frictionloss taken as its bound, the sign of qd)."""
    scale, shape = plant.get("friction_scale", 0.0), plant.get("friction_shape", 0.0)
    return (scale * (numbers["viscous"] * qd + numbers["coulomb"] * np.sign(qd))
            + shape * (numbers["quadratic"] * qd * np.abs(qd) + numbers["cubic"] * qd**3))  # fmt: skip


def fit_residual(episode: dict[str, np.ndarray], plant: dict[str, float], numbers: dict[str, np.ndarray]) -> dict:
    """Over the lap's second half (the estimate settled): per joint, the RMS of the plant's friction
    torque and of what osc_adaptive's viscous + Coulomb estimate leaves of it unexplained, N m."""
    late = episode["time"] > 0.5 * episode["time"][-1]
    qd = episode["qd"][late]
    plant_torque = plant_friction(qd, plant, numbers)
    estimate = episode["viscous"][late] * qd + episode["coulomb"][late] * np.tanh(qd / COULOMB_WIDTH)
    rms = lambda values: np.sqrt(np.mean(values**2, axis=0)).tolist()  # noqa: E731
    return {"plant_rms": rms(plant_torque), "unexplained_rms": rms(plant_torque - estimate)}


def settling_time(time: np.ndarray, estimate: np.ndarray, truth: float) -> float:
    """The first time after which ``estimate`` stays within ``TOLERANCE`` of ``truth`` (inf if never)."""
    off = np.abs(estimate - truth) > TOLERANCE * abs(truth)
    if not off.any():
        return float(time[0])
    last = int(np.flatnonzero(off)[-1])
    return float(time[last + 1]) if last + 1 < len(time) else float("inf")


def rms_after_start(episode: dict[str, np.ndarray]) -> float:
    late = episode["error"][after_start(episode["time"])]
    return 1e3 * float(np.sqrt(np.mean(late**2)))


def records_of(args: Args, episodes: dict, documented: dict[str, np.ndarray]) -> dict[str, Any]:
    """Each episode's figures: at every friction scale, osc's and osc_adaptive's RMS after the start (mm)
    and, for every joint and friction term, the plant's value, osc_adaptive's estimate at the end and
    the time it converged (s; inf: never)."""
    rows = []
    for scale, (osc, adaptive) in episodes.items():
        joints = [
            {kind: {"plant": scale * documented[kind][j], "end": adaptive[kind][-1, j],
                    "converged": settling_time(adaptive["time"], adaptive[kind][:, j], scale * documented[kind][j])}
             for kind in ("viscous", "coulomb")}
            for j in range(len(JOINTS))
        ]  # fmt: skip
        rows.append({"scale": scale, "osc_rms_mm": rms_after_start(osc), "adaptive_rms_mm": rms_after_start(adaptive),
                     "joints": joints})  # fmt: skip
    return pages.jsonable({"args": asdict(args), "forgetting": FORGETTING, "start_transient": START_TRANSIENT,
                           "scales": rows})  # fmt: skip


def shape_records(args: Args, numbers: dict[str, np.ndarray]) -> list[dict[str, Any]]:
    """The friction-shape section: per plant of ``SHAPES``, osc's and osc_adaptive's RMS after the
    start and osc_adaptive's fit residual."""
    rows = []
    for label, plant in SHAPES.items():
        osc, adaptive = run("osc", plant, args.laps), run("osc_adaptive", plant, args.laps)
        figures = {"osc_rms_mm": rms_after_start(osc), "adaptive_rms_mm": rms_after_start(adaptive)}
        rows.append({"plant": label, "kwargs": plant, **figures, **fit_residual(adaptive, plant, numbers)})
    return rows


def plot(episodes: dict, documented: dict[str, np.ndarray], folder: Path) -> None:
    """The page's figure: every scale's estimates over the lap against the plant's friction."""
    folder.mkdir(parents=True, exist_ok=True)
    figure = Figure(figsize=(12, 6), layout="constrained")
    axes = figure.subplots(2, 3, sharex=True)
    for row, kind, unit in ((0, "viscous", "N m s/rad"), (1, "coulomb", "N m")):
        for j, joint in enumerate(JOINTS):
            ax = axes[row, j]
            for k, (scale, (_, adaptive)) in enumerate(episodes.items()):
                ax.plot(adaptive["time"], adaptive[kind][:, j], color=f"C{k}", label=f"scale {scale:g}")
                ax.axhline(scale * documented[kind][j], color=f"C{k}", linestyle="--", linewidth=0.8)
            ax.set(title=f"{joint}: {kind} estimate [{unit}]", xlabel="time [s]" if row else "")
            ax.grid(True, alpha=0.3)
    axes[0, 0].legend(loc="best", fontsize=8, title="dashed: the plant's")
    figure.savefig(folder / "adaptive_convergence.png", dpi=110)


def main() -> None:
    args = parse(Args, description=__doc__)
    params = Puma().params
    documented = {"viscous": np.array(params.friction_viscous), "coulomb": np.array(params.friction_coulomb)}
    episodes = {s: tuple(run(name, {"friction_scale": s}, args.laps) for name in ("osc", "osc_adaptive"))
                for s in args.scales}  # fmt: skip
    plot(episodes, documented, Path(args.out) if args.out else pages.RESULTS_DIR)
    records = records_of(args, episodes, documented)
    model = load_model()  # the shape's documented numbers, read from the model file for this page only
    numbers = {
        **documented,
        **{kind: np.array(model.numeric(f"friction_{kind}").data) for kind in ("quadratic", "cubic")},
    }
    records["shapes"] = pages.jsonable(shape_records(args, numbers))
    title, renderer = "osc_adaptive: the online friction estimate", "studies.adaptive_friction.report:render"
    print(pages.write_page("adaptive", title, records, renderer, args.out or None).read_text())


if __name__ == "__main__":
    main()
