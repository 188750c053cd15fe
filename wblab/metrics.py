"""Step-response metrics: the one implementation that ``wblab design`` (predictions on linear
models), ``wblab simulate`` (each step / square-wave edge it sees) and the grader ("rise time ≤
1.0 s") all use, so that a student's design, their simulation and their grade agree.

A response y(t), sampled at times t, answers a step at ``t_step`` from ``y0`` to the *commanded*
value ``r``; the step is Δ = r − y0 (negative steps and non-zero starts are ordinary). All times
reported are relative to ``t_step``. Levels are measured as progress p = (y − y0)/Δ, so p goes
from 0 to 1 whatever the step's sign or offset, and every metric is invariant under
y → a + s·y (s ≠ 0) with y0 and r transformed alike.

Metrics (see :class:`StepMetrics`)
----------------------------------
rise time
    time from the first crossing of p = 0.1 to the first crossing of p = 0.9, each crossing
    linearly interpolated between the two samples around it (a level already passed at the
    first sample of the window is "crossed" at that sample). Not reached → ``None``,
    ``reached_90 = False`` and a note. The two crossings themselves are ``rise_start`` and
    ``rise_end`` (a plot that marks them draws what was measured).
settling time
    the last time |y − r| > ``settle_band``·|Δ| (interpolated onto the band edge), relative to
    the step time; 0 if the response is inside the band from the first sample. Outside the band
    at the last sample → ``None``, ``settled = False`` and a note. Only the window is judged: a
    response that enters the band at its last sample is reported settled there.
percent overshoot
    100·max(0, (peak − r)/Δ): past the commanded value, in the step's direction.
peak, peak time
    the sample furthest in the step's direction (max of p) and its time. No interpolation.
damping ratio ζ
    from the overshoot, ζ = −ln M_p/√(π² + ln² M_p) with M_p = overshoot/100, the inverse of a
    standard second-order system's M_p = exp(−ζπ/√(1−ζ²)). Representation: with no overshoot
    ζ is reported as **1.0 with** ``zeta_bound = True`` meaning "ζ ≥ 1" (a check "ζ ≥ 0.7"
    passes as it should; a check "ζ ≤ 0.9" must look at the flag); with overshoot ≥ 100 % no
    stable second-order system fits and ζ is ``None`` with a note.
steady-state error
    over the hold at the end of the window (``ss_window`` seconds, default the last 10 % of the
    window; at least the last sample): ``steady_state_error`` = mean(r − y),
    ``ss_error_max`` = max |r − y|, and ``final_value`` = mean(y) = r − steady_state_error.
    Raw samples are used (the mean is already a smoother; the max should show the noise).

``y0`` defaults to the response's own value at the step time (interpolated), which is what a
square-wave edge starts from when the previous half-period had not quite settled.

Where wblab differs from python-control's ``step_info``
-------------------------------------------------------
``control.step_info(y, T)`` measures everything against the *final value* y_final (the last
sample unless ``final_output`` is given) and from zero: rise between 0.1·y_final and 0.9·y_final
(``RiseTimeLimits``), settling in a band of 2 % of |y_final| around y_final
(``SettlingTimeThreshold``), overshoot 100·(max − y_final)/y_final. wblab instead:

1. measures against the **commanded value r** from **y0** (a spec "overshoot ≤ 10 %" means past
   what was asked for): rise levels y0 + 0.1Δ and y0 + 0.9Δ, band 2 %·|Δ| around r, overshoot
   past r. A type-0 loop that settles at 0.9·r shows no overshoot and no settling in wblab (it
   never gets within 2 % of r) but may show both in ``step_info``; its shortfall is reported as
   ``steady_state_error`` instead;
2. **interpolates** crossings linearly; ``step_info`` reports sample times (the first sample at
   or past each rise level; the first sample after the last excursion). The two differ by less
   than one sample period;
3. counts a sample as outside the band when strictly outside (``step_info``: ≥ threshold);
4. takes the **peak** in the step's direction (the minimum for a negative step);
   ``step_info`` takes max |y|, which for a negative step from a positive start is the start;
5. reports times **relative to the step time**; ``step_info`` reports T-values (the same when T
   starts at the step, as from ``control.step_response``);
6. never raises and never returns NaN: a level never reached or a band never entered is
   ``None`` with a note (``step_info`` gives NaN, or raises IndexError on a level never reached
   with ``final_output`` given); it adds ζ and the steady-state error, and omits undershoot and
   SettlingMin/Max.

The two agree (to within a sample period) when y0 = 0, the step is taken from T[0] and
y_final = r: a type-1 loop (integrator) or any well-tuned loop, with the window long enough that
the last sample has settled. The tests check exactly that on sampled second-order responses.

Noise
-----
Crossings use the *first* crossing, so noise of σ moves each earlier by up to a few σ/slope; the
two shifts partly cancel, and the rise time comes out slightly short where the response is
slower near 90 % than near 10 %. The peak is a sample maximum, so noise biases the overshoot up
by roughly 2–4 σ (in % of the step) and ζ down; a response with no real overshoot then shows a
small one and ζ ≈ 0.8 (for σ = 0.5 % of the step) instead of "≥ 1". Settling uses the *last*
excursion, so one noise spike outside the band postpones it: keep σ well below the band
(σ ≲ band/4), or smooth. The default ``y0`` is one sample and carries its noise.
``smooth=n`` applies a centred n-sample moving average inside the window (never mixing in
samples from before the step; centred, so crossings are not delayed) to the rise, peak and
settling computations; it trims a true overshoot by about (n·Ts·ω_d)²/24 of itself (ω_d the
oscillation frequency).
"""

