"""``wblab simulate``: fly a controller on the plant, summarise, write CSV and plot (labs 2, 3, 5–7)."""

from __future__ import annotations

from pathlib import Path
from typing import List, Optional

import typer

from wblab.cli.common import console, friendly, parse_x0, positive, print_json
from wblab.cli.params_cmd import PARAMS_HELP
from wblab.controllers.registry import CONTROLLER_HELP
from wblab.params import MACHINE_STOPS_DEG
from wblab.signals import SYNTAX_HELP


_SYMBOL = {"phi": "φ", "theta": "θ", "psi": "ψ"}
_MACHINE = ", ".join(f"{_SYMBOL[a]} in [{lo:g}°, {hi:g}°]" for a, (lo, hi) in MACHINE_STOPS_DEG.items())


def register(app: typer.Typer) -> None:
    app.command("simulate", help=_HELP)(simulate)


_HELP = (
    "Labs 2–7: fly a controller on the plant at the loop rate; summary, step metrics, CSV, plots.\n\n"
    + SYNTAX_HELP
    + "\n\nExample: wblab simulate --controller open-loop --duration 5 --plot run.png"
)


@friendly
def simulate(
    controller: str = typer.Option("open-loop", "--controller", "-c", help=CONTROLLER_HELP),
    model: str = typer.Option("full", "--model", help="full (eq. 3.3) | simplified (Lab 2, θ̈ = 0)."),
    params_file: Optional[Path] = typer.Option(None, "--params", help=PARAMS_HELP + " The plant's."),
    controller_params: Optional[Path] = typer.Option(
        None, "--controller-params",
        help="What the controller believes (its nominal parameters); default: the plant's --params."),
    gains: Optional[Path] = typer.Option(None, "--gains", help="Gains file for pd|slc|pid|.m (from design … --out)."),
    gain: Optional[List[str]] = typer.Option(None, "--gain", help=".m only: set GainN, as N=value (repeatable; after --gains)."),
    derivative: str = typer.Option("dirty", "--derivative",
                                   help="pd|slc|pid: dirty (θ, ψ by dirty derivative, σ from the gains) | rates (measured)."),
    x0: Optional[str] = typer.Option(
        None, "--x0", help="Initial state φ,θ,ψ,φ̇,θ̇,ψ̇ in degrees and degrees/s (default all 0)."
    ),
    theta_ref: str = typer.Option("0", "--theta-ref", help="Pitch reference (degrees, syntax below)."),
    psi_ref: str = typer.Option("0", "--psi-ref", help="Yaw reference (degrees, syntax below)."),
    duration: float = typer.Option(10.0, "--duration", help="Simulated time (s)."),
    ts: float = typer.Option(0.01, "--ts", help="Loop period (s); the hardware default is 0.01."),
    substeps: int = typer.Option(1, "--substeps", help="RK4 steps per loop period."),
    noise: Optional[str] = typer.Option(None, "--noise", help="Encoder noise σ as ANGLE,RATE in degrees and degrees/s (default none)."),
    seed: int = typer.Option(0, "--seed", help="Seed of the sensor noise (encoders and the IMU's gyros)."),
    out: Optional[Path] = typer.Option(None, "--out", "-o", help="Write the run as CSV (SI units)."),
    plot: Optional[Path] = typer.Option(None, "--plot", help="Write a PNG of angles and PWM."),
    animate: Optional[Path] = typer.Option(
        None, "--animate",
        help="Also write the 3D animation (.gif or .mp4, 800×600, with the PWM/F/τ inset)."),
    inset: bool = typer.Option(
        True, "--inset/--no-inset",
        help="--animate: the PWM (u_l, u_r, limits [0, 100]) and F, τ over time with a moving "
             "cursor under the whirlybird."),
    as_json: bool = typer.Option(False, "--json", help="Print the summary as one JSON object."),
    dynamics: Optional[Path] = typer.Option(
        None, "--dynamics",
        help="Your own dynamics.py (Lab 3's f(state, pwm, params), or Lab 2's f(state, force, "
             "torque, params) with --model simplified): fly it, in the grader's sandbox, beside "
             "the reference plant under the same controller; prints and --plot shows the difference."),
    no_stops: bool = typer.Option(
        False, "--no-stops",
        help="Lift the mechanical stops. By default the plant has the machine's stops that every "
             f"bundled rubric flies ({_MACHINE}: the head rests on the table), unless "
             "--params gives its own [stops]."),
) -> None:
    from wblab.controllers.registry import make_controller
    from wblab.params import load_params
    from wblab.signals import parse_signal
    from wblab.sim import simulate as run
    from wblab.summary import summarize

    positive(duration, "--duration")
    positive(ts, "--ts")
    th_sig, psi_sig = parse_signal(theta_ref, "--theta-ref"), parse_signal(psi_ref, "--psi-ref")
    spec = _noise(noise)
    from wblab.params import with_machine_stops, without_stops

    p = load_params(params_file)
    p = without_stops(p) if no_stops else with_machine_stops(p)
    _reachable(th_sig, theta_ref, duration, p)
    p_ctrl = load_params(controller_params) if controller_params else p
    from wblab.controllers.registry import parse_gain_overrides

    ctrl, name = make_controller(controller, p_ctrl, ts, gains, derivative,
                                 parse_gain_overrides(list(gain or [])))
    unset = getattr(ctrl, "unset_gains", [])
    if unset:
        from wblab.cli.common import warning_line

        warning_line(f"{controller} reads {', '.join(unset)} but no --gains or --gain set "
                     f"{'it' if len(unset) == 1 else 'them'}: 0 is used")
    flight = dict(duration=duration, ts=ts, x0=parse_x0(x0), theta_ref=th_sig, psi_ref=psi_sig,
                  model=model, substeps=substeps, name=name, noise=spec, seed=seed)
    from wblab.cli.common import progress_bar

    periods = duration / ts
    # A bar only where one is worth having: about 2 s of flight or more (≈ 12 µs per period here,
    # and about 0.3 ms per period for a student's model, which crosses to its sandbox each stage).
    with progress_bar("flying", enabled=periods * substeps > 150_000) as bar:
        traj = run(ctrl, p, progress=bar, **flight)
    yours = None
    if dynamics is not None:
        from wblab.grade.models.calls import open_student_file, student_plant

        with open_student_file(dynamics, f"dynamics:{model}", (f"f_{model}",), p, "--dynamics") as session:
            plant = student_plant(session, model, p, substeps, "--dynamics")
            again, _ = make_controller(controller, p_ctrl, ts, gains, derivative,
                                       parse_gain_overrides(list(gain or [])))
            with progress_bar("flying your model", enabled=periods * substeps > 6_000) as bar:
                yours = run(again, p, plant=plant, progress=bar, **flight)
    if out:
        traj.write_csv(out)
    if plot:
        from wblab.viz.plots import plot_comparison, plot_trajectory

        if yours is not None:
            plot_comparison(traj, yours, plot, f"your model ({dynamics.name}) beside the reference")
        else:
            plot_trajectory(traj, plot)
    if animate:
        from wblab.cli.animate_cmd import write_animation

        write_animation(traj, animate, p, inset=inset)
    summary = summarize(traj, th_sig, psi_sig)
    if yours is not None:
        summary["your_model"] = _difference(traj, yours, dynamics)
    if as_json:
        print_json(summary)
        return
    _print_summary(summary, out, plot, animate, free_pitch=p.stop_theta is None)
    if yours is not None:
        _print_difference(summary["your_model"])


