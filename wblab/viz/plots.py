"""Time plots of a run: angles against their references, and the two PWM commands."""

from __future__ import annotations

from pathlib import Path

import numpy as np

from wblab.errors import WblabError
from wblab.trajectory import Trajectory


def _figure_module():
    import matplotlib

    matplotlib.use("Agg")  # files, never a window, whatever the environment's default
    import matplotlib.pyplot as plt

    return plt


def save_figure(fig, path: Path | str) -> None:
    """Write ``fig`` to ``path`` (format from the suffix) and close it; I/O errors are one line."""
    plt = _figure_module()
    try:
        if isinstance(path, (str, Path)):  # not a file object
            Path(path).parent.mkdir(parents=True, exist_ok=True)
        fig.savefig(path, dpi=100)
    except (OSError, ValueError) as exc:
        raise WblabError(f"{path}: cannot write the plot ({exc})") from None
    finally:
        plt.close(fig)


def plot_trajectory(traj: Trajectory, path: Path | str, title: str | None = None) -> None:
    """Angles (degrees) with their references, and PWM commands (applied and requested)."""
    plt = _figure_module()
    fig, axes = plt.subplots(4, 1, figsize=(8, 9), sharex=True)
    deg = np.degrees
    t = traj.t
    for ax, name, ref_col in zip(axes[:3], ("phi", "theta", "psi"), (None, 0, 1)):
        ax.plot(t, deg(traj.angle(name)), label=name)
        if ref_col is not None:
            ax.plot(t, deg(traj.ref[:, ref_col]), "--", label=f"{name} ref")
        ax.set_ylabel(f"{name} (deg)")
        ax.grid(True, alpha=0.3)
        ax.legend(loc="upper right", fontsize="small")
    ax = axes[3]
    ax.plot(t, traj.u[:, 0], label="u_l applied")
    ax.plot(t, traj.u[:, 1], label="u_r applied")
    if traj.u_cmd is not None and not np.allclose(traj.u_cmd, traj.u):
        ax.plot(t, traj.u_cmd[:, 0], ":", label="u_l requested")
        ax.plot(t, traj.u_cmd[:, 1], ":", label="u_r requested")
    ax.axhspan(0, 100, color="green", alpha=0.05)
    ax.set_ylabel("PWM")
    ax.set_xlabel("t (s)")
    ax.grid(True, alpha=0.3)
    ax.legend(loc="upper right", fontsize="small")
    fig.suptitle(title or f"wblab simulate: {traj.meta.get('controller', '')}")
    fig.tight_layout()
    save_figure(fig, path)


def plot_comparison(ref: Trajectory, yours: Trajectory, path: Path | str, title: str) -> None:
    """A student's model flown beside the reference under the same controller: each angle from
    both (the reference solid, theirs dashed) with the reference's command, and the difference
    yours − reference of all three in the last panel (``simulate --dynamics``)."""
    plt = _figure_module()
    fig, axes = plt.subplots(4, 1, figsize=(8, 9.5), sharex=True)
    deg = np.degrees
    for ax, name, col, ref_col in zip(axes[:3], ("phi", "theta", "psi"), (0, 1, 2), (None, 0, 1)):
        ax.plot(ref.t, deg(ref.x[:, col]), label=f"{name}: reference plant")
        ax.plot(yours.t, deg(yours.x[:, col]), "--", label=f"{name}: your model")
        if ref_col is not None:
            ax.plot(ref.t, deg(ref.ref[:, ref_col]), ":", color="0.4", label=f"{name} command")
        ax.set_ylabel(f"{name} (deg)")
        ax.grid(True, alpha=0.3)
        ax.legend(loc="upper left", bbox_to_anchor=(1.01, 1.0), fontsize="small")
    ax = axes[3]
    for name, col in (("phi", 0), ("theta", 1), ("psi", 2)):
        ax.plot(ref.t, deg(yours.x[:, col] - ref.x[:, col]), label=f"Δ{name}")
    ax.set_ylabel("yours − reference (deg)")
    ax.set_xlabel("t (s)")
    ax.grid(True, alpha=0.3)
    ax.legend(loc="upper left", bbox_to_anchor=(1.01, 1.0), fontsize="small")
    fig.suptitle(title)
    fig.tight_layout()
    save_figure(fig, path)
