"""``wblab design pd|slc|pid``: gains for labs 5, 6 and 7, what they predict, and a gains file."""

from __future__ import annotations

import math
from pathlib import Path
from typing import Optional

import typer

from wblab.cli.common import console, friendly, print_json
from wblab.cli.params_cmd import PARAMS_HELP

LIMITS_HELP = ("guide: the guide's Lab 6 bounds (default); exact: also no motor below 0 PWM, "
               "d·min(F_e, 200k_m − F_e) (the guide's torque bound ignores that).")
OUT_HELP = "Write a gains file (TOML) that simulate, the controllers and export read."


def register(app: typer.Typer) -> None:
    sub = typer.Typer(help="Labs 5–7: choose gains — pd (Lab 5), slc (Lab 6), pid (Lab 7).",
                      no_args_is_help=True)
    sub.command("pd")(pd)
    sub.command("slc")(slc)
    sub.command("pid")(pid)
    app.add_typer(sub, name="design")


def _slc_options():
    """The Lab 6 options shared by ``slc`` and ``pid`` (degrees at the edge)."""
    return dict(
        a_theta=typer.Option(30.0, "--a-theta", help="Pitch step A_θ the force just saturates at (°)."),
        zeta_theta=typer.Option(0.707, "--zeta-theta", help="Pitch damping ratio ζ_θ."),
        a_phi=typer.Option(30.0, "--a-phi", help="Roll step A_φ (°); also the yaw loop's roll-command limit."),
        zeta_phi=typer.Option(0.707, "--zeta-phi", help="Roll damping ratio ζ_φ."),
        a_psi=typer.Option(50.0, "--a-psi", help="Yaw step A_ψ (°)."),
        zeta_psi=typer.Option(0.707, "--zeta-psi", help="Yaw damping ratio ζ_ψ."),
        limits=typer.Option("guide", "--limits", help=LIMITS_HELP),
        min_separation=typer.Option(5.0, "--min-separation", help="Warn when ω_n,φ/ω_n,ψ is below this."),
        verify=typer.Option(False, "--verify", help="Fly the guide's scenarios: predicted vs. linear model vs. nonlinear plant."),
        params_file=typer.Option(None, "--params", help=PARAMS_HELP),
        as_json=typer.Option(False, "--json", help="Print one JSON object."),
        out=typer.Option(None, "--out", "-o", help=OUT_HELP),
    )


_O = _slc_options()


def _slc_design(p, a_theta, zeta_theta, a_phi, zeta_phi, a_psi, zeta_psi, limits, min_separation):
    from wblab.design.slc import design_slc
    from wblab.errors import WblabError

    if limits not in ("guide", "exact"):
        raise WblabError(f"--limits: expected 'guide' or 'exact', got {limits!r}")
    for v, flag in ((a_theta, "--a-theta"), (a_phi, "--a-phi"), (a_psi, "--a-psi")):
        if not (math.isfinite(v) and v > 0):
            raise WblabError(f"{flag}: expected a positive step in degrees, got {v:g}")
    return design_slc(p, math.radians(a_theta), zeta_theta, math.radians(a_phi), zeta_phi,
                      math.radians(a_psi), zeta_psi, limits, min_separation)


def _design_inputs(method: str, **kw) -> dict:
    return {"method": method, **{k: v for k, v in kw.items() if v is not None}}


def _slc_inputs(a_theta, zeta_theta, a_phi, zeta_phi, a_psi, zeta_psi, limits) -> dict:
    """The Lab 6 flags as the gains file's [design] table records them (degrees)."""
    return dict(a_theta_deg=a_theta, zeta_theta=zeta_theta, a_phi_deg=a_phi, zeta_phi=zeta_phi,
                a_psi_deg=a_psi, zeta_psi=zeta_psi, limits=limits)


