"""What ``--controller`` may name, and how each is built."""

from __future__ import annotations

from pathlib import Path

from wblab.errors import WblabError
from wblab.params import Params

BUILTIN = ("none", "open-loop", "pd", "slc", "pid")
CONTROLLER_HELP = (
    "none (zero PWM) | open-loop (Lab 3: F_e, zero torque) | pd (Lab 5) | slc (Lab 6) | "
    "pid (Lab 7) | PATH to a controller.py (or a folder holding one) | PATH.m (MathScript, "
    "run as the WBRT loop runs it; Gain1..9 from --gains)"
)


def parse_gain_overrides(items: list[str]) -> dict[int, float]:
    """``--gain N=value`` items (N in 1…9) as {N: value}; malformed items are one-line errors."""
    out: dict[int, float] = {}
    for item in items:
        slot, eq, value = item.partition("=")
        try:
            n, v = int(slot), float(value)
        except ValueError:
            n, v = 0, float("nan")
        if not eq or not 1 <= n <= 9 or v != v or v in (float("inf"), float("-inf")):
            raise WblabError(f"--gain: expected N=value with N in 1..9 and a finite value, got {item!r}")
        out[n] = v
    return out


def _single_mathscript(path: Path) -> Path | None:
    """The .m of a folder that holds one and no controller.py, else None."""
    if not path.is_dir() or (path / "controller.py").exists():
        return None
    ms = sorted(path.glob("*.m"))
    return ms[0] if len(ms) == 1 else None


def make_controller(spec: str, params: Params, ts: float, gains_path: Path | None = None,
                    derivative: str = "dirty", gain_overrides: dict[int, float] | None = None):
    """Build the controller ``spec`` names; returns (controller, display name).

    ``params`` are what the controller believes (its nominal model); ``gains_path`` a gains file
    for pd, slc and pid (their design defaults when None).
    """
    from wblab.controllers.openloop import OpenLoopController, ZeroController
    from wblab.design.gains import load_gains

    folder_m = _single_mathscript(Path(spec))
    if folder_m is not None:
        # A folder holding one .m (and maybe its gains.toml), as the grader takes it.
        if gains_path is None and (Path(spec) / "gains.toml").is_file():
            gains_path = Path(spec) / "gains.toml"
        spec = str(folder_m)
    if spec.endswith(".m"):
        from wblab.mathscript.exporter import gain_slots
        from wblab.mathscript.wbrt import load_mathscript_controller

        slots = gain_slots(load_gains(gains_path)[0]) if gains_path is not None else [0.0] * 9
        given = set(range(1, 10)) if gains_path is not None else set()
        for n, v in (gain_overrides or {}).items():
            slots[n - 1] = v
            given.add(n)
        if not Path(spec).is_file():
            raise WblabError(f"--controller: {spec}: no such MathScript file")
        ctrl = load_mathscript_controller(Path(spec), ts, slots)
        ctrl.unset_gains = [f"Gain{n}" for n in range(1, 10)
                            if f"Gain{n}" in ctrl.program.used and n not in given]
        return ctrl, spec
    if gain_overrides:
        raise WblabError(f"--gain: only a MathScript (.m) controller has Gain1..Gain9, not {spec!r}")
    if gains_path is not None and spec not in ("pd", "slc", "pid"):
        raise WblabError(f"--gains: only pd, slc, pid and .m controllers take gains, not {spec!r}")
    if spec == "none":
        return ZeroController(params, ts), "none"
    if spec == "open-loop":
        return OpenLoopController(params, ts), "open-loop"
    if spec in ("pd", "slc", "pid"):
        from wblab.controllers.cascade import DERIVATIVES
        from wblab.controllers.reference import reference_controller

        if derivative not in DERIVATIVES:
            raise WblabError(f"--derivative: expected one of {', '.join(DERIVATIVES)}, got {derivative!r}")
        gains = load_gains(gains_path)[0] if gains_path is not None else None
        return reference_controller(spec, params, ts, gains, derivative), spec
    path = Path(spec)
    if not path.exists():
        raise WblabError(
            f"--controller: {spec!r} is neither a built-in controller ({', '.join(BUILTIN)}) "
            "nor an existing file or folder"
        )
    from wblab.controllers.loader import contract_params, load_controller_class

    cls = load_controller_class(path)
    try:
        return cls(contract_params(params), ts), str(path)
    except Exception as exc:
        raise WblabError(
            f"{path}: Controller(params, ts) raised {type(exc).__name__}: {exc}"
        ) from None
