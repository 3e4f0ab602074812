"""The adaptive page, computed from its records alone.

``render(records)`` gives the page's headline and body: at every friction scale but 0, each joint's
viscous and Coulomb friction of the plant, ``osc_adaptive``'s estimate at the end of the lap and the
time it converged; then ``osc``'s and ``osc_adaptive``'s RMS tracking error after the start transient.
"""

from __future__ import annotations

from typing import Any

from benchmarks import pages

ENV_ID = "PumaCircle-v0"
TOLERANCE = 0.05  # an estimate has converged once it stays within 5 % of the plant's value
JOINTS = ("shoulder", "elbow", "wrist")


def render(records: dict[str, Any]) -> tuple[str, str]:
    """(headline, body) of the page: the estimates' convergence at every scale, and the two policies' errors."""
    args, scales = records["args"], records["scales"]
    lines = [
        f"{ENV_ID}, {args['laps']:g} lap(s), the default episode (one deterministic episode per policy and scale: "
        f"no figure below is a mean over episodes); `osc_adaptive` (forgetting {records['forgetting']}) "
        "starts from no estimate and is never told the friction. Converged: the first time after which the estimate "
        f"stays within {100 * TOLERANCE:.0f} % of the plant's value (the documented friction times the scale).",
        "",
        "| friction scale | joint | viscous: plant / at the end (N m s/rad) | converged at (s) | "
        "Coulomb: plant / at the end (N m) | converged at (s) |",
        "|---|---|---|---|---|---|",
    ]
    for row in scales:
        if row["scale"] == 0.0:
            continue  # nothing to converge to: the estimate's end values are in the figure
        for joint, terms in zip(JOINTS, row["joints"]):
            cells = [
                f"{terms[kind]['plant']:.3f} / {terms[kind]['end']:.3f} | {pages.figure(terms[kind]['converged']):.2f}"
                for kind in ("viscous", "coulomb")
            ]
            lines.append(f"| {row['scale']:g} | {joint} | {' | '.join(cells)} |")
    lines += [
        "",
        f"RMS tool position error after the first {records['start_transient']:g} s (mm):",
        "",
        "| friction scale | osc | osc_adaptive |",
        "|---|---|---|",
        *(f"| {r['scale']:g} | {r['osc_rms_mm']:.3f} | {r['adaptive_rms_mm']:.3f} |" for r in scales),
        "",
        "![the estimates against the plant's friction](adaptive_convergence.png)",
    ]
    if records.get("shapes"):  # older records have no friction-shape section
        lines += [
            "",
            "### A friction outside the estimator's model",
            "",
            "The envs' `friction_shape` adds a velocity-squared and a cubic joint friction, which no viscous + "
            "Coulomb fit can represent. Per plant: the RMS error after the start, and over the lap's second half "
            "(the estimate settled) the RMS of the plant's joint friction torque and of what osc_adaptive's "
            "estimate leaves of it unexplained (its fit residual), per joint (shoulder, elbow, wrist), N m.",
            "",
            "| plant | osc (mm) | osc_adaptive (mm) | plant friction RMS (N m) | unexplained by the estimate (N m) |",
            "|---|---|---|---|---|",
            *(
                f"| {r['plant']} | {r['osc_rms_mm']:.3f} | {r['adaptive_rms_mm']:.3f} | "
                f"{' / '.join(f'{v:.3f}' for v in r['plant_rms'])} | "
                f"{' / '.join(f'{v:.3f}' for v in r['unexplained_rms'])} |"
                for r in records["shapes"]
            ),
        ]
    one = next((row for row in scales if row["scale"] == 1.0), None)
    if one is None:
        headline = "osc_adaptive's friction estimates against the plant's"
    else:
        converged = max(pages.figure(terms[kind]["converged"]) for terms in one["joints"] for kind in terms)
        headline = (
            f"with the documented friction osc_adaptive tracks PumaCircle-v0's default lap (one episode) at "
            f"{one['adaptive_rms_mm']:.3f} mm after the start (osc {one['osc_rms_mm']:.3f} mm), its estimates within "
            f"{100 * TOLERANCE:.0f} % of the plant's by {converged:.2f} s"
        )
    return headline, "\n".join(lines)