from __future__ import annotations

import math
from dataclasses import asdict, dataclass, replace
from typing import Callable, Iterable, Sequence

import numpy as np

from wblab.errors import WblabError

RISE_LIMITS = (0.1, 0.9)


@dataclass(frozen=True)
class StepMetrics:
    """Metrics of one step response. Times in s relative to ``step_time``; values in y's units.

    ``None`` means "not defined or not reached"; ``notes`` says why. ``zeta`` is 1.0 with
    ``zeta_bound = True`` when there is no overshoot ("ζ ≥ 1").
    """

    step_time: float
    window_end: float | None
    y0: float
    r: float
    step: float
    rise_time: float | None
    reached_90: bool
    settling_time: float | None
    settled: bool
    overshoot_pct: float | None
    zeta: float | None
    zeta_bound: bool
    peak: float | None
    peak_time: float | None
    steady_state_error: float | None
    ss_error_max: float | None
    final_value: float | None
    settle_band: float
    hold: float | None
    n_samples: int
    notes: tuple[str, ...] = ()
    rise_start: float | None = None  # the 10 % crossing (relative to step_time), if reached
    rise_end: float | None = None  # the 90 % crossing, if reached

    def to_dict(self) -> dict:
        """The fields as a JSON-safe dict (``None`` for not reached, ``notes`` as a list)."""
        d = asdict(self)
        d["notes"] = list(self.notes)
        return {k: (_finite_or_none(v) if isinstance(v, float) else v) for k, v in d.items()}


def _finite_or_none(v) -> float | None:
    if v is None:
        return None
    v = float(v)
    return v if math.isfinite(v) else None


def zeta_from_overshoot(overshoot_pct: float) -> float | None:
    """Damping ratio of the standard second-order system with this percent overshoot.

    Parameters
    ----------
    overshoot_pct : float
        Percent overshoot, 100·M_p.

    Returns
    -------
    float or None
        ζ = −ln M_p/√(π² + ln² M_p) for 0 < M_p < 1; 1.0 for no overshoot (read it as "ζ ≥ 1");
        ``None`` for M_p ≥ 1 or a non-finite input (no stable second-order system fits).
    """
    if not math.isfinite(overshoot_pct) or overshoot_pct >= 100.0:
        return None
    if overshoot_pct <= 0.0:
        return 1.0
    ln_mp = math.log(overshoot_pct / 100.0)
    return -ln_mp / math.sqrt(math.pi**2 + ln_mp**2)


def _smooth(y: np.ndarray, n: int) -> np.ndarray:
    """Centred moving average over n samples, the window shrinking symmetrically at the ends so
    that every output stays centred on its own sample (no lag, no padding values)."""
    h = max(int(n), 1) // 2
    if h == 0 or y.size < 3:
        return y
    k = np.arange(y.size)
    hk = np.minimum(h, np.minimum(k, y.size - 1 - k))
    c = np.concatenate(([0.0], np.cumsum(y)))
    return (c[k + hk + 1] - c[k - hk]) / (2 * hk + 1)