def _difference(ref, yours, path: Path) -> dict:
    """The largest difference of each angle between the student's model and the reference, and
    when it happened (the same controller, references and initial state flew both)."""
    import numpy as np

    out = {"file": str(path), "largest_difference_deg": {}, "at_s": {}}
    for i, name in enumerate(("phi", "theta", "psi")):
        d = np.abs(np.degrees(yours.x[:, i] - ref.x[:, i]))
        k = int(np.argmax(d))
        out["largest_difference_deg"][name] = float(d[k])
        out["at_s"][name] = float(ref.t[k])
    return out


def _print_difference(diff: dict) -> None:
    from rich.table import Table

    t = Table(title=f"your model ({diff['file']}) beside the reference: the same controller and references")
    t.add_column("angle")
    t.add_column("largest |yours − reference|", justify="right")
    t.add_column("at", justify="right")
    for name in ("phi", "theta", "psi"):
        t.add_row(_SYMBOL[name], f"{diff['largest_difference_deg'][name]:.4g}°", f"t = {diff['at_s'][name]:.2f} s")
    console().print(t)


def _reachable(sig, text: str, duration: float, p) -> None:
    """Refuse a pitch reference the plant cannot reach: outside its stops, or, without stops,
    at or past the model's ±90° singularity."""
    import math

    from wblab.errors import WblabError
    from wblab.params import unreachable_pitch

    problem = unreachable_pitch(p, *(math.degrees(v) for v in sig.extremes(duration)))
    if problem:
        lifts = " (--no-stops lifts them)" if p.stop_theta is not None else ""
        raise WblabError(f"--theta-ref {text}: {problem}{lifts}")


