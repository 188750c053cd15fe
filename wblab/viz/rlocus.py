"""Lab 7's picture: the root loci of the pitch and yaw Evans forms with the chosen k_I marked and
the damping floor drawn (the computing is python-control's ``root_locus_map``; this only draws)."""

from __future__ import annotations

from pathlib import Path

import numpy as np

from wblab.viz.plots import _figure_module, save_figure


def plot_root_loci(pid, path: Path | str) -> None:
    """Two panels, pitch and yaw: locus of 1 + k_I L(s), PD poles (×), chosen poles (●), ζ floor."""
    import control

    plt = _figure_module()
    fig, axes = plt.subplots(1, 2, figsize=(11, 5))
    for ax, integ, name in zip(axes, (pid.pitch, pid.yaw), ("pitch (θ)", "yaw (ψ)")):
        pd = integ.pd
        ki_ref = max(integ.ki, 1e-9)
        gains = np.concatenate([[0.0], np.logspace(np.log10(ki_ref) - 4, np.log10(ki_ref) + 2, 600)])
        locus = control.root_locus_map(integ.evans_loop(), gains)
        for branch in locus.loci.T:
            ax.plot(branch.real, branch.imag, "-", color="tab:blue", lw=1.2)
        ax.plot(pd.poles.real, pd.poles.imag, "x", color="k", ms=9, label="PD poles (k_I = 0)")
        ax.plot([0], [0], "x", color="k", ms=9)
        ax.plot(integ.poles.real, integ.poles.imag, "o", color="tab:red", ms=7,
                label=f"chosen k_I = {integ.ki:.4g}")
        span = 1.5 * max(np.max(np.abs(integ.poles)), np.max(np.abs(pd.poles)))
        if integ.zeta_floor is not None:
            z = integ.zeta_floor
            r = np.array([0.0, span])
            for sgn in (1, -1):
                ax.plot(-r * z, sgn * r * np.sqrt(1 - z * z), "--", color="tab:green", lw=1,
                        label=f"ζ = {z:g}" if sgn == 1 else None)
        ax.axhline(0, color="0.7", lw=0.6)
        ax.axvline(0, color="0.7", lw=0.6)
        ax.set_xlim(-span, 0.25 * span)
        ax.set_ylim(-span, span)
        ax.set_xlabel("Re s")
        ax.set_ylabel("Im s")
        ax.set_title(f"{name}: 1 + k_I·{pd.b:.4g}/(s(s² + {pd.b * pd.kd:.3g}s + {pd.b * pd.kp:.3g}))",
                     fontsize=9)
        ax.grid(True, alpha=0.3)
        ax.legend(fontsize="small", loc="upper left")
    fig.suptitle("Integrator gain on the root locus (guide §7.1)")
    fig.tight_layout()
    save_figure(fig, path)