def _first_crossing(t: np.ndarray, p: np.ndarray, level: float) -> float | None:
    """Interpolated time at which p first reaches ``level`` (from below), or None."""
    idx = np.flatnonzero(p >= level)
    if idx.size == 0:
        return None
    k = int(idx[0])
    if k == 0:
        return float(t[0])
    frac = (level - p[k - 1]) / (p[k] - p[k - 1])  # p[k] ≥ level > p[k−1]: no division by 0
    if not math.isfinite(frac):
        return float(t[k])
    return float(t[k - 1] + frac * (t[k] - t[k - 1]))


def _as_1d(v, what: str) -> np.ndarray:
    try:
        a = np.asarray(v, dtype=float)
    except (TypeError, ValueError):
        raise WblabError(f"step metrics: {what} must be an array of numbers") from None
    if a.ndim != 1:
        raise WblabError(f"step metrics: {what} must be one-dimensional, got shape {a.shape}")
    return a


def _scalar(v, what: str) -> float:
    try:
        x = float(v)
    except (TypeError, ValueError):
        raise WblabError(f"step metrics: {what} must be a number, got {v!r}") from None
    if not math.isfinite(x):
        raise WblabError(f"step metrics: {what} must be finite, got {x}")
    return x


def step_metrics(
    t,
    y,
    r: float,
    *,
    y0: float | None = None,
    t_step: float | None = None,
    t_end: float | None = None,
    settle_band: float = 0.02,
    ss_window: float | None = None,
    smooth: int = 1,
) -> StepMetrics:
    """Rise time, settling time, overshoot, ζ, peak and steady-state error of one step response.

    Parameters
    ----------
    t, y : array_like
        Sample times (s, non-decreasing) and the response, same length. Non-finite samples are
        dropped (with a note).
    r : float
        The commanded value the step goes to.
    y0 : float, optional
        The value the step starts from; default the response's value at ``t_step``
        (interpolated).
    t_step : float, optional
        Time of the step; default ``t[0]``. The window starts at the first sample at or after it.
    t_end : float, optional
        End of the window (inclusive); default the last sample.
    settle_band : float, optional
        Half-width of the settling band as a fraction of |r − y0| (default 0.02, the 2 % band).
    ss_window : float, optional
        Length (s) of the hold at the end of the window over which the steady-state error is
        taken; default 10 % of the window. At least the last sample is always used.
    smooth : int, optional
        Centred moving-average length in samples for the rise, peak and settling computations
        (default 1: none). See the module docstring on noise.

    Returns
    -------
    StepMetrics
        Never NaN: anything undefined or not reached is ``None`` with a note in ``notes``.

    Raises
    ------
    WblabError
        Only for unusable arguments (mismatched or non-1-D arrays, decreasing times, a
        non-finite ``r``, ``y0``, ``t_step``, ``t_end`` or ``ss_window``, a non-positive
        ``settle_band``); never because of what the response does.
    """
    t = _as_1d(t, "t")
    y = _as_1d(y, "y")
    if t.shape != y.shape:
        raise WblabError(f"step metrics: t and y differ in length ({t.size} vs {y.size})")
    r = _scalar(r, "the commanded value r")
    settle_band = _scalar(settle_band, "settle_band")
    if settle_band <= 0:
        raise WblabError(f"step metrics: settle_band must be positive, got {settle_band:g}")
    notes: list[str] = []

    ok = np.isfinite(t) & np.isfinite(y)
    if not ok.all():
        notes.append(f"dropped {int((~ok).sum())} non-finite sample(s)")
        t, y = t[ok], y[ok]
    if t.size > 1 and np.any(np.diff(t) < 0):
        raise WblabError("step metrics: sample times must be non-decreasing")

    if t_step is None:
        t_step = float(t[0]) if t.size else 0.0
    else:
        t_step = _scalar(t_step, "t_step")
    if t_end is None:
        t_end = float(t[-1]) if t.size else t_step
    else:
        t_end = _scalar(t_end, "t_end")
    if y0 is None:
        y0 = float(np.interp(t_step, t, y)) if t.size else r
        if t.size and not (t[0] <= t_step <= t[-1]):
            notes.append("step time outside the samples: y0 taken from the nearest sample")
    else:
        y0 = _scalar(y0, "y0")
    with np.errstate(all="ignore"):
        delta = r - y0
    if not t.size:
        notes.append("no samples")

    # A hair of tolerance so that a sample at k·Ts = 25.000000000000004 still belongs to an edge
    # at 25.0, and the sample at the next edge (still the previous command's response) is kept.
    tol = 1e-9 * max(1.0, abs(t_step), abs(t_end))
    inside = (t >= t_step - tol) & (t <= t_end + tol)
    tw, yw = t[inside], y[inside]
    n = int(tw.size)

    empty = dict(
        step_time=t_step, y0=y0, r=r, step=delta, settle_band=settle_band, n_samples=n,
        rise_time=None, reached_90=False, settling_time=None, settled=False,
        overshoot_pct=None, zeta=None, zeta_bound=False, peak=None, peak_time=None,
        steady_state_error=None, ss_error_max=None, final_value=None, hold=None,
        window_end=None, rise_start=None, rise_end=None,
    )
    if n == 0:
        if t.size:
            notes.append(f"no samples in the window [{t_step:g}, {t_end:g}] s")
        return _build(empty, notes)

    out = dict(empty, window_end=float(tw[-1]))
    rel = np.maximum(tw - t_step, 0.0)
    ys = _smooth(yw, smooth) if smooth and smooth > 1 else yw

    with np.errstate(all="ignore"):
        # The hold for the steady-state error: raw samples, at least the last one.
        span = float(tw[-1] - tw[0])
        if ss_window is None:
            hold = 0.1 * span
        else:
            hold = max(_scalar(ss_window, "ss_window"), 0.0)
            if hold > span and n > 1:
                notes.append("hold longer than the window: steady-state error over all of it")
        in_hold = tw >= tw[-1] - hold - tol
        err = r - yw[in_hold]
        out.update(
            hold=hold,
            steady_state_error=float(np.mean(err)),
            ss_error_max=float(np.max(np.abs(err))),
            final_value=float(np.mean(yw[in_hold])),
        )

        no_step = delta == 0 or not math.isfinite(delta) or abs(delta) <= 1e-12 * max(
            abs(r), abs(y0))
        if no_step:
            notes.append(f"no step (r − y0 = {delta:g}): rise, settling, overshoot and ζ undefined")
            k = int(np.argmax(np.abs(ys - r)))
            out.update(peak=float(ys[k]), peak_time=float(rel[k]))
            return _build(out, notes)

        p = (ys - y0) / delta
        lo, hi = RISE_LIMITS
        t_lo = _first_crossing(rel, p, lo)
        t_hi = _first_crossing(rel, p, hi)
        out.update(rise_start=t_lo, rise_end=t_hi)
        if t_hi is not None and t_lo is not None:
            out.update(rise_time=max(t_hi - t_lo, 0.0), reached_90=True)
        else:
            reached = np.max(p)
            notes.append(
                f"rise time not reached: the response got to {100 * reached:.3g} % of the step "
                f"(needs {100 * hi:g} %)"
            )

        k = int(np.argmax(p))
        out.update(peak=float(ys[k]), peak_time=float(rel[k]))
        overshoot = 100.0 * max(0.0, float(p[k]) - 1.0)
        out["overshoot_pct"] = overshoot
        zeta = zeta_from_overshoot(overshoot)
        out.update(zeta=zeta, zeta_bound=overshoot == 0.0)
        if zeta is None:
            notes.append("overshoot ≥ 100 %: no stable second-order ζ fits")

        e = ys - r
        band = settle_band * abs(delta)
        outside = np.flatnonzero(np.abs(e) > band)
        if outside.size == 0:
            out.update(settling_time=float(rel[0]), settled=True)
        elif outside[-1] == n - 1:
            notes.append(
                f"not settled: still outside the {100 * settle_band:g} % band at the end of "
                f"the window (|y − r| = {abs(e[-1]) / abs(delta) * 100:.3g} % of the step)"
            )
        else:
            j = int(outside[-1])
            edge = math.copysign(band, e[j])
            # |e[j]| > band ≥ |e[j+1]|, so the band edge lies between them: no division by 0.
            frac = (e[j] - edge) / (e[j] - e[j + 1])
            ts = rel[j] + frac * (rel[j + 1] - rel[j]) if math.isfinite(frac) else rel[j + 1]
            out.update(settling_time=float(ts), settled=True)
    return _build(out, notes)


