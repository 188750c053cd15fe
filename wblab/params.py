"""Physical parameters of a whirlybird (guide Appendix A) and the quantities every lab derives from them.

A TOML file may override any Appendix A value (each lab machine has its own numbers) and may add
mechanical stops; everything is validated so that a typo is an error, not a silently wrong plant.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field, replace
from pathlib import Path
from typing import Any, Mapping

from wblab.errors import WblabError

# Appendix A, in SI units. The order is the guide's table order.
APPENDIX_A: dict[str, float] = {
    "g": 9.81,
    "l1": 0.85,
    "l2": 0.3048,
    "m1": 0.891,
    "m2": 1.0,
    "d": 0.178,
    "h": 0.65,
    "r": 0.12,
    "Jx": 0.0047,
    "Jy": 0.0014,
    "Jz": 0.0041,
    "km": 0.0546,
    "sigma_gyro": 8.7266e-5,
    "sigma_pixel": 0.05,
}

UNITS: dict[str, str] = {
    "g": "m/s²", "l1": "m", "l2": "m", "m1": "kg", "m2": "kg", "d": "m", "h": "m", "r": "m",
    "Jx": "kg·m²", "Jy": "kg·m²", "Jz": "kg·m²", "km": "N/PWM", "sigma_gyro": "rad/s",
    "sigma_pixel": "pixel",
}

# Values that must be strictly positive for the model to mean anything (masses, lengths, inertias,
# gravity, motor constant); the noise levels may be zero (a noiseless sensor).
_STRICTLY_POSITIVE = {"g", "l1", "l2", "m1", "m2", "d", "h", "r", "Jx", "Jy", "Jz", "km"}

PWM_MAX = 100.0
STOP_AXES = ("phi", "theta", "psi")
# The whirlybird the course flies, one definition for the grader and ``wblab simulate``: the head
# rests on the table at sin θ = −h/ℓ1, about −49.9° with Appendix A (it cannot swing through), and
# the top stop keeps the pitch short of the Euler angles' singularity at 90°. A rubric flies these
# unless it gives its own ``stops``; ``simulate`` flies them unless ``--no-stops``.
MACHINE_STOPS_DEG: dict[str, tuple[float, float]] = {"theta": (-49.9, 89.0)}
# Without stops the model's pitch still cannot pass ±90° (cos θ = 0 there).
PITCH_SINGULAR_DEG = 90.0
# Said wherever a parameter set has no hover (``wblab design``, ``wblab params``).
CANNOT_HOVER = "the motors cannot hold this whirlybird level"


@dataclass(frozen=True)
class Params:
    """One whirlybird's parameters (SI units), with optional mechanical stops (rad, or None)."""

    g: float = APPENDIX_A["g"]
    l1: float = APPENDIX_A["l1"]
    l2: float = APPENDIX_A["l2"]
    m1: float = APPENDIX_A["m1"]
    m2: float = APPENDIX_A["m2"]
    d: float = APPENDIX_A["d"]
    h: float = APPENDIX_A["h"]
    r: float = APPENDIX_A["r"]
    Jx: float = APPENDIX_A["Jx"]
    Jy: float = APPENDIX_A["Jy"]
    Jz: float = APPENDIX_A["Jz"]
    km: float = APPENDIX_A["km"]
    sigma_gyro: float = APPENDIX_A["sigma_gyro"]
    sigma_pixel: float = APPENDIX_A["sigma_pixel"]
    # Mechanical stops as (low, high) in rad; None means the joint is free (the default).
    stop_phi: tuple[float, float] | None = None
    stop_theta: tuple[float, float] | None = None
    stop_psi: tuple[float, float] | None = None
    name: str = "Appendix A"
    source: str = field(default="built-in Appendix A", compare=False)

    # --- derived quantities -------------------------------------------------------------------
    @property
    def J_pitch(self) -> float:
        """Pitch inertia about the pivot at φ = 0: m1ℓ1² + m2ℓ2² + J_y (guide eq. 4.2)."""
        return self.m1 * self.l1**2 + self.m2 * self.l2**2 + self.Jy

    @property
    def J_yaw(self) -> float:
        """Yaw inertia about the post at φ = θ = 0: m1ℓ1² + m2ℓ2² + J_z (guide eq. 4.10)."""
        return self.m1 * self.l1**2 + self.m2 * self.l2**2 + self.Jz

    def F_e(self, theta_e: float = 0.0) -> float:
        """Equilibrium total force at pitch θ_e: (m1ℓ1 − m2ℓ2) g cos θ_e / ℓ1 (guide Lab 5).

        The guide's Lab 2 quotes 1.73 N; with Appendix A this is ≈ 5.223 N (SPEC.md item 4).
        """
        return (self.m1 * self.l1 - self.m2 * self.l2) * self.g * math.cos(theta_e) / self.l1

    def pwm_e(self, theta_e: float = 0.0) -> float:
        """PWM per motor that holds pitch θ_e with zero torque (guide eqs. 3.5–3.6 with τ = 0)."""
        return self.F_e(theta_e) / (2.0 * self.km)

    @property
    def b_theta(self) -> float:
        """Pitch design-model gain ℓ1/(m1ℓ1² + m2ℓ2² + J_y) (guide eq. 4.6; ≈ 1.152)."""
        return self.l1 / self.J_pitch

    @property
    def b_phi(self) -> float:
        """Roll design-model gain 1/J_x (guide eq. 4.13)."""
        return 1.0 / self.Jx

    @property
    def b_psi(self) -> float:
        """Yaw design-model gain ℓ1F_e/(m1ℓ1² + m2ℓ2² + J_z) (guide eq. 4.14; ≈ 5.993)."""
        return self.l1 * self.F_e() / self.J_yaw

    @property
    def F_max_total(self) -> float:
        """Largest total thrust, both motors at 100 PWM: 200 k_m."""
        return 2.0 * PWM_MAX * self.km

    def force_limit(self, kind: str = "guide") -> float:
        """Bound on |F̃| = |F − F_e| at level flight (guide Lab 6).

        ``guide``: 200k_m − F_e, the headroom above equilibrium (the guide's bound).
        ``exact``: min(F_e, 200k_m − F_e), which also respects that F cannot go below 0, so the bound
        holds for a step of either sign (SPEC.md item 5).
        """
        up = self.F_max_total - self.F_e()
        if kind == "guide":
            return up
        if kind == "exact":
            return min(self.F_e(), up)
        raise WblabError(f"--limits: expected 'guide' or 'exact', got {kind!r}")

    def torque_limit(self, kind: str = "guide") -> float:
        """Bound on |τ| at level flight (guide Lab 6).

        ``guide``: d(200k_m − F_e). ``exact``: d·min(F_e, 200k_m − F_e): neither motor may go below
        0 PWM nor above 100 while the pair still carries F_e (SPEC.md item 5).
        """
        return self.d * self.force_limit(kind)

    def derived(self) -> dict[str, float]:
        """The derived quantities every lab uses, by name (SI units, PWM for ``pwm_e``)."""
        return {
            "F_e": self.F_e(),
            "pwm_e": self.pwm_e(),
            "b_theta": self.b_theta,
            "b_phi": self.b_phi,
            "b_psi": self.b_psi,
            "F_tilde_max_guide": self.force_limit("guide"),
            "F_tilde_max_exact": self.force_limit("exact"),
            "tau_max_guide": self.torque_limit("guide"),
            "tau_max_exact": self.torque_limit("exact"),
        }

    def values(self) -> dict[str, float]:
        """The Appendix A values of this parameter set, by their Appendix A names."""
        return {k: getattr(self, k) for k in APPENDIX_A}

    def with_overrides(self, **kw: float) -> "Params":
        """A copy with some values replaced, validated like a parameter file."""
        new = replace(self, **kw)
        _validate(new, where="override")
        return new