@friendly
def pd(
    wn: Optional[float] = typer.Option(None, "--wn", help="Natural frequency ω_n (rad/s)."),
    tr: Optional[float] = typer.Option(None, "--tr", help="Rise time 10–90 % (s); default 0.8 when --wn is not given."),
    zeta: float = typer.Option(0.707, "--zeta", help="Damping ratio ζ."),
    loop: str = typer.Option("pitch", "--loop", help="pitch (b_θ) | roll (b_φ) | yaw (b_ψ via the inner loop)."),
    amplitude: float = typer.Option(30.0, "--amplitude", help="Largest step the loop must take without saturating (°); Lab 5's ±15° square wave steps by 30°."),
    limits: str = typer.Option("guide", "--limits", help=LIMITS_HELP),
    verify: bool = _O["verify"], params_file: Optional[Path] = _O["params_file"],
    as_json: bool = _O["as_json"], out: Optional[Path] = _O["out"],
) -> None:
    """Lab 5: PD on b/s² with feedback linearization, k_P = ω_n²/b, k_D = 2ζω_n/b."""
    from wblab.design.gains import write_gains
    from wblab.design.loops import pd_from_wn, require_positive, wn_for_rise_time
    from wblab.design.presets import PD_DEFAULTS, gains_from_designs, slc_design
    from wblab.design.report import SUFFIX, loop_entries, slc_entries
    from wblab.errors import WblabError
    from wblab.params import load_params

    if loop not in SUFFIX:
        raise WblabError(f"--loop: expected pitch, roll or yaw, got {loop!r}")
    if wn is not None and tr is not None:
        raise WblabError("--wn and --tr both given: choose one (ω_n follows from the rise time)")
    require_positive(zeta, "--zeta")
    require_positive(amplitude, "--amplitude")
    p = load_params(params_file)
    slc = slc_design(p, limits=limits)
    if wn is None:
        wn = wn_for_rise_time(tr if tr is not None else PD_DEFAULTS["tr"], zeta)
    b = {"pitch": p.b_theta, "roll": p.b_phi, "yaw": slc.yaw.b}[loop]
    design = pd_from_wn(loop, b, wn, zeta)
    u_max = {"pitch": slc.force_limit, "roll": slc.torque_limit, "yaw": slc.phi_max}[loop]
    unit = {"pitch": "N of F̃", "roll": "N·m of τ", "yaw": "rad of roll command"}[loop]
    a = math.radians(amplitude)
    if design.kp * a > u_max * (1 + 1e-9):
        wn_max = math.sqrt(b * u_max / a)
        tr_min = wn_for_rise_time(1.0, zeta) / wn_max
        raise WblabError(
            f"unreachable spec: a {amplitude:g}° {loop} step needs {design.kp * a:.3g} {unit}, "
            f"above the {limits} limit {u_max:.3g}; choose --wn ≤ {wn_max:.3g} "
            f"(--tr ≥ {tr_min:.3g} s) or a smaller --amplitude"
        )
    loops = {"pitch": slc.pitch, "roll": slc.roll, "yaw": slc.yaw, loop: design}
    gains = gains_from_designs(slc, loops["pitch"]).replace(
        kp_phi=loops["roll"].kp, kd_phi=loops["roll"].kd, kp_psi=loops["yaw"].kp,
        kd_psi=loops["yaw"].kd)
    result = {**slc_entries(slc), **loop_entries(design), "designed_loop": loop,
              "other_loops": "Lab 6 defaults (design slc)", "limits": limits}
    result.pop("warnings")
    result["tr_rule"] = 2.2 / design.wn
    if verify and loop == "pitch":
        result["verify"] = _verify("pd", p, gains, {"pitch": design})
    elif verify:
        raise WblabError("--verify: the guide's Lab 5 scenario exercises the pitch loop only")
    if out:
        write_gains(out, gains, _design_inputs("pd", loop=loop, wn=wn, zeta=zeta, tr=tr,
                                               amplitude_deg=amplitude, limits=limits))
    if as_json:
        print_json(result)
        return
    c = console()
    _loop_table(c, [design], f"PD design, {loop} loop (Lab 5)")
    s = SUFFIX[loop]
    sym = {"theta": "θ", "phi": "φ", "psi": "ψ"}[s]
    c.print(f"closed loop  {sym}/{sym}_c = {design.b * design.kp:.5g} / "
            f"(s² + {design.b * design.kd:.5g} s + {design.b * design.kp:.5g})")
    c.print(f"characteristic polynomial  Δ_cl(s) = s² + {design.b * design.kd:.5g} s + "
            f"{design.b * design.kp:.5g}")
    c.print("poles  " + ", ".join(_complex(z) for z in design.poles))
    c.print(f"rise-time rule 2.2/ω_n = {2.2 / design.wn:.3f} s; predicted overshoot "
            f"{result[f'overshoot_{s}']:.2f} %")
    c.print(f"other loops in the gains file: {result['other_loops']}")
    _verify_table(c, result.get("verify"))
    if out:
        c.print(f"wrote gains: {out}")