def _build(fields: dict, notes: list[str]) -> StepMetrics:
    clean = {}
    for k, v in fields.items():
        if isinstance(v, float) and not math.isfinite(v):
            # Only reachable with absurd magnitudes (overflow); keep the "never NaN" promise.
            if k in ("step_time", "y0", "r", "step", "settle_band"):
                clean[k] = v
                continue
            notes.append(f"{k}: not finite (overflow), reported as None")
            v = None
        clean[k] = v
    return StepMetrics(**clean, notes=tuple(notes))


def edge_metrics(
    t,
    y,
    ref=None,
    edges: Iterable[tuple[float, float, float]] | None = None,
    *,
    settle_band: float = 0.02,
    ss_window: float | None = None,
    smooth: int = 1,
) -> list[StepMetrics]:
    """Step metrics of every reference edge, each window ending at the next edge.

    Parameters
    ----------
    t, y : array_like
        Sample times and the response (e.g. ``traj.t`` and ``traj.angle("theta")``).
    ref : Signal, optional
        The reference; only used for its ``edges(t_end)`` when ``edges`` is not given.
    edges : iterable of (time, before, after), optional
        The jumps, as :meth:`wblab.signals.Signal.edges` gives them; ``after`` is the commanded
        value r. Default ``ref.edges(t[-1])``.
    settle_band, ss_window, smooth
        As for :func:`step_metrics`.

    Returns
    -------
    list of StepMetrics
        One per edge, in time order. Each step starts from the response's own value at the edge
        (see :func:`step_metrics`); when that is further than the settling band from ``before``
        (the previous half-period had not settled) a note says so.
    """
    t_arr = _as_1d(t, "t")
    if edges is None:
        if ref is None or not hasattr(ref, "edges"):
            raise WblabError("edge metrics: give the edges or a reference signal that has them")
        edges = ref.edges(float(t_arr[-1])) if t_arr.size else []
    edges = sorted((float(a), float(b), float(c)) for a, b, c in edges)
    results = []
    for i, (te, before, after) in enumerate(edges):
        end = edges[i + 1][0] if i + 1 < len(edges) else None
        m = step_metrics(t_arr, y, after, t_step=te, t_end=end, settle_band=settle_band,
                         ss_window=ss_window, smooth=smooth)
        step_cmd = after - before
        if step_cmd != 0 and abs(m.y0 - before) > settle_band * abs(step_cmd):
            m = _with_note(m, f"started {100 * abs(m.y0 - before) / abs(step_cmd):.3g} % of the "
                              f"commanded step away from the previous command")
        results.append(m)
    return results