def _check_number(key: str, value: Any, where: str) -> float:
    if isinstance(value, bool) or not isinstance(value, (int, float)):
        raise WblabError(f"{where}: key '{key}' must be a number, got {value!r}")
    v = float(value)
    if not math.isfinite(v):
        raise WblabError(f"{where}: key '{key}' must be finite, got {value!r}")
    return v


def _validate(p: Params, where: str) -> None:
    for key in APPENDIX_A:
        v = getattr(p, key)
        if key in _STRICTLY_POSITIVE and not v > 0:
            raise WblabError(f"{where}: '{key}' must be positive, got {v!r}")
        if key not in _STRICTLY_POSITIVE and v < 0:
            raise WblabError(f"{where}: '{key}' must not be negative, got {v!r}")
    if p.m1 * p.l1 <= p.m2 * p.l2:
        raise WblabError(
            f"{where}: m1·l1 must exceed m2·l2 (the head must be heavier than the counterweight "
            f"about the pivot, or no positive thrust holds it level); got {p.m1 * p.l1:.4g} ≤ "
            f"{p.m2 * p.l2:.4g}"
        )


def km_from_balance(p: Params, u_l: float, u_r: float, where: str = "balance PWM") -> float:
    """k_m from the balance test of guide §3.3: with equal PWM raised until the whirlybird holds
    level, the moments balance, ℓ1F = (m1ℓ1 − m2ℓ2)g, and F = f_l + f_r = k_m(u_l + u_r), so
    k_m = (m1ℓ1 − m2ℓ2)g / (ℓ1(u_l + u_r)). ``p`` gives the masses and lengths (its own k_m is not
    used); a PWM outside [0, 100], or a pair that sums to 0, is an error naming ``where``."""
    for name, u in (("u_l", u_l), ("u_r", u_r)):
        if isinstance(u, bool) or not isinstance(u, (int, float)) or not math.isfinite(u):
            raise WblabError(f"{where}: {name} must be a finite number of PWM, got {u!r}")
        if not 0.0 <= u <= PWM_MAX:
            raise WblabError(f"{where}: {name} = {u:g} is outside the PWM range [0, {PWM_MAX:g}]")
    if not u_l + u_r > 0:
        raise WblabError(f"{where}: u_l + u_r must be positive (no thrust balances nothing), "
                         f"got {u_l:g} + {u_r:g}")
    return (p.m1 * p.l1 - p.m2 * p.l2) * p.g / (p.l1 * (u_l + u_r))


