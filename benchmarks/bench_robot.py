"""Cost per call of Puma's analytic quantities beside MuJoCo's, measured in the same run.

The anchor is the same quantity from MuJoCo through its Python bindings: ``mj_forward`` followed by
reading the result (``site_xpos``, ``mj_jacSite``, ``qfrc_bias``, ``mj_fullM``); the page gives Puma's
time as a ratio to it, and beside it the cheapest MuJoCo pipeline that still yields the quantity
(e.g. ``mj_kinematics`` only for the pose).

    python -m benchmarks.bench_robot [--number 20000] [--repeat 7]
"""

from __future__ import annotations

from dataclasses import asdict, dataclass
from typing import Any

import mujoco
import numpy as np

from benchmarks import pages
from benchmarks._common import timings_us
from puma_gym import Puma
from puma_gym.config import parse
from puma_gym.models import load_model


@dataclass
class Args:
    number: int = 20000  # calls per timing
    repeat: int = 7  # timings; the minimum is reported (least disturbed by other load)
    seed: int = 0
    out: str = ""  # folder for the results page (default docs/results, and README's headline)


def measure(args: Args) -> dict[str, Any]:
    """Per-call timings (us, one per repeat) of each quantity: Puma, MuJoCo mj_forward + read, its minimal pipeline."""
    # Seeding: one random state, fixed by --seed.
    rng = np.random.default_rng(args.seed)
    robot = Puma()
    limits = robot.joint_limits
    q = rng.uniform(limits[:, 0], limits[:, 1])
    qd = rng.uniform(-1.0, 1.0, 3) * robot.velocity_limits

    model = load_model(scene=False)
    data = mujoco.MjData(model)
    site = model.site("tool").id
    jacp, jacr, full = np.zeros((3, 3)), np.zeros((3, 3)), np.zeros((3, 3))

    def mj_pose_forward():
        data.qpos[:] = q
        mujoco.mj_forward(model, data)
        return data.site_xpos[site].copy()

    def mj_pose_minimal():
        data.qpos[:] = q
        mujoco.mj_kinematics(model, data)
        return data.site_xpos[site].copy()

    def mj_jacobian_forward():
        data.qpos[:] = q
        mujoco.mj_forward(model, data)
        mujoco.mj_jacSite(model, data, jacp, jacr, site)
        return np.vstack([jacp[0], jacp[2], jacr[1]])

    def mj_jacobian_minimal():
        data.qpos[:] = q
        mujoco.mj_kinematics(model, data)
        mujoco.mj_comPos(model, data)
        mujoco.mj_jacSite(model, data, jacp, jacr, site)
        return np.vstack([jacp[0], jacp[2], jacr[1]])

    def mj_bias_forward(velocity):
        def run():
            data.qpos[:] = q
            data.qvel[:] = velocity
            mujoco.mj_forward(model, data)
            return data.qfrc_bias.copy()

        return run

    def mj_bias_minimal(velocity):
        def run():
            data.qpos[:] = q
            data.qvel[:] = velocity
            mujoco.mj_kinematics(model, data)
            mujoco.mj_comPos(model, data)
            mujoco.mj_comVel(model, data)
            mujoco.mj_rne(model, data, 0, data.qfrc_bias)
            return data.qfrc_bias.copy()

        return run

    def mj_mass_forward():
        data.qpos[:] = q
        mujoco.mj_forward(model, data)
        mujoco.mj_fullM(model, data, full)
        return full.copy()

    def mj_mass_minimal():
        data.qpos[:] = q
        mujoco.mj_kinematics(model, data)
        mujoco.mj_comPos(model, data)
        mujoco.mj_crb(model, data)
        mujoco.mj_fullM(model, data, full)
        return full.copy()

    rows = [
        ("pose", lambda: robot.pose(q), mj_pose_forward, mj_pose_minimal, "mj_kinematics"),
        ("jacobian", lambda: robot.jacobian(q), mj_jacobian_forward, mj_jacobian_minimal, "kinematics+comPos+jacSite"),
        ("gravity", lambda: robot.gravity(q), mj_bias_forward(np.zeros(3)), mj_bias_minimal(np.zeros(3)), "..+mj_rne"),
        ("mass_matrix", lambda: robot.mass_matrix(q), mj_mass_forward, mj_mass_minimal, "..+mj_crb+mj_fullM"),
        ("bias", lambda: robot.bias(q, qd), mj_bias_forward(qd), mj_bias_minimal(qd), "..+comVel+mj_rne"),
    ]

    measured = []
    for name, ours, forward, minimal, pipeline in rows:
        puma, mj_forward, mj_minimal = (timings_us(f, args.number, args.repeat) for f in (ours, forward, minimal))
        measured.append({"quantity": name, "pipeline": pipeline, "puma_us": puma, "forward_us": mj_forward,
                         "minimal_us": mj_minimal})  # fmt: skip
    return {"args": asdict(args), "mujoco": mujoco.__version__, "rows": measured}


def render(records: dict[str, Any]) -> tuple[str, str]:
    """(headline, body) of the page: each quantity's least disturbed timing beside MuJoCo's, and their ratio."""
    args = records["args"]
    lines = [
        f"Per call, minimum of {args['repeat']} timings of {args['number']} calls; MuJoCo {records['mujoco']}'s "
        "Python bindings in the same run: `mj_forward` plus reading the result (the anchor: Puma's time is "
        "given as a ratio to it; below 1x Puma is the faster), and the cheapest pipeline that still yields it.",
        "",
        "| quantity | Puma (us) | MuJoCo mj_forward + read (us) | Puma / mj_forward + read | "
        "MuJoCo minimal pipeline (us) |",
        "|---|---|---|---|---|",
    ]
    measured = {}
    for row in records["rows"]:
        name, pipeline = row["quantity"], row["pipeline"]
        t_ours, t_forward, t_minimal = (min(row[k]) for k in ("puma_us", "forward_us", "minimal_us"))
        measured[name] = (t_ours, t_forward)
        lines.append(
            f"| {name} | {t_ours:.2f} | {t_forward:.2f} | {t_ours / t_forward:.2f}x | {t_minimal:.2f} ({pipeline}) |"
        )
    (gravity, gravity_mj), (mass, mass_mj) = measured["gravity"], measured["mass_matrix"]
    headline = (
        f"gravity {gravity:.1f} us per call, {gravity / gravity_mj:.2f}x MuJoCo's mj_forward + read "
        f"({gravity_mj:.1f} us); mass matrix {mass:.1f} us, {mass / mass_mj:.2f}x MuJoCo's ({mass_mj:.1f} us)"
    )
    return headline, "\n".join(lines)


def main() -> None:
    args = parse(Args, description=__doc__)
    page = pages.write_page("robot", "Analytic model", measure(args), "benchmarks.bench_robot:render", args.out or None)
    print(page.read_text())


if __name__ == "__main__":
    main()