def shape_of_arrived_step(m: StepMetrics) -> StepMetrics:
    """``m`` with overshoot, ζ and settling time cleared (``None``, with a note) when the response
    never reached 90 % of the step. They describe a step that arrived: "0 % overshoot, ζ ≥ 1" of
    a response that never moved (or went the wrong way) would read as a perfect step. The grader
    and ``simulate``'s tables both apply this rule."""
    if m.reached_90 or m.overshoot_pct is None and m.zeta is None and m.settling_time is None:
        return m
    return replace(m, overshoot_pct=None, zeta=None, zeta_bound=False, settling_time=None,
                   settled=False, notes=("the response never reached 90 % of the step",) + m.notes)


def _with_note(m: StepMetrics, note: str) -> StepMetrics:
    return replace(m, notes=m.notes + (note,))


def _unit_step_response(wn: float, zeta: float) -> Callable[[np.ndarray | float], np.ndarray]:
    """The analytic unit-step response of ωn²/(s² + 2ζωn s + ωn²)."""
    if abs(zeta - 1.0) < 1e-9:
        return lambda t: 1.0 - np.exp(-wn * np.asarray(t)) * (1.0 + wn * np.asarray(t))
    if zeta < 1.0:
        wd = wn * math.sqrt(1.0 - zeta**2)
        c = zeta / math.sqrt(1.0 - zeta**2)
        return lambda t: 1.0 - np.exp(-zeta * wn * np.asarray(t)) * (
            np.cos(wd * np.asarray(t)) + c * np.sin(wd * np.asarray(t)))
    root = math.sqrt(zeta**2 - 1.0)
    s1, s2 = -wn * (zeta - root), -wn * (zeta + root)
    return lambda t: 1.0 + (s2 * np.exp(s1 * np.asarray(t)) - s1 * np.exp(s2 * np.asarray(t))) / (
        s1 - s2)


