"""A sampled closed-loop run, one row per loop period, and its CSV form (``simulate --out``)."""

from __future__ import annotations

import csv
import math
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from wblab.errors import WblabError

CSV_HEADER = (
    "t", "phi", "theta", "psi", "phi_dot", "theta_dot", "psi_dot", "u_l", "u_r", "theta_ref",
    "psi_ref",
)
STATE_NAMES = CSV_HEADER[1:7]
#: The angles ``Trajectory.ref`` holds a reference for, by column (φ has none: the yaw loop
#: commands it).
REFERENCE_COLUMNS = {"theta": 0, "psi": 1}
#: How the angles are written on every picture and page.
ANGLE_SYMBOLS = {"phi": "φ", "theta": "θ", "psi": "ψ"}


@dataclass
class Trajectory:
    """Samples at the loop times t_k = k·Ts.

    ``x[k]`` is the state at t_k (rad, rad/s); ``u[k]`` the PWM applied over [t_k, t_k + Ts)
    (after the plant's clipping); ``u_cmd[k]`` what the controller asked for; ``ref[k]`` the
    references (θ_c, ψ_c) in rad at t_k. ``signals`` holds what the controller reported of its
    own, one value per loop period (the reference cascade's roll command ``phi_c``, rad); it is
    not part of the CSV, whose header is fixed. ``meta["references"]`` names the references the
    controller reads (absent: both, as for a student's controller).
    """

    t: np.ndarray
    x: np.ndarray
    u: np.ndarray
    ref: np.ndarray
    u_cmd: np.ndarray | None = None
    meta: dict = field(default_factory=dict)
    signals: dict = field(default_factory=dict)

    @property
    def ts(self) -> float:
        """The loop period (s)."""
        return float(self.t[1] - self.t[0]) if len(self.t) > 1 else float("nan")

    @property
    def commands(self) -> np.ndarray:
        """The controller's commands before clipping (the applied ones if unknown)."""
        return self.u if self.u_cmd is None else self.u_cmd

    def clipped_fraction(self) -> float:
        """Fraction of loop periods in which either PWM command was clipped by the plant."""
        cmd = self.commands
        return float(np.mean(np.any(np.abs(cmd - self.u) > 1e-12, axis=1))) if len(cmd) else 0.0

    def clipped_amount(self) -> float:
        """Mean over periods of |u_cmd − u_applied| summed over both motors (PWM)."""
        return float(np.mean(np.sum(np.abs(self.commands - self.u), axis=1))) if len(self.u) else 0.0

    def angle(self, name: str) -> np.ndarray:
        """One state column by name (``phi``, ``theta``, ``psi``, ``phi_dot``, …)."""
        return self.x[:, STATE_NAMES.index(name)]

    def reference(self, name: str) -> np.ndarray | None:
        """The reference samples (rad) of angle ``name`` (``theta``, ``psi``), or None for an
        angle that has none (``phi``)."""
        col = REFERENCE_COLUMNS.get(name)
        return None if col is None else self.ref[:, col]

    def write_csv(self, path: Path | str) -> None:
        """Write the exact header of ``CSV_HEADER`` and one row per loop period (SI units)."""
        data = np.column_stack([self.t, self.x, self.u, self.ref])
        try:
            Path(path).parent.mkdir(parents=True, exist_ok=True)
            with open(path, "w", newline="") as fh:
                w = csv.writer(fh)
                w.writerow(CSV_HEADER)
                w.writerows([repr(float(v)) for v in row] for row in data)
        except OSError as exc:
            raise WblabError(f"{path}: cannot write the trajectory ({exc})") from None


def read_csv(path: Path | str) -> Trajectory:
    """Read a trajectory written by :meth:`Trajectory.write_csv`; malformed files are one-line errors."""
    p = Path(path)
    try:
        with p.open(newline="") as fh:
            rows = list(csv.reader(fh))
    except FileNotFoundError:
        raise WblabError(f"{p}: trajectory file not found") from None
    except (OSError, UnicodeDecodeError) as exc:
        raise WblabError(f"{p}: cannot read the trajectory ({exc})") from None
    if not rows or tuple(c.strip() for c in rows[0]) != CSV_HEADER:
        raise WblabError(f"{p}: line 1: expected the header {','.join(CSV_HEADER)}")
    data = []
    for i, row in enumerate(rows[1:], start=2):
        if len(row) != len(CSV_HEADER):
            raise WblabError(f"{p}: line {i}: expected {len(CSV_HEADER)} values, got {len(row)}")
        try:
            vals = [float(v) for v in row]
        except ValueError:
            raise WblabError(f"{p}: line {i}: values must be numbers") from None
        if not all(math.isfinite(v) for v in vals):
            raise WblabError(f"{p}: line {i}: values must be finite")
        data.append(vals)
    if len(data) < 2:
        raise WblabError(f"{p}: a trajectory needs at least two rows")
    a = np.asarray(data)
    return Trajectory(t=a[:, 0], x=a[:, 1:7], u=a[:, 7:9], ref=a[:, 9:11], meta={"source": str(p)})