@friendly
def slc(
    a_theta: float = _O["a_theta"], zeta_theta: float = _O["zeta_theta"],
    a_phi: float = _O["a_phi"], zeta_phi: float = _O["zeta_phi"],
    a_psi: float = _O["a_psi"], zeta_psi: float = _O["zeta_psi"],
    limits: str = _O["limits"], min_separation: float = _O["min_separation"],
    verify: bool = _O["verify"], params_file: Optional[Path] = _O["params_file"],
    as_json: bool = _O["as_json"], out: Optional[Path] = _O["out"],
) -> None:
    """Lab 6: saturation-limited gains by successive loop closure (pitch; roll inner, yaw outer)."""
    from wblab.design.gains import write_gains
    from wblab.design.presets import gains_from_designs
    from wblab.design.report import slc_entries
    from wblab.params import load_params

    p = load_params(params_file)
    d = _slc_design(p, a_theta, zeta_theta, a_phi, zeta_phi, a_psi, zeta_psi, limits, min_separation)
    result = slc_entries(d)
    gains = gains_from_designs(d)
    if verify:
        result["verify"] = _verify("slc", p, gains, {"pitch": d.pitch, "yaw": d.yaw})
    if out:
        write_gains(out, gains, _design_inputs(
            "slc", **_slc_inputs(a_theta, zeta_theta, a_phi, zeta_phi, a_psi, zeta_psi, limits)))
    if as_json:
        print_json(result)
        return
    c = console()
    _slc_report(c, d, result, "Successive loop closure (Lab 6)")
    _verify_table(c, result.get("verify"))
    if out:
        c.print(f"wrote gains: {out}")


