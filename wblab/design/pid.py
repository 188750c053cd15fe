"""Lab 7 §7.1: the integrator gain of a PD loop chosen on the root locus of the Evans form
1 + k_I · b/(s(s² + b k_D s + b k_P)) = 0 (guide, after eq. 7.1 and 7.2)."""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from wblab.design.loops import LoopDesign
from wblab.design.slc import SLCDesign
from wblab.errors import WblabError

DEFAULT_ZETA_FLOOR = 0.6
# The integrator's zero at −k_I/k_P sits near the origin and adds overshoot long before the poles
# lose damping, so the damping floor alone would choose integrators with 30–40 % overshoot.
DEFAULT_MAX_OVERSHOOT = 10.0


def damping(poles: np.ndarray) -> np.ndarray:
    """ζ of each pole: −Re(p)/|p| (a pole at the origin counts as ζ = 1: it is not oscillatory)."""
    mag = np.abs(poles)
    return np.where(mag > 1e-12, -np.real(poles) / np.where(mag > 1e-12, mag, 1.0), 1.0)


@dataclass(frozen=True)
class IntegratorDesign:
    """A PD loop with its integrator gain, the criterion that chose it, and the closed loop."""

    pd: LoopDesign
    ki: float
    criterion: str
    zeta_floor: float | None

    @property
    def char_poly(self) -> list[float]:
        """s³ + b k_D s² + b k_P s + b k_I (eqs. 7.1–7.2)."""
        b = self.pd.b
        return [1.0, b * self.pd.kd, b * self.pd.kp, b * self.ki]

    @property
    def poles(self) -> np.ndarray:
        return np.roots(self.char_poly)

    @property
    def min_damping(self) -> float:
        return float(np.min(damping(self.poles)))

    def evans_loop(self):
        """L(s) = b / (s (s² + b k_D s + b k_P)), the open loop whose gain is k_I."""
        return evans_loop(self.pd)

    def closed_loop(self):
        """y/y_c = (b k_P s + b k_I) / Δ_cl(s) (eqs. 7.1–7.2), python-control."""
        import control

        b = self.pd.b
        return control.tf([b * self.pd.kp, b * self.ki], self.char_poly)


def evans_loop(pd: LoopDesign):
    """The Evans-form open loop b/(s(s² + b k_D s + b k_P)) (python-control)."""
    import control

    return control.tf([pd.b], [1.0, pd.b * pd.kd, pd.b * pd.kp, 0.0])


def _min_zeta_at(pd: LoopDesign, ki: float) -> float:
    b = pd.b
    return float(np.min(damping(np.roots([1.0, b * pd.kd, b * pd.kp, b * ki]))))


def largest_ki_with_damping(pd: LoopDesign, zeta_floor: float) -> float:
    """The largest k_I for which every closed-loop pole keeps ζ ≥ ``zeta_floor``.

    The locus is swept with python-control's ``root_locus_map`` over a log-spaced gain grid; the
    first grid gain below the floor brackets the crossing, which bisection on Δ_cl refines.
    """
    import control

    if not 0 < zeta_floor < 1:
        raise WblabError(f"--zeta-floor: expected a damping ratio in (0, 1), got {zeta_floor:g}")
    if pd.zeta <= zeta_floor:
        raise WblabError(
            f"unreachable spec: the {pd.loop} PD loop has ζ = {pd.zeta:.3f} before any integrator, "
            f"so no k_I > 0 keeps ζ ≥ {zeta_floor:g}; lower --zeta-floor or raise the PD damping"
        )
    # b k_P · ω_n sets the scale of k_I (k_I has units of k_P per second).
    scale = pd.kp * pd.wn
    gains = np.logspace(-6, 3, 400) * scale
    locus = control.root_locus_map(evans_loop(pd), gains)
    zetas = np.min(damping(locus.loci), axis=1)
    below = np.nonzero(zetas < zeta_floor)[0]
    if len(below) == 0:
        raise WblabError(f"{pd.loop}: the damping never falls to {zeta_floor:g} on the locus")
    hi = float(gains[below[0]])
    lo = float(gains[below[0] - 1]) if below[0] > 0 else 0.0
    for _ in range(100):
        mid = 0.5 * (lo + hi)
        if _min_zeta_at(pd, mid) >= zeta_floor:
            lo = mid
        else:
            hi = mid
    return lo


def step_overshoot(pd: LoopDesign, ki: float) -> float:
    """Percent overshoot of the closed loop's step (eq. 7.1), by python-control's ``step_info``."""
    import control

    return float(control.step_info(IntegratorDesign(pd, ki, "", None).closed_loop())["Overshoot"])


def largest_ki_with_overshoot(pd: LoopDesign, max_overshoot: float, ki_hi: float) -> float:
    """The largest k_I in [0, ki_hi] whose closed-loop step overshoots by at most ``max_overshoot`` %."""
    if not max_overshoot > 0:
        raise WblabError(f"--max-overshoot: expected a positive percentage, got {max_overshoot:g}")
    base = step_overshoot(pd, 0.0)
    if base > max_overshoot:
        raise WblabError(
            f"unreachable spec: the {pd.loop} PD loop alone overshoots {base:.1f} % > "
            f"--max-overshoot {max_overshoot:g} %"
        )
    if step_overshoot(pd, ki_hi) <= max_overshoot:
        return ki_hi
    lo, hi = 0.0, ki_hi
    for _ in range(40):
        mid = 0.5 * (lo + hi)
        if step_overshoot(pd, mid) <= max_overshoot:
            lo = mid
        else:
            hi = mid
    return lo


def choose_integrator(pd: LoopDesign, ki: float | None, zeta_floor: float = DEFAULT_ZETA_FLOOR,
                      max_overshoot: float = DEFAULT_MAX_OVERSHOOT) -> IntegratorDesign:
    """Use the given k_I, or the largest one that keeps every pole's ζ ≥ the floor and the
    closed-loop step's overshoot within ``max_overshoot`` percent."""
    if ki is not None:
        if not (math.isfinite(ki) and ki >= 0):
            flag = "--ki-theta" if pd.loop == "pitch" else "--ki-psi"
            raise WblabError(f"{flag}: expected k_I ≥ 0, got {ki!r}")
        return IntegratorDesign(pd, float(ki), "given", None)
    k_zeta = largest_ki_with_damping(pd, zeta_floor)
    k = largest_ki_with_overshoot(pd, max_overshoot, k_zeta)
    return IntegratorDesign(
        pd, k,
        f"largest k_I keeping every closed-loop pole's ζ ≥ {zeta_floor:g} and the closed-loop "
        f"step's overshoot ≤ {max_overshoot:g} %",
        zeta_floor,
    )


@dataclass(frozen=True)
class PIDDesign:
    """Lab 7: the SLC design with integrators on pitch and yaw."""

    slc: SLCDesign
    pitch: IntegratorDesign
    yaw: IntegratorDesign


def design_pid(slc: SLCDesign, ki_theta: float | None = None, ki_psi: float | None = None,
               zeta_floor: float = DEFAULT_ZETA_FLOOR,
               max_overshoot: float = DEFAULT_MAX_OVERSHOOT) -> PIDDesign:
    """Integrators for the pitch loop (on b_θ) and the yaw loop (on b_ψ times the inner DC gain)."""
    return PIDDesign(slc, choose_integrator(slc.pitch, ki_theta, zeta_floor, max_overshoot),
                     choose_integrator(slc.yaw, ki_psi, zeta_floor, max_overshoot))
