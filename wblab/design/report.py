"""The design commands' results as one flat JSON-ready dict (the keys scripts rely on), built from
the design objects so that the CLI tables, ``--json`` and the gains file say the same numbers."""

from __future__ import annotations

import math

from wblab.design.loops import LoopDesign

SUFFIX = {"pitch": "theta", "roll": "phi", "yaw": "psi"}


def loop_entries(loop: LoopDesign) -> dict:
    """kp_*, kd_*, wn_*, zeta_*, tr_* (exact 10–90 %), os_* (%), poles_* for one loop."""
    s = SUFFIX[loop.loop]
    pred = loop.predictions()
    return {
        f"kp_{s}": loop.kp, f"kd_{s}": loop.kd, f"wn_{s}": loop.wn, f"zeta_{s}": loop.zeta,
        f"b_{s}": loop.b, f"tr_{s}": pred["rise_time"], f"overshoot_{s}": pred["overshoot_pct"],
        f"char_poly_{s}": loop.char_poly, f"pd_poles_{s}": pole_pairs(loop.poles),
    }


def pole_pairs(poles) -> list[list[float]]:
    """Poles as [re, im] pairs, sorted by imaginary part then real part, for stable JSON."""
    return [[float(p.real), float(p.imag)] for p in sorted(poles, key=lambda z: (z.imag, z.real))]


def slc_entries(slc) -> dict:
    out = {}
    for loop in (slc.pitch, slc.roll, slc.yaw):
        out.update(loop_entries(loop))
    out.update({
        "separation": slc.separation, "inner_dc_gain": slc.inner_dc_gain, "limits": slc.limits,
        "F_tilde_max": slc.force_limit, "tau_max": slc.torque_limit,
        "phi_max_deg": math.degrees(slc.phi_max), "warnings": slc.warnings(),
    })
    return out


def pid_entries(pid) -> dict:
    out = slc_entries(pid.slc)
    for name, integ in (("theta", pid.pitch), ("psi", pid.yaw)):
        out[f"ki_{name}"] = integ.ki
        out[f"poles_{name}"] = pole_pairs(integ.poles)
        out[f"min_zeta_{name}"] = integ.min_damping
        out[f"criterion_{name}"] = integ.criterion
        out[f"stable_{name}"] = integ.stable
        # where a branch crosses the jω axis: the largest k_I eq. 7.1 (7.2) keeps stable, the
        # design model's limit (the controller flown, with its dirty derivative, has its own)
        cross = integ.crossing
        out[f"ki_crossing_{name}"] = cross[0] if cross else None
        st = integ.step  # eq. 7.1's (7.2's) step, exact; None when unstable or without an integrator
        out[f"overshoot_pid_{name}"] = st.overshoot_pct if st else None
        out[f"settling_pid_{name}"] = st.settling_time if st else None
        out[f"tr_pid_{name}"] = st.rise_time if st else None
        out[f"slow_pole_{name}"] = st.slow_pole if st else None
    return out
