"""Time plots of a run: angles against their references, and the two PWM commands."""

from __future__ import annotations

from pathlib import Path

import numpy as np

from wblab.errors import WblabError
from wblab.params import PWM_MAX
from wblab.trajectory import ANGLE_SYMBOLS, REFERENCE_COLUMNS, Trajectory


def file_pyplot():
    """``matplotlib.pyplot`` on the Agg backend, for every figure wblab writes to a file (the
    plots, the root locus, the report pictures): files, never a window."""
    import matplotlib

    matplotlib.use("Agg")  # whatever the environment's default
    import matplotlib.pyplot as plt

    return plt


def save_figure(fig, path: Path | str) -> None:
    """Write ``fig`` to ``path`` (format from the suffix) and close it; I/O errors are one line."""
    plt = file_pyplot()
    try:
        if isinstance(path, (str, Path)):  # not a file object
            Path(path).parent.mkdir(parents=True, exist_ok=True)
        fig.savefig(path, dpi=100)
    except (OSError, ValueError) as exc:
        raise WblabError(f"{path}: cannot write the plot ({exc})") from None
    finally:
        plt.close(fig)


# How each plant model is named in a plot's title: a student comparing two pictures must see
# which equations flew (the simplified model of Lab 2 holds θ̈ = 0).
MODEL_TITLES = {"full": "full model (eq. 3.3)", "simplified": "simplified model (Lab 2, θ̈ = 0)"}


def model_title(traj: Trajectory) -> str:
    """"full model (eq. 3.3)" or "simplified model (Lab 2, θ̈ = 0)" for the run's model."""
    model = traj.meta.get("model", "full")
    return MODEL_TITLES.get(model, f"{model} model")


def uses_reference(traj: Trajectory, name: str) -> bool:
    """Whether the controller of ``traj`` read the ``name`` ("theta"/"psi") reference: the
    open-loop autopilot reads none, PD only θ_c; a controller that does not say (a student's,
    a .m) is taken to read both, as the contract hands it both."""
    return name in traj.meta.get("references", ("theta", "psi"))


def uses_any_reference(traj: Trajectory) -> bool:
    """Whether the controller of ``traj`` read θ_c or ψ_c (:func:`uses_reference`); a run of one
    that read neither (the open-loop autopilot) is drawn without references."""
    return any(uses_reference(traj, name) for name in REFERENCE_COLUMNS)


def _outside_legend(ax) -> None:
    # Beside the panel, never over the traces (a legend inside hides the part of a step a
    # student is reading).
    ax.legend(loc="upper left", bbox_to_anchor=(1.01, 1.0), fontsize="small", borderaxespad=0.0)


def trajectory_figure(traj: Trajectory, title: str | None = None):
    """The figure of :func:`plot_trajectory`, not yet saved (tests read its artists).

    Panels: φ with the roll command φ_c and its ±φ_max saturation when the controller has a roll
    loop (guide Lab 6: the yaw loop commands φ_c, limited to ±A_φ); θ and ψ with their
    references when the controller reads them; the PWM applied (and requested when the plant
    clipped it) over the shaded [0, 100] range the motors take (Appendix B)."""
    plt = file_pyplot()
    fig, axes = plt.subplots(4, 1, figsize=(9.5, 9), sharex=True, layout="constrained")
    deg = np.degrees
    t = traj.t
    ax = axes[0]
    ax.plot(t, deg(traj.angle("phi")), color="tab:blue", label="φ")
    phi_c = traj.signals.get("phi_c")
    if phi_c is not None and len(phi_c) == len(t):
        ax.plot(t, deg(phi_c), "--", color="tab:orange", label="φ_c (roll command)")
    limit = traj.meta.get("phi_c_limit")
    if limit is not None:
        for sign in (1, -1):
            ax.axhline(sign * deg(limit), color="tab:red", ls=":", lw=1.2,
                       label=f"±{deg(limit):.3g}° φ_c limit" if sign == 1 else None)
    ax.set_ylabel("φ (deg)")
    for ax, name in zip(axes[1:3], ("theta", "psi")):
        sym = ANGLE_SYMBOLS[name]
        ax.plot(t, deg(traj.angle(name)), color="tab:blue", label=sym)
        if uses_reference(traj, name):
            ax.plot(t, deg(traj.reference(name)), "--", color="tab:orange",
                    label=f"{sym}_c (reference)")
        ax.set_ylabel(f"{sym} (deg)")
    ax = axes[3]
    ax.axhspan(0, PWM_MAX, color="tab:green", alpha=0.08, label=f"PWM range [0, {PWM_MAX:g}]")
    same = bool(np.allclose(traj.u[:, 0], traj.u[:, 1]))
    # u_l wide and solid, u_r thin and dashed on top: where they coincide both still show.
    ax.plot(t, traj.u[:, 0], "-", color="tab:red", lw=2.4, alpha=0.8, label="u_l applied")
    ax.plot(t, traj.u[:, 1], "--", color="tab:green", lw=1.3,
            label="u_r applied (= u_l throughout)" if same else "u_r applied")
    if traj.u_cmd is not None and not np.allclose(traj.u_cmd, traj.u):
        ax.plot(t, traj.u_cmd[:, 0], ":", color="darkred", label="u_l requested")
        ax.plot(t, traj.u_cmd[:, 1], ":", color="darkgreen", label="u_r requested")
    ax.set_ylabel("PWM")
    ax.set_xlabel("t (s)")
    for ax in axes:
        ax.grid(True, alpha=0.3)
        _outside_legend(ax)
    ignored = "" if uses_any_reference(traj) else \
        " (reads no reference, so none is drawn)"
    fig.suptitle(title or f"wblab simulate: {traj.meta.get('controller', '')} on the "
                          f"{model_title(traj)}{ignored}")
    return fig


def plot_trajectory(traj: Trajectory, path: Path | str, title: str | None = None) -> None:
    """Write :func:`trajectory_figure` of ``traj`` to ``path`` (``simulate --plot``)."""
    save_figure(trajectory_figure(traj, title), path)


def plot_comparison(ref: Trajectory, yours: Trajectory, path: Path | str, title: str) -> None:
    """A student's model flown beside the reference under the same controller: each angle from
    both (the reference solid, theirs dashed) with the reference's command when the controller
    reads it, and the difference yours − reference of all three in the last panel
    (``simulate --dynamics``)."""
    plt = file_pyplot()
    fig, axes = plt.subplots(4, 1, figsize=(9.5, 9.5), sharex=True, layout="constrained")
    deg = np.degrees
    names = ("phi", "theta", "psi")
    for ax, name in zip(axes[:3], names):
        sym = ANGLE_SYMBOLS[name]
        ax.plot(ref.t, deg(ref.angle(name)), label=f"{sym}: reference plant")
        ax.plot(yours.t, deg(yours.angle(name)), "--", label=f"{sym}: your model")
        command = ref.reference(name)
        if command is not None and uses_reference(ref, name):
            ax.plot(ref.t, deg(command), ":", color="0.4", label=f"{sym}_c (command)")
        ax.set_ylabel(f"{sym} (deg)")
    ax = axes[3]
    for name in names:
        ax.plot(ref.t, deg(yours.angle(name) - ref.angle(name)), label=f"Δ{ANGLE_SYMBOLS[name]}")
    ax.set_ylabel("yours − reference (deg)")
    ax.set_xlabel("t (s)")
    for ax in axes:
        ax.grid(True, alpha=0.3)
        _outside_legend(ax)
    fig.suptitle(f"{title}: {ref.meta.get('controller', '')} on the {model_title(ref)}")
    save_figure(fig, path)
