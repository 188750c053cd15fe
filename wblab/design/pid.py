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


def is_stable(poles) -> bool:
    """Every pole in the open left half-plane: the one stability rule of the design path (the
    integrator's design model and the linear cascade ``--verify`` flies)."""
    return bool(np.max(np.real(poles)) < 0)


@dataclass(frozen=True)
class IntegratorDesign:
    """A PD loop with its integrator gain, the criterion that chose it, and the closed loop."""

    pd: LoopDesign
    ki: float
    criterion: str
    zeta_floor: float | None

    @property
    def step(self):
        """Exact step metrics of eq. 7.1's closed loop (:mod:`wblab.design.pid_step`), or None
        when the loop is unstable or has no integrator."""
        return _step(self.pd, self.ki)

    def predictions(self) -> dict[str, float | None]:
        """Rise time, overshoot and settling time of eq. 7.1's step, named as
        :meth:`LoopDesign.predictions` names them (the PD loop's when k_I = 0)."""
        st = self.step
        if st is None:
            return self.pd.predictions() if self.ki == 0 else {
                "rise_time": None, "overshoot_pct": None, "settling_time": None}
        return {"rise_time": st.rise_time, "overshoot_pct": st.overshoot_pct,
                "settling_time": st.settling_time}

    @property
    def char_poly(self) -> list[float]:
        """s³ + b k_D s² + b k_P s + b k_I (eqs. 7.1–7.2)."""
        b = self.pd.b
        return [1.0, b * self.pd.kd, b * self.pd.kp, b * self.ki]

    @property
    def poles(self) -> np.ndarray:
        return np.roots(self.char_poly)

    @property
    def stable(self) -> bool:
        """Every closed-loop pole in the open left half-plane. At k_I = 0 the pole at the origin
        is the integrator's, which is not there (its zero cancels it in eq. 7.1): the PD loop's
        poles decide."""
        return is_stable(self.pd.poles if self.ki == 0 else self.poles)

    @property
    def crossing(self) -> tuple[float, float] | None:
        """(k_I, ω) where the locus crosses the jω axis (:func:`imaginary_axis_crossing`)."""
        return imaginary_axis_crossing(self.pd)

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