@friendly
def pid(
    a_theta: float = _O["a_theta"], zeta_theta: float = _O["zeta_theta"],
    a_phi: float = _O["a_phi"], zeta_phi: float = _O["zeta_phi"],
    a_psi: float = _O["a_psi"], zeta_psi: float = _O["zeta_psi"],
    limits: str = _O["limits"], min_separation: float = _O["min_separation"],
    ki_theta: Optional[float] = typer.Option(None, "--ki-theta", help="Pitch integral gain (else chosen)."),
    ki_psi: Optional[float] = typer.Option(None, "--ki-psi", help="Yaw integral gain (else chosen)."),
    zeta_floor: float = typer.Option(0.6, "--zeta-floor", help="Smallest damping ratio any closed-loop pole may have."),
    max_overshoot: float = typer.Option(10.0, "--max-overshoot", help="Largest overshoot (%) of the closed-loop step, eq. 7.1."),
    max_settling: Optional[float] = typer.Option(None, "--max-settling", help="Also: largest 2 % settling time (s) of that step.", show_default=False),
    plot: Optional[Path] = typer.Option(None, "--plot", help="Draw both root loci (PNG) with the chosen gains."),
    verify: bool = _O["verify"], params_file: Optional[Path] = _O["params_file"],
    as_json: bool = _O["as_json"], out: Optional[Path] = _O["out"],
) -> None:
    """Lab 7: the Lab 6 gains plus integrators on pitch and yaw, chosen on the root locus of
    1 + k_I·b/(s(s² + b k_D s + b k_P)) = 0."""
    from wblab.design.gains import write_gains
    from wblab.design.pid import design_pid
    from wblab.design.presets import gains_from_designs
    from wblab.design.report import pid_entries
    from wblab.params import load_params

    p = load_params(params_file)
    d = _slc_design(p, a_theta, zeta_theta, a_phi, zeta_phi, a_psi, zeta_psi, limits, min_separation)
    design = design_pid(d, ki_theta, ki_psi, zeta_floor, max_overshoot, max_settling)
    result = pid_entries(design)
    gains = gains_from_designs(d, ki_theta=design.pitch.ki, ki_psi=design.yaw.ki)
    if verify:
        result["verify"] = _verify("pid", p, gains, {"pitch": design.pitch, "yaw": design.yaw})
    if out:
        write_gains(out, gains, _design_inputs(
            "pid", **_slc_inputs(a_theta, zeta_theta, a_phi, zeta_phi, a_psi, zeta_psi, limits),
            ki_theta=ki_theta, ki_psi=ki_psi, zeta_floor=zeta_floor, max_overshoot=max_overshoot,
            max_settling=max_settling))
    if plot:
        from wblab.viz.rlocus import plot_root_loci

        plot_root_loci(design, plot)
    if as_json:
        print_json(result)
        return
    c = console()
    _slc_report(c, d, result, "PID by successive loop closure (Lab 7)")
    # The guide's closed loops: eq. 7.1 for pitch, eq. 7.2 for yaw (the roll loop at its DC gain).
    for name, integ, eq in (("pitch", design.pitch, "eq. 7.1"), ("yaw", design.yaw, "eq. 7.2")):
        c.print(f"[bold]{name}[/]: k_I = {integ.ki:.5g}  ({integ.criterion}); closed-loop poles "
                + ", ".join(_complex(z) for z in integ.poles)
                + f"; smallest ζ = {integ.min_damping:.3f}")
        st = integ.step
        if st is not None:
            settle = "never" if st.settling_time is None else f"{st.settling_time:.3g} s"
            # slow_pole is the real pole nearest the origin; a large k_I moves it past the PD
            # pair, which then decays slower: do not call it the slowest there
            decay = max(z.real for z in integ.poles)  # the slowest pole's rate, whichever it is
            slowest = st.slow_pole >= decay - 1e-12 * abs(st.slow_pole)
            tail = ("slowest pole", ": the integrator's tail") if slowest else (
                "real pole", f"; the complex pair decays slower, at {decay:.4g} s⁻¹")
            c.print(f"  {eq}'s step: overshoot {st.overshoot_pct:.4g} %, rise {st.rise_time:.3g} s, "
                    f"2 % settling {settle}; {tail[0]} {st.slow_pole:.4g} s⁻¹ (time constant "
                    f"{st.slow_time_constant:.3g} s{tail[1]})")
        if not integ.stable:
            cross = integ.crossing  # numpy only: no python-control without --plot
            past = (f"; its root locus crosses the jω axis at k_I = {cross[0]:.5g} "
                    f"(ω = {cross[1]:.4g} rad/s)" if cross else "")
            # The verdict is the design model's, as the guide's root locus is; the controller
            # flown adds the dirty derivative (and for yaw the roll loop's lag), which move it.
            moved = "dirty derivative" + (" and roll loop" if name == "yaw" else "")
            c.print(f"[bold red]warning:[/] the {name} loop is unstable at k_I = {integ.ki:.5g} on "
                    f"its design model ({eq}): a closed-loop pole is in the right half-plane{past} "
                    f"(lower the integral gain; the controller's {moved} "
                    f"{'move' if name == 'yaw' else 'moves'} this limit: --verify flies it)")
    _verify_table(c, result.get("verify"))
    for path, what in ((plot, "root loci"), (out, "gains")):
        if path:
            c.print(f"wrote {what}: {path}")