def _noise(text: str | None):
    import math

    from wblab.cli.common import parse_numbers
    from wblab.errors import WblabError
    from wblab.sensors import SensorSpec

    if text is None:
        return None
    angle, rate = parse_numbers(text, 2, "--noise", "σ of angles in °, σ of rates in °/s")
    if angle < 0 or rate < 0:
        raise WblabError(f"--noise: σ cannot be negative, got {text!r}")
    return SensorSpec(math.radians(angle), math.radians(rate))


def _metrics_table(c, edges: list[dict], name: str) -> None:
    from rich.table import Table

    def f(v, fmt):
        return "not reached" if v is None else format(v, fmt)

    t = Table(title=f"{name} steps (metrics vs. the commanded value)")
    for col in ("t (s)", "step (deg)", "rise 10–90 % (s)", "overshoot (%)", "ζ from OS",
                "settling 2 % (s)", "ss error (deg)"):
        t.add_column(col, justify="right")
    for m in edges:
        arrived = m["rise_time"] is not None
        shape = f if arrived else (lambda v, fmt: "not measured")  # the grader's arrival rule
        zeta = "≥ 1" if m["zeta_bound"] else shape(m["zeta"], ".3f")
        sse = m["steady_state_error"]
        t.add_row(f"{m['step_time']:.2f}", f"{m['step']:+.2f}",
                  f(m["rise_time"], ".3f"), shape(m["overshoot_pct"], ".2f"), zeta,
                  f(m["settling_time"], ".3f"), f(sse, "+.3f"))
    c.print(t)


def _print_summary(s: dict, out: Path | None, plot: Path | None, animate: Path | None = None,
                   free_pitch: bool = False) -> None:
    from rich.table import Table

    c = console()
    t = Table(title=f"{s['controller']} on the {s['model']} model, {s['duration']:g} s at "
                    f"{1 / s['ts']:g} Hz")
    t.add_column("")
    for name in ("φ", "θ", "ψ"):
        t.add_column(name, justify="right")
    t.add_row("final angle (deg)", *(f"{v:.3f}" for v in s["final_deg"][:3]))
    t.add_row("final rate (deg/s)", *(f"{v:.3f}" for v in s["final_deg"][3:]))
    t.add_row("largest |angle| (deg)", *(f"{v:.3f}" for v in s["max_abs_deg"]))
    c.print(t)
    c.print(f"PWM clipped in {100 * s['clipped_fraction']:.1f} % of loop periods; "
            f"mean PWM (u_l, u_r) = ({s['mean_pwm'][0]:.2f}, {s['mean_pwm'][1]:.2f})")
    if s["pitch_near_singular"] and free_pitch:
        c.print("[yellow]warning:[/] |pitch| went past 85°, close to the model's singularity "
                "at ±90°; the real head stops first (simulate flies its stops unless --no-stops).")
    for axis, name in (("theta", "pitch"), ("psi", "yaw")):
        edges = s["steps"][axis]
        if edges:
            _metrics_table(c, edges, name)
    for path, what in ((out, "trajectory"), (plot, "plot"), (animate, "animation")):
        if path:
            c.print(f"wrote {what}: {path}")