def imaginary_axis_crossing(pd: LoopDesign) -> tuple[float, float] | None:
    """(k_I, ω): the gain at which a branch of the root locus of 1 + k_I·N(s)/D(s) = 0 (guide
    §7.1, N = b, D = s(s² + b k_D s + b k_P)) crosses the imaginary axis, and where (rad/s); None
    if no branch crosses at a positive gain. Past it the loop is unstable.

    s = jω is a closed-loop pole at k when D(jω) + k N(jω) = 0, i.e. k = −D(jω)/N(jω) is real and
    positive: ω is a positive real root of Im(D(jω)·conj N(jω)), a polynomial in ω. This works
    from the locus's own condition, not from Routh–Hurwitz's closed form for the cubic
    (k = b k_D k_P, ω = √(b k_P)), which the tests use to check it."""
    num = np.poly1d([pd.b])
    den = np.poly1d([1.0, pd.b * pd.kd, pd.b * pd.kp, 0.0])

    def at_jw(poly: np.poly1d) -> tuple[np.poly1d, np.poly1d]:
        # poly(jω) = Σ c_n j^n ω^n, split into real and imaginary polynomials in ω
        re, im = np.zeros(poly.order + 1), np.zeros(poly.order + 1)
        for n, c in enumerate(poly.coeffs[::-1]):
            (re if n % 2 == 0 else im)[n] = c * (-1) ** (n // 2)
        return np.poly1d(re[::-1]), np.poly1d(im[::-1])

    dr, di = at_jw(den)
    nr, ni = at_jw(num)
    best = None
    for w in np.roots((di * nr - dr * ni).coeffs):
        if abs(w.imag) > 1e-9 * max(1.0, abs(w)) or w.real <= 1e-12:
            continue
        w = float(w.real)
        k = -complex(dr(w) + 1j * di(w)) / complex(nr(w) + 1j * ni(w))
        if abs(k.imag) <= 1e-9 * abs(k) and k.real > 0 and (best is None or k.real < best[0]):
            best = (float(k.real), w)
    return best


def closed_loop_poles(pd: LoopDesign, gains) -> np.ndarray:
    """The poles of Δ_cl(s) = s³ + b k_D s² + b k_P s + b k_I at each k_I of ``gains`` (one row per
    gain): the eigenvalues of the companion matrices ``np.roots`` builds, all in one LAPACK call,
    so the sweep costs one call instead of hundreds and the poles are np.roots' to the bit."""
    gains = np.asarray(gains, dtype=float)
    b = pd.b
    a = np.zeros((gains.size, 3, 3))
    a[:, 1, 0] = a[:, 2, 1] = 1.0
    a[:, 0, 0], a[:, 0, 1], a[:, 0, 2] = -(b * pd.kd), -(b * pd.kp), -(b * gains)
    return np.linalg.eigvals(a)


def _min_zetas(pd: LoopDesign, gains) -> np.ndarray:
    return np.min(damping(closed_loop_poles(pd, gains)), axis=1)


def _min_zeta_at(pd: LoopDesign, ki: float) -> float:
    return float(_min_zetas(pd, [ki])[0])


def largest_ki_with_damping(pd: LoopDesign, zeta_floor: float) -> float:
    """The largest k_I for which every closed-loop pole keeps ζ ≥ ``zeta_floor``.

    The locus is swept over a log-spaced gain grid (the roots of Δ_cl at each gain, as
    python-control's ``root_locus_map`` gives them: the tests compare the two); the first grid
    gain below the floor brackets the crossing, which bisection on Δ_cl refines.
    """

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
    zetas = _min_zetas(pd, gains)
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


def _step(pd: LoopDesign, ki: float):
    from wblab.design.pid_step import pid_step

    if not ki > 0:
        return None
    try:
        return pid_step(pd.b, pd.kp, pd.kd, ki)
    except ValueError:  # unstable
        return None


def step_overshoot(pd: LoopDesign, ki: float) -> float:
    """Percent overshoot of the closed loop's step (eq. 7.1), exact (:mod:`wblab.design.pid_step`;
    for k_I = 0 the PD loop's second-order closed form). Infinite for an unstable loop."""
    if ki == 0:
        return float(pd.predictions()["overshoot_pct"])
    st = _step(pd, ki)
    return math.inf if st is None else st.overshoot_pct


def step_settling(pd: LoopDesign, ki: float) -> float:
    """2 % settling time (s) of the closed loop's step, exact; infinite if unstable or unsettled."""
    if ki == 0:
        ts = pd.predictions()["settling_time"]
        return math.inf if ts is None else float(ts)
    st = _step(pd, ki)
    return math.inf if st is None or st.settling_time is None else st.settling_time


def largest_ki_with_overshoot(pd: LoopDesign, max_overshoot: float, ki_hi: float) -> float:
    """The largest k_I in [0, ki_hi] whose closed-loop step overshoots by at most ``max_overshoot`` %.

    The overshoot grows with k_I here (the integrator's zero moves away from the origin and its
    pole's residue grows); bisection on the exact overshoot finds the bound to 1e-12 relative.
    """
    if not (math.isfinite(max_overshoot) and max_overshoot > 0):
        raise WblabError(f"--max-overshoot: expected a positive percentage, got {max_overshoot:g}")
    base = step_overshoot(pd, 0.0)
    if base > max_overshoot:
        raise WblabError(
            f"unreachable spec: the {pd.loop} PD loop alone overshoots {base:.1f} % > "
            f"--max-overshoot {max_overshoot:g} %"
        )
    if step_overshoot(pd, ki_hi) <= max_overshoot:
        return ki_hi
    return _last_good(lambda k: step_overshoot(pd, k) <= max_overshoot, 0.0, ki_hi)


def _last_good(good, lo: float, hi: float) -> float:
    """Bisection between a gain that meets a bound (``lo``) and one that does not (``hi``), to
    1e-12 relative: the meeting one."""
    while hi - lo > 1e-12 * hi:
        mid = 0.5 * (lo + hi)
        if good(mid):
            lo = mid
        else:
            hi = mid
    return lo


def largest_ki_settling(pd: LoopDesign, max_settling: float, ki_hi: float) -> float:
    """The largest k_I in (0, ki_hi] whose closed-loop step settles (2 %) within ``max_settling``.

    Settling is not monotonic in k_I (a tiny k_I leaves a slow tail too small to leave the 2 %
    band; a larger one makes the tail visible; a larger one still makes it fast), so the largest
    feasible gain is found on a geometric grid and then refined by bisection to the first
    infeasible grid gain above it.
    """
    if not (math.isfinite(max_settling) and max_settling > 0):
        raise WblabError(f"--max-settling: expected a positive number of seconds, got {max_settling:g}")
    grid = ki_hi * np.geomspace(1e-6, 1.0, 61)
    ok = [step_settling(pd, k) <= max_settling for k in grid]
    if not any(ok):
        base = step_settling(pd, 0.0)
        raise WblabError(
            f"unreachable spec: no k_I up to {ki_hi:.4g} lets the {pd.loop} loop settle within "
            f"--max-settling {max_settling:g} s (the PD loop alone settles in {base:.3g} s)")
    i = max(j for j, good in enumerate(ok) if good)
    if i == len(grid) - 1:
        return float(grid[-1])
    return _last_good(lambda k: step_settling(pd, k) <= max_settling, float(grid[i]), float(grid[i + 1]))


def choose_integrator(pd: LoopDesign, ki: float | None, zeta_floor: float = DEFAULT_ZETA_FLOOR,
                      max_overshoot: float = DEFAULT_MAX_OVERSHOOT,
                      max_settling: float | None = None) -> IntegratorDesign:
    """Use the given k_I, or the largest one that keeps every pole's ζ ≥ the floor, the
    closed-loop step's overshoot within ``max_overshoot`` percent and, if given, its 2 % settling
    time within ``max_settling`` seconds (guide §7.1: the root locus of eq. 7.2's Evans form)."""
    if ki is not None:
        if not (math.isfinite(ki) and ki >= 0):
            flag = "--ki-theta" if pd.loop == "pitch" else "--ki-psi"
            raise WblabError(f"{flag}: expected k_I ≥ 0, got {ki!r}")
        return IntegratorDesign(pd, float(ki), "given", None)
    k = largest_ki_with_overshoot(pd, max_overshoot, largest_ki_with_damping(pd, zeta_floor))
    criterion = (f"largest k_I keeping every closed-loop pole's ζ ≥ {zeta_floor:g} and the "
                 f"closed-loop step's overshoot ≤ {max_overshoot:g} %")
    if max_settling is not None:
        k = largest_ki_settling(pd, max_settling, k)
        criterion += f" and its 2 % settling time ≤ {max_settling:g} s"
    return IntegratorDesign(pd, k, criterion, zeta_floor)


@dataclass(frozen=True)
class PIDDesign:
    """Lab 7: the SLC design with integrators on pitch and yaw."""

    slc: SLCDesign
    pitch: IntegratorDesign
    yaw: IntegratorDesign


def design_pid(slc: SLCDesign, ki_theta: float | None = None, ki_psi: float | None = None,
               zeta_floor: float = DEFAULT_ZETA_FLOOR,
               max_overshoot: float = DEFAULT_MAX_OVERSHOOT,
               max_settling: float | None = None) -> PIDDesign:
    """Integrators for the pitch loop (on b_θ) and the yaw loop (on b_ψ times the inner DC gain)."""
    return PIDDesign(slc, choose_integrator(slc.pitch, ki_theta, zeta_floor, max_overshoot, max_settling),
                     choose_integrator(slc.yaw, ki_psi, zeta_floor, max_overshoot, max_settling))
