"""The short account of a run that ``simulate`` prints (and a notebook can ask for)."""

from __future__ import annotations

import numpy as np

from wblab.trajectory import Trajectory


def step_report(traj: Trajectory, theta_ref=None, psi_ref=None) -> dict[str, list[dict]]:
    """Step metrics (:mod:`wblab.metrics`) of every step or square-wave edge of each reference."""
    from wblab.metrics import edge_metrics, shape_of_arrived_step

    out = {}
    for axis, col, sig in (("theta", 0, theta_ref), ("psi", 1, psi_ref)):
        edges = sig.edges(float(traj.t[-1])) if sig is not None else []
        out[axis] = [_in_degrees(shape_of_arrived_step(m).to_dict())
                     for m in edge_metrics(traj.t, traj.angle(axis), edges=edges)] if edges else []
    return out


_ANGLE_FIELDS = ("y0", "r", "step", "peak", "steady_state_error", "ss_error_max", "final_value")


def _in_degrees(d: dict) -> dict:
    """A step's angle-valued fields in degrees, like every other angle wblab prints."""
    for k in _ANGLE_FIELDS:
        if d.get(k) is not None:
            d[k] = float(np.degrees(d[k]))
    d["angle_unit"] = "deg"
    return d


def summarize(traj: Trajectory, theta_ref=None, psi_ref=None) -> dict:
    """Final state (deg, deg/s), largest |φ|, |θ|, |ψ| (deg), clipping, mean PWM, step metrics."""
    return {
        "steps": step_report(traj, theta_ref, psi_ref),
        "controller": traj.meta.get("controller", ""),
        "model": traj.meta.get("model", ""),
        "duration": float(traj.t[-1]),
        "ts": traj.ts,
        "final_deg": np.degrees(traj.x[-1]).tolist(),
        "max_abs_deg": np.degrees(np.max(np.abs(traj.x[:, :3]), axis=0)).tolist(),
        "clipped_fraction": traj.clipped_fraction(),
        "mean_pwm": np.mean(traj.u, axis=0).tolist(),
        # Past about 85° of pitch the Euler-angle model nears its singularity at 90°.
        "pitch_near_singular": bool(np.max(np.abs(traj.x[:, 1])) > np.radians(85.0)),
    }