def _verify(kind: str, p, gains, designs: dict) -> list[dict]:
    """Predicted, linear-model and nonlinear-plant step metrics for the guide's scenarios."""
    from dataclasses import asdict

    from wblab.design.verify import compare

    closed = {loop: d.closed_loop() for loop, d in designs.items()}
    predicted = {loop: d.predictions() for loop, d in designs.items()}  # closed forms, exact
    # An unstable design model has no step metrics: its simulated run only grows, and what the
    # metrics read off a finite window of it (645 % "overshoot") is not a prediction.
    stable = {loop: bool(getattr(d, "stable", True)) for loop, d in designs.items()}
    return [{**asdict(cmp), "design_stable": stable[cmp.loop]}
            for cmp in compare(kind, p, gains, closed, predicted)]


def _verify_table(c, rows: list[dict] | None) -> None:
    if not rows:
        return
    from rich.table import Table

    t = Table(title="Predicted, design model, linear cascade, nonlinear plant (same metrics code)")
    for col in ("loop", "scenario", "metric", "predicted", "design model", "linear cascade",
                "nonlinear plant"):
        t.add_column(col, justify="right")
    for r in rows:
        for key, label in (("rise_time", "rise (s)"), ("overshoot_pct", "overshoot (%)")):
            vals = [r[k][key] for k in ("predicted", "linear", "cascade", "nonlinear")]
            cells = ["not reached" if v is None else f"{v:.3f}" for v in vals]
            if not r.get("design_stable", True):  # the prediction and the design model's run
                cells[:2] = ["unstable", "unstable"]
            if not r.get("cascade_stable", True):
                cells[2] = "unstable"
            t.add_row(r["loop"], r["scenario"], label, *cells)
    c.print(t)
    worst = max(max(r["max_pwm_command"] for r in rows), 0)
    least = min(r["min_pwm_command"] for r in rows)
    lateral = any(r["loop"] == "yaw" for r in rows)
    c.print(f"PWM commands on these scenarios stayed in [{least:.1f}, {worst:.1f}]. The design model "
            "is the prediction's own (b/s²" + (", the roll loop as its DC gain" if lateral else "")
            + "); the linear cascade adds the dirty derivative" + (" and the roll loop's dynamics"
                                                                  if lateral else "")
            + "; the plant adds the 10 ms sampling, saturation and the nonlinear dynamics.")


def _complex(z: complex) -> str:
    return f"{z.real:.4g}{'+' if z.imag >= 0 else '−'}{abs(z.imag):.4g}j" if abs(z.imag) > 1e-12 else f"{z.real:.4g}"


def _loop_table(c, loops, title: str) -> None:
    from rich.table import Table

    t = Table(title=title)
    for col in ("loop", "b", "k_P", "k_D", "ω_n (rad/s)", "ζ", "t_r 10–90 % (s)", "overshoot (%)"):
        t.add_column(col, justify="right")
    for lp in loops:
        pred = lp.predictions()
        t.add_row(lp.loop, f"{lp.b:.5g}", f"{lp.kp:.5g}", f"{lp.kd:.5g}", f"{lp.wn:.4g}",
                  f"{lp.zeta:.3f}", f"{pred['rise_time']:.3f}", f"{pred['overshoot_pct']:.2f}")
    c.print(t)


def _slc_report(c, d, result: dict, title: str) -> None:
    _loop_table(c, [d.pitch, d.roll, d.yaw], title)
    c.print(f"limits: {d.limits} (F̃_max = {d.force_limit:.4g} N, τ_max = {d.torque_limit:.4g} N·m)"
            + ("; the guide's τ bound is more than the motors give at F_e (the lower one would "
               "need < 0 PWM), so the controllers saturate τ there — --limits exact designs to "
               "the exact bound" if d.limits == "guide" else ""))
    c.print(f"inner (roll) loop DC gain = {d.inner_dc_gain:.4g}; roll command limited to "
            f"±{math.degrees(d.phi_max):.3g}°")
    c.print(f"bandwidth separation ω_n,φ/ω_n,ψ = {d.separation:.2f} (target ≥ {d.min_separation:g})")
    for w in result["warnings"]:
        c.print(f"[yellow]warning:[/] {w}")