def params_toml(p: Params, header: tuple[str, ...] = (), notes: Mapping[str, str] | None = None) -> str:
    """``p`` as a parameter file that :func:`load_params` reads back to ``p``: its name, every
    Appendix A value (SI units, each with its unit in a comment, and ``notes[key]`` after it) and
    its stops in degrees (12 digits: a stop that came from degrees, as every file's does, reads
    back exactly). ``header`` lines go first, as comments."""
    from wblab.toml_text import toml_string, toml_value

    notes = notes or {}
    lines = [f"# {one_line(h)}" for h in header]
    lines += ["# A wblab parameter file (--params FILE): SI units, stops in degrees.",
              f"name = {toml_string(p.name)}"]
    for key, value in p.values().items():
        note = f"; {one_line(notes[key])}" if key in notes else ""
        lines.append(f"{key} = {toml_value(value)}  # {UNITS[key]}{note}")
    stops = [(axis, s) for axis in STOP_AXES if (s := getattr(p, f"stop_{axis}")) is not None]
    if stops:
        lines += ["", "[stops]  # mechanical stops, degrees"]
        lines += [f"{axis} = {toml_value([float(f'{math.degrees(v):.12g}') for v in s])}"
                  for axis, s in stops]
    return "\n".join(lines) + "\n"


def one_line(text: str) -> str:
    """``text`` with its line breaks turned to spaces (a TOML comment ends at the line's end)."""
    return " ".join(str(text).splitlines())


def with_machine_stops(p: Params) -> Params:
    """``p`` with :data:`MACHINE_STOPS_DEG` on every axis it leaves free (its own stops stay)."""
    fill = {f"stop_{axis}": (math.radians(lo), math.radians(hi))
            for axis, (lo, hi) in MACHINE_STOPS_DEG.items() if getattr(p, f"stop_{axis}") is None}
    return p.with_overrides(**fill) if fill else p


def without_stops(p: Params) -> Params:
    """``p`` with every joint free."""
    return replace(p, **{f"stop_{axis}": None for axis in STOP_AXES})


def pitch_range_deg(p: Params) -> tuple[float, float, bool]:
    """The pitch angles (degrees) this plant can reach: its stops (closed), or short of ±90°
    (open) without them. The flag says whether the range comes from stops."""
    if p.stop_theta is not None:
        return math.degrees(p.stop_theta[0]), math.degrees(p.stop_theta[1]), True
    return -PITCH_SINGULAR_DEG, PITCH_SINGULAR_DEG, False


