"""The gains file (``design … --out gains.toml``) read by ``simulate``, the reference controllers
and ``export mathscript``: the gains, and the design inputs that produced them."""

from __future__ import annotations

import math
from dataclasses import asdict, dataclass, fields
from pathlib import Path
from typing import Any

from wblab.errors import WblabError
from wblab.params import read_toml
from wblab.toml_text import toml_value

GAIN_DOCS = {
    "kp_theta": "pitch proportional gain (N/rad)",
    "kd_theta": "pitch derivative gain (N·s/rad)",
    "ki_theta": "pitch integral gain (N/(rad·s))",
    "kp_phi": "roll proportional gain (N·m/rad)",
    "kd_phi": "roll derivative gain (N·m·s/rad)",
    "kp_psi": "yaw proportional gain (rad/rad)",
    "kd_psi": "yaw derivative gain (rad·s/rad)",
    "ki_psi": "yaw integral gain (rad/(rad·s))",
    "phi_max": "roll command limit of the yaw loop (rad)",
    "sigma": "dirty-derivative time constant σ (s)",
}


@dataclass(frozen=True)
class Gains:
    """Every gain the reference controllers use (SI units: N, N·m, rad, s)."""

    kp_theta: float
    kd_theta: float
    kp_phi: float
    kd_phi: float
    kp_psi: float
    kd_psi: float
    ki_theta: float = 0.0
    ki_psi: float = 0.0
    phi_max: float = math.radians(30.0)
    sigma: float = 0.05

    def as_dict(self) -> dict[str, float]:
        return asdict(self)

    def replace(self, **kw: float) -> "Gains":
        return Gains(**{**self.as_dict(), **kw})


GAIN_KEYS = tuple(f.name for f in fields(Gains))


def gains_from_mapping(data: dict[str, Any], where: str) -> Gains:
    """Validated :class:`Gains` from a ``[gains]`` table: no unknown keys, none missing, finite numbers."""
    unknown = sorted(set(data) - set(GAIN_KEYS))
    if unknown:
        raise WblabError(f"{where}: unknown gain '{unknown[0]}'; expected {', '.join(GAIN_KEYS)}")
    out = {}
    for k, v in data.items():
        if isinstance(v, bool) or not isinstance(v, (int, float)) or not math.isfinite(v):
            raise WblabError(f"{where}: gain '{k}' must be a finite number, got {v!r}")
        out[k] = float(v)
    required = ("kp_theta", "kd_theta", "kp_phi", "kd_phi", "kp_psi", "kd_psi")
    missing = [k for k in required if k not in data]
    if missing:
        raise WblabError(f"{where}: missing gain '{missing[0]}' (required: {', '.join(required)})")
    if out.get("sigma", 0.05) <= 0:
        raise WblabError(f"{where}: 'sigma' must be positive (seconds), got {out['sigma']!r}")
    if out.get("phi_max", 1.0) <= 0:
        raise WblabError(f"{where}: 'phi_max' must be positive (rad), got {out['phi_max']!r}")
    return Gains(**out)


def load_gains(path: Path | str) -> tuple[Gains, dict[str, Any]]:
    """Read a gains file; returns the gains and its ``[design]`` table (the inputs, for the record)."""
    data = read_toml(path, "gains file")
    unknown = sorted(set(data) - {"gains", "design", "wblab"})
    if unknown:
        what = "table" if isinstance(data[unknown[0]], dict) else "key"
        raise WblabError(f"{path}: unknown {what} '{unknown[0]}' at the top level; gains go in a "
                         "[gains] table (and the design inputs in [design])")
    if not isinstance(data.get("gains"), dict):
        raise WblabError(f"{path}: no [gains] table")
    return gains_from_mapping(data["gains"], str(path)), dict(data.get("design", {}))


def write_gains(path: Path | str, gains: Gains, design: dict[str, Any]) -> None:
    """Write the gains and the design inputs (a flat ``[design]`` table) as TOML."""
    from wblab import __version__

    lines = [f"# written by wblab {__version__}", "[wblab]", f'version = "{__version__}"', "",
             "[design]"]
    lines += [f"{k} = {toml_value(v)}" for k, v in design.items() if v is not None]
    lines += ["", "[gains]"]
    lines += [f"{k} = {toml_value(v)}  # {GAIN_DOCS[k]}" for k, v in gains.as_dict().items()]
    try:
        Path(path).parent.mkdir(parents=True, exist_ok=True)
        Path(path).write_text("\n".join(lines) + "\n")
    except OSError as exc:
        raise WblabError(f"{path}: cannot write the gains file ({exc})") from None
