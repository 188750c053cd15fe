"""The Lab 5, 6 and 7 reference controllers (SPEC.md's contract: ``update`` returns PWM), with
gains from a gains file or the design commands' defaults."""

from __future__ import annotations

from wblab.controllers.cascade import CascadeController
from wblab.design.gains import Gains
from wblab.params import Params

# lateral, feedforward, integrators for each lab's controller
KINDS = {
    "pd": dict(lateral=False, feedforward="measured", integrators=False),
    "slc": dict(lateral=True, feedforward="commanded", integrators=False),
    "pid": dict(lateral=True, feedforward="commanded", integrators=True),
}


def reference_controller(kind: str, params: Params, ts: float, gains: Gains | None = None,
                         derivative: str = "dirty") -> CascadeController:
    """The ``kind`` ("pd", "slc", "pid") reference controller; default gains if none given."""
    if gains is None:
        from wblab.design.presets import default_gains

        gains = default_gains(kind, params)
    return CascadeController(params, ts, gains, derivative=derivative, **KINDS[kind])
