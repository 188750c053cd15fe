"""The design commands' defaults in one place, and the gains they give: what ``simulate
--controller pd|slc|pid`` flies when no gains file is given."""

from __future__ import annotations

import functools
import math

from wblab.design.gains import Gains
from wblab.params import Params

PD_DEFAULTS = {"tr": 0.8, "zeta": 0.707}  # Lab 5: tuned on the ±15°, 0.02 Hz square wave
SLC_DEFAULTS = {"a_theta": 30.0, "zeta_theta": 0.707, "a_phi": 30.0, "zeta_phi": 0.707,
                "a_psi": 50.0, "zeta_psi": 0.707, "limits": "guide"}  # Lab 6, degrees


def slc_design(p: Params, **overrides):
    """Lab 6's design at the defaults above (amplitudes given in degrees)."""
    from wblab.design.slc import design_slc

    kw = {**SLC_DEFAULTS, **overrides}
    return design_slc(p, math.radians(kw["a_theta"]), kw["zeta_theta"], math.radians(kw["a_phi"]),
                      kw["zeta_phi"], math.radians(kw["a_psi"]), kw["zeta_psi"], kw["limits"])


def gains_from_designs(slc, pitch=None, ki_theta: float = 0.0, ki_psi: float = 0.0) -> Gains:
    """Gains from an SLC design, optionally with another pitch loop (PD) and integrators."""
    pitch = pitch or slc.pitch
    return Gains(kp_theta=pitch.kp, kd_theta=pitch.kd, kp_phi=slc.roll.kp, kd_phi=slc.roll.kd,
                 kp_psi=slc.yaw.kp, kd_psi=slc.yaw.kd, ki_theta=ki_theta, ki_psi=ki_psi,
                 phi_max=slc.phi_max)


@functools.lru_cache(maxsize=32)
def default_gains(kind: str, p: Params) -> Gains:
    """The gains ``design pd|slc|pid`` would write with no flags (cached per parameter set:
    the PID's root-locus search takes a fraction of a second and Params is immutable)."""
    slc = slc_design(p)
    if kind == "pd":
        from wblab.design.loops import pd_from_wn, wn_for_rise_time

        wn = wn_for_rise_time(PD_DEFAULTS["tr"], PD_DEFAULTS["zeta"])
        return gains_from_designs(slc, pd_from_wn("pitch", p.b_theta, wn, PD_DEFAULTS["zeta"]))
    if kind == "slc":
        return gains_from_designs(slc)
    from wblab.design.pid import design_pid

    pid = design_pid(slc)
    return gains_from_designs(slc, ki_theta=pid.pitch.ki, ki_psi=pid.yaw.ki)