def _root(f: Callable[[float], float], a: float, b: float) -> float:
    from wblab.roots import brentq  # scipy's algorithm, without scipy.optimize's import

    return brentq(f, a, b, xtol=1e-14, rtol=1e-13, maxiter=200)


def _bracket_up(f: Callable[[float], float], level: float, t0: float) -> float:
    """Smallest doubling of t0 at which the monotonic response f reaches ``level``."""
    hi = t0
    while f(hi) < level:
        hi *= 2.0
    return hi


def second_order_predictions(wn: float, zeta: float) -> dict:
    """Closed-form step metrics of the standard second-order system ωn²/(s² + 2ζωn s + ωn²).

    Parameters
    ----------
    wn : float
        Natural frequency (rad/s), positive.
    zeta : float
        Damping ratio, ≥ 0.

    Returns
    -------
    dict
        Keys named as :class:`StepMetrics` fields so predictions and measurements line up:

        ``rise_time``       exact 10–90 % time, solved numerically on the analytic response;
        ``tr_rule``         the rule of thumb 2.2/ωn (meant for ζ ≈ 0.707);
        ``overshoot_pct``   100·exp(−ζπ/√(1−ζ²)), 0 for ζ ≥ 1;
        ``peak_time``       π/(ωn√(1−ζ²)), ``None`` for ζ ≥ 1 (no peak);
        ``settling_time``   exact 2 % settling time of the analytic response (``None`` at ζ = 0);
        ``ts_rule``         the envelope approximation 4/(ζωn) (``None`` at ζ = 0);
        ``wn``, ``zeta``    the inputs.

    Raises
    ------
    WblabError
        For ωn ≤ 0, ζ < 0 or non-finite inputs.
    """
    wn = float(wn)
    zeta = float(zeta)
    if not (math.isfinite(wn) and wn > 0):
        raise WblabError(f"second-order predictions: ωn must be positive, got {wn:g}")
    if not (math.isfinite(zeta) and zeta >= 0):
        raise WblabError(f"second-order predictions: ζ must be ≥ 0, got {zeta:g}")
    y = _unit_step_response(wn, zeta)
    f = lambda s: float(y(s))  # noqa: E731
    band = 0.02
    lo, hi = RISE_LIMITS

    if zeta < 1.0:
        wd = wn * math.sqrt(1.0 - zeta**2)
        tp = math.pi / wd
        overshoot = 100.0 * math.exp(-zeta * math.pi / math.sqrt(1.0 - zeta**2))
        # y rises monotonically up to its first peak at tp, where it is 1 + M_p > 0.9.
        t10 = _root(lambda s: f(s) - lo, 0.0, tp)
        t90 = _root(lambda s: f(s) - hi, 0.0, tp)
        if zeta == 0.0:
            ts = None
        else:
            # The extrema of y − 1 are at k·tp with |y − 1| = M_p^k; the last exit from the band
            # is between the last extremum outside it and the next one.
            mp = overshoot / 100.0
            k = math.floor(math.log(band) / math.log(mp)) if mp > 0 else 0
            if mp**k <= band:  # floating rounding at an exact power
                k -= 1
            if k <= 0:
                ts = _root(lambda s: f(s) - (1.0 - band), 0.0, tp)
            else:
                sign = 1.0 if k % 2 == 1 else -1.0  # odd extrema overshoot, even undershoot
                ts = _root(lambda s: sign * (f(s) - 1.0) - band, k * tp, (k + 1) * tp)
        tp_out = tp
    else:
        overshoot = 0.0
        tp_out = None
        t0 = 1.0 / wn
        t10 = _root(lambda s: f(s) - lo, 0.0, _bracket_up(f, lo, t0))
        t90 = _root(lambda s: f(s) - hi, 0.0, _bracket_up(f, hi, t0))
        ts = _root(lambda s: f(s) - (1.0 - band), 0.0, _bracket_up(f, 1.0 - band, t0))
    return {
        "wn": wn,
        "zeta": zeta,
        "rise_time": t90 - t10,
        "tr_rule": 2.2 / wn,
        "overshoot_pct": overshoot,
        "peak_time": tp_out,
        "settling_time": ts,
        "ts_rule": 4.0 / (zeta * wn) if zeta > 0 else None,
    }


__all__: Sequence[str] = (
    "StepMetrics",
    "step_metrics",
    "edge_metrics",
    "second_order_predictions",
    "zeta_from_overshoot",
)
