"""What ``--controller`` may name, and how each is built."""

from __future__ import annotations

from pathlib import Path

from wblab.errors import WblabError
from wblab.params import Params

BUILTIN = ("none", "open-loop")
CONTROLLER_HELP = (
    "none (zero PWM) | open-loop (Lab 3: F_e, zero torque) | PATH to a controller.py "
    "(or a folder holding one)"
)


def make_controller(spec: str, params: Params, ts: float):
    """Build the controller ``spec`` names; returns (controller, display name)."""
    from wblab.controllers.openloop import OpenLoopController, ZeroController

    if spec == "none":
        return ZeroController(params, ts), "none"
    if spec == "open-loop":
        return OpenLoopController(params, ts), "open-loop"
    path = Path(spec)
    if not path.exists():
        raise WblabError(
            f"--controller: {spec!r} is neither a built-in controller ({', '.join(BUILTIN)}) "
            "nor an existing file or folder"
        )
    from wblab.controllers.loader import load_controller_class

    cls = load_controller_class(path)
    try:
        return cls(params, ts), str(path)
    except Exception as exc:
        raise WblabError(
            f"{path}: Controller(params, ts) raised {type(exc).__name__}: {exc}"
        ) from None
