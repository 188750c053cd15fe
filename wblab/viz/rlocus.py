"""Lab 7's picture: the root loci of the pitch and yaw Evans forms (guide §7.1, Figure 7.2), with
the PD poles, the chosen k_I, the damping floor, arrows of increasing gain, and the gain where a
branch crosses the jω axis; an unstable k_I is flagged in red. The locus itself is computed by
python-control's ``root_locus_map`` (imported here only: ``design pid`` without ``--plot`` never
loads it); the crossing gain by :func:`wblab.design.pid.imaginary_axis_crossing`."""

from __future__ import annotations

from pathlib import Path

import numpy as np

from wblab.viz.plots import file_pyplot, save_figure

UNSTABLE_COLOR = "tab:red"


def _window(integ, crossing) -> tuple[float, float, float, float]:
    """(x0, x1, y0, y1) in rad/s: the PD poles, the chosen poles and the jω crossing, with a
    strip of the right half-plane so a branch can be seen leaving it."""
    pts = [np.abs(integ.poles), np.abs(integ.pd.poles)]
    if crossing is not None:
        pts.append([crossing[1]])
    span = 1.4 * float(max(np.max(p) for p in pts))
    right = max(0.35 * span, 1.2 * float(np.max(np.real(integ.poles))))
    return -span, right, -span, span


def _arrows(ax, branch: np.ndarray, box, color: str) -> int:
    """Arrowheads along ``branch`` (samples in order of increasing gain) at a third and two thirds
    of its length inside ``box``; returns how many were drawn."""
    x0, x1, y0, y1 = box
    inside = (branch.real > x0) & (branch.real < x1) & (branch.imag > y0) & (branch.imag < y1)
    idx = np.nonzero(inside)[0]
    if len(idx) < 8:
        return 0
    seg = np.abs(np.diff(branch[idx]))
    arc = np.concatenate([[0.0], np.cumsum(seg)])
    if arc[-1] <= 0:
        return 0
    drawn = 0
    for frac in (1 / 3, 2 / 3):
        j = int(np.searchsorted(arc, frac * arc[-1]))
        j = min(max(j, 0), len(idx) - 3)
        a, b = branch[idx[j]], branch[idx[j + 2]]
        if abs(b - a) == 0:
            continue
        ax.annotate("", xy=(b.real, b.imag), xytext=(a.real, a.imag),
                    arrowprops=dict(arrowstyle="-|>", color=color, lw=1.2, mutation_scale=16))
        drawn += 1
    return drawn


def root_locus_figure(pid):
    """The figure of :func:`plot_root_loci`, not yet saved (the tests read its artists).

    Each panel: the locus of 1 + k_I·b/(s(s² + b k_D s + b k_P)) = 0 for k_I ≥ 0 with arrows of
    increasing k_I, the PD poles (×, k_I = 0), the chosen poles (●; a red ✕ and a red note when
    one is in the right half-plane), the ζ-floor lines, and the jω-axis crossing (◆) labelled with
    its gain — the largest k_I for which eq. 7.1's (7.2's) closed loop is stable; the controller
    flown, with its dirty derivative and (yaw) the roll loop's lag, has a limit of its own. Equal
    aspect, so a ζ line is at its true angle."""
    import control

    plt = file_pyplot()
    fig, axes = plt.subplots(1, 2, figsize=(10, 8), layout="constrained")
    for ax, integ, name, eq in zip(axes, (pid.pitch, pid.yaw), ("pitch (θ)", "yaw (ψ)"),
                                   ("eq. 7.1", "eq. 7.2")):
        pd = integ.pd
        crossing = integ.crossing
        box = _window(integ, crossing)
        top = max(integ.ki, crossing[0] if crossing else 0.0, 1e-9)
        gains = np.concatenate([[0.0], np.logspace(np.log10(top) - 6, np.log10(top) + 1.5, 900)])
        locus = control.root_locus_map(integ.evans_loop(), gains)
        ax.axvspan(0, box[1], color=UNSTABLE_COLOR, alpha=0.06, lw=0,
                   label="right half-plane: unstable")
        for i, branch in enumerate(locus.loci.T):
            ax.plot(branch.real, branch.imag, "-", color="tab:blue", lw=1.4,
                    label="locus, arrows: k_I increasing" if i == 0 else None)
            _arrows(ax, branch, box, "tab:blue")
        ax.plot(np.append(pd.poles.real, 0.0), np.append(pd.poles.imag, 0.0), "x", color="k",
                ms=10, mew=2, label="open-loop poles (k_I = 0)")
        if crossing is not None:
            k_x, w_x = crossing
            ax.plot([0, 0], [w_x, -w_x], "D", color="tab:orange", ms=8, mec="k",
                    label=f"jω crossing: k_I = {k_x:.4g} at ±{w_x:.3g} rad/s")
            ax.annotate(f"k_I = {k_x:.4g}", (0, w_x), xytext=(-10, 10), textcoords="offset points",
                        ha="right", fontsize=10, color="tab:orange", fontweight="bold")
        if integ.stable:
            ax.plot(integ.poles.real, integ.poles.imag, "o", color="tab:purple", ms=8,
                    label=f"chosen k_I = {integ.ki:.4g} (stable)")
        else:
            ax.plot(integ.poles.real, integ.poles.imag, "X", color=UNSTABLE_COLOR, ms=13,
                    mec="k", label=f"chosen k_I = {integ.ki:.4g}: UNSTABLE")
            limit = f" > {crossing[0]:.4g} (the jω crossing)" if crossing else ""
            # the design model's verdict, as the locus is (the flown controller's dirty
            # derivative, and for yaw the roll loop's lag, move the limit)
            ax.text(0.03, 0.97, f"UNSTABLE: k_I = {integ.ki:.4g}{limit}:\n"
                                f"a pole of {eq}'s closed loop\nis in the right half-plane",
                    transform=ax.transAxes, va="top", fontsize=10, color=UNSTABLE_COLOR,
                    fontweight="bold", bbox=dict(fc="white", ec=UNSTABLE_COLOR))
        if integ.zeta_floor is not None:
            z = integ.zeta_floor
            r = np.array([0.0, 2.0 * abs(box[0])])
            for sgn in (1, -1):
                ax.plot(-r * z, sgn * r * np.sqrt(1 - z * z), "--", color="tab:green", lw=1,
                        label=f"ζ = {z:g} (damping floor)" if sgn == 1 else None)
        ax.axhline(0, color="0.6", lw=0.7)
        ax.axvline(0, color="0.6", lw=0.7)
        ax.set_xlim(box[0], box[1])
        ax.set_ylim(box[2], box[3])
        ax.set_aspect("equal", adjustable="box")
        ax.set_xlabel("Re s (rad/s)")
        ax.set_ylabel("Im s (rad/s)")
        ax.set_title(f"{name}: 1 + k_I·{pd.b:.4g}/(s(s² + {pd.b * pd.kd:.3g}s + {pd.b * pd.kp:.3g}))",
                     fontsize=11)
        ax.grid(True, alpha=0.3)
        # below the panel: inside, it would sit on a branch or the ζ line
        ax.legend(fontsize=9.5, loc="upper center", bbox_to_anchor=(0.5, -0.1), ncol=1)
    fig.suptitle("Integrator gain on the root locus (guide §7.1)", fontsize=13)
    return fig


def plot_root_loci(pid, path: Path | str) -> None:
    """Write :func:`root_locus_figure` of ``pid`` to ``path`` (``design pid --plot``)."""
    save_figure(root_locus_figure(pid), path)