def unreachable_pitch(p: Params, low_deg: float, high_deg: float) -> str | None:
    """Why a pitch command spanning [low_deg, high_deg] cannot be reached on this plant (outside
    its stops, or, without stops, at or past the model's ±90°), or None if it can."""
    lo, hi, stops = pitch_range_deg(p)
    if stops and lo - 1e-9 <= low_deg and high_deg <= hi + 1e-9:
        return None
    if not stops and lo < low_deg and high_deg < hi:
        return None
    want = high_deg if (high_deg > hi + 1e-9 or (not stops and high_deg >= hi)) else low_deg
    where = (f"the pitch reaches only [{lo:g}°, {hi:g}°] between its stops"
             if stops else f"the model's pitch reaches only ({lo:g}°, {hi:g}°) (cos θ = 0 at ±90°)")
    return f"commands θ = {want:g}°, but {where}"


def hover_problem(p: Params) -> str | None:
    """Why this whirlybird cannot hover at level flight (F_e above both motors' full thrust),
    or None if it can."""
    if p.pwm_e() <= PWM_MAX:
        return None
    return (f"{CANNOT_HOVER}: PWM_e = {p.pwm_e():.1f} per motor is above {PWM_MAX:g} "
            f"(F_e = {p.F_e():.4g} N > 200 k_m = {p.F_max_total:.4g} N)")


def parse_stops(table: Any, where: str) -> dict[str, tuple[float, float]]:
    """A ``stops`` table {axis: [low, high] in degrees} as Params fields ``stop_<axis>`` in rad."""
    if not isinstance(table, Mapping):
        raise WblabError(f"{where}: [stops] must be a table, e.g. theta = [-40, 40] (degrees)")
    out: dict[str, tuple[float, float]] = {}
    for axis, val in table.items():
        if axis not in STOP_AXES:
            raise WblabError(
                f"{where}: unknown key 'stops.{axis}'; expected one of {', '.join(STOP_AXES)}"
            )
        if not isinstance(val, list) or len(val) != 2:
            raise WblabError(
                f"{where}: 'stops.{axis}' must be [low, high] in degrees, got {val!r}"
            )
        lo, hi = (_check_number(f"stops.{axis}", v, where) for v in val)
        if not lo < hi:
            raise WblabError(f"{where}: 'stops.{axis}' needs low < high, got [{lo}, {hi}]")
        out[f"stop_{axis}"] = (math.radians(lo), math.radians(hi))
    return out


def params_from_mapping(data: Mapping[str, Any], where: str = "parameters") -> Params:
    """Build :class:`Params` from a mapping of Appendix A names (SI units) plus optional ``name``
    and a ``stops`` table of ``axis = [low, high]`` in degrees; anything else is an error."""
    kw: dict[str, Any] = {}
    for key, value in data.items():
        if key in APPENDIX_A:
            kw[key] = _check_number(key, value, where)
        elif key == "name":
            if not isinstance(value, str):
                raise WblabError(f"{where}: 'name' must be a string, got {value!r}")
            kw["name"] = value
        elif key == "stops":
            kw.update(parse_stops(value, where))
        else:
            known = ", ".join(list(APPENDIX_A) + ["name", "stops"])
            raise WblabError(f"{where}: unknown key '{key}'; expected one of {known}")
    p = Params(**kw, source=where)
    _validate(p, where)
    return p


def read_toml(path: Path | str, what: str = "file") -> dict[str, Any]:
    """Read a TOML file, turning every failure into one clear line naming the file."""
    try:
        import tomllib
    except ModuleNotFoundError:  # Python 3.10
        import tomli as tomllib  # type: ignore[no-redef]
    p = Path(path)
    try:
        with p.open("rb") as fh:
            return tomllib.load(fh)
    except FileNotFoundError:
        raise WblabError(f"{p}: {what} not found") from None
    except IsADirectoryError:
        raise WblabError(f"{p}: expected a TOML {what}, found a directory") from None
    except tomllib.TOMLDecodeError as exc:
        raise WblabError(f"{p}: not valid TOML ({exc})") from None
    except (OSError, UnicodeDecodeError) as exc:
        raise WblabError(f"{p}: cannot read {what} ({exc})") from None


def load_params(path: Path | str | None = None) -> Params:
    """Appendix A, or Appendix A overridden by the TOML parameter file at ``path``."""
    if path is None:
        return Params()
    return params_from_mapping(read_toml(path, "parameter file"), where=str(path))
