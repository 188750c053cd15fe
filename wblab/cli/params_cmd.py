"""``wblab params``: Appendix A (or a parameter file) and the derived quantities."""

from __future__ import annotations

import math
from pathlib import Path
from typing import Optional

import typer

from wblab.cli.common import console, friendly, print_json

PARAMS_HELP = "TOML file overriding Appendix A values (SI units; stops in degrees)."
KM_FILE = "params.toml"  # where --km-from-pwm writes, unless -o says otherwise


def register(app: typer.Typer) -> None:
    app.command("params")(params)


@friendly
def params(
    params_file: Optional[Path] = typer.Option(None, "--params", help=PARAMS_HELP),
    as_json: bool = typer.Option(False, "--json", help="Print one JSON object."),
    km_from_pwm: Optional[str] = typer.Option(
        None, "--km-from-pwm", metavar="UL,UR",
        help="Lab 3's balance test (guide §3.3): the PWM pair at which the whirlybird held level. "
             "Prints k_m = (m1ℓ1 − m2ℓ2)g / (ℓ1(u_l + u_r)) with the masses and lengths of --params "
             f"(Appendix A without it) and writes them with that k_m to a parameter file ({KM_FILE} "
             "unless -o) that every --params takes."),
    out: Optional[Path] = typer.Option(
        None, "--out", "-o", help=f"With --km-from-pwm: the parameter file to write (default {KM_FILE}; "
                                  "'-' prints it)."),
    force: bool = typer.Option(False, "--force", help="With --km-from-pwm: overwrite the file if it exists."),
) -> None:
    """Appendix A (or a parameter file) and the derived quantities (F_e, PWM_e, b_θ, b_φ, b_ψ, limits).

    With --km-from-pwm: k_m from the balance test, and a parameter file holding it."""
    from wblab.cli.common import warning_line
    from wblab.errors import WblabError
    from wblab.params import UNITS, hover_problem, load_params

    p = load_params(params_file)
    if km_from_pwm is not None:
        _km_from_pwm(p, km_from_pwm, out, force, as_json)
        return
    if out is not None or force:
        raise WblabError(f"{'-o/--out' if out is not None else '--force'}: only with --km-from-pwm "
                         "(the file it writes); without it, params only prints")
    derived = p.derived()
    problem = hover_problem(p)
    if problem:
        warning_line(problem)
    if as_json:
        out = {**p.values(), **derived, "name": p.name, "source": p.source}
        for axis in ("phi", "theta", "psi"):
            stop = getattr(p, f"stop_{axis}")
            out[f"stop_{axis}"] = list(stop) if stop else None
        print_json(out)
        return
    from rich.table import Table

    t = Table(title=f"Parameters: {p.name}" + ("" if p.source.startswith("built-in") else f" ({p.source})"))
    t.add_column("name")
    t.add_column("value", justify="right")
    t.add_column("unit")
    for k, v in p.values().items():
        t.add_row(k, f"{v:.6g}", UNITS[k])
    d = Table(title="Derived quantities (level flight, θ_e = 0)")
    d.add_column("quantity")
    d.add_column("value", justify="right")
    d.add_column("formula")
    rows = [
        ("F_e (N)", derived["F_e"], "(m1ℓ1 − m2ℓ2) g / ℓ1   [guide Lab 2 prints 1.73 N: a typo]"),
        ("PWM_e per motor", derived["pwm_e"], "F_e / (2 k_m)"),
        ("b_θ", derived["b_theta"], "ℓ1 / (m1ℓ1² + m2ℓ2² + J_y)"),
        ("b_φ", derived["b_phi"], "1 / J_x"),
        ("b_ψ", derived["b_psi"], "ℓ1 F_e / (m1ℓ1² + m2ℓ2² + J_z)"),
        ("F̃_max guide (N)", derived["F_tilde_max_guide"], "200 k_m − F_e"),
        ("F̃_max exact (N)", derived["F_tilde_max_exact"], "min(F_e, 200 k_m − F_e)"),
        ("τ_max guide (N·m)", derived["tau_max_guide"], "d (200 k_m − F_e)"),
        ("τ_max exact (N·m)", derived["tau_max_exact"], "d · min(F_e, 200 k_m − F_e): no motor below 0"),
    ]
    for name, v, formula in rows:
        d.add_row(name, f"{v:.2f}" if name.startswith("PWM") else f"{v:.5g}", formula)
    c = console()
    c.print(t)
    c.print(d)
    from wblab.params import with_machine_stops

    # What simulate and grade fly: the file's own stops, the machine's on every axis it leaves free.
    flown = with_machine_stops(p)
    stops = [f"{a}: [{math.degrees(lo):.1f}°, {math.degrees(hi):.1f}°]"
             for a in ("phi", "theta", "psi") if (s := getattr(flown, f"stop_{a}")) for lo, hi in [s]]
    c.print("Mechanical stops flown by simulate and grade: " + (", ".join(stops) if stops else "none")
            + " (simulate --no-stops lifts them)")


def _km_from_pwm(base, text: str, out: Optional[Path], force: bool, as_json: bool) -> None:
    """``params --km-from-pwm``: k_m from the balance test (guide §3.3), printed and written into
    ``base``'s parameters as a parameter file."""
    import dataclasses

    from wblab.cli.common import parse_numbers, write_new_file
    from wblab.params import km_from_balance, params_toml

    flag = "--km-from-pwm"
    u_l, u_r = parse_numbers(text, 2, flag, "u_l,u_r: the PWM pair that balanced the whirlybird level")
    km = km_from_balance(base, u_l, u_r, where=flag)
    name = base.name + ", k_m from the balance test"
    p = dataclasses.replace(base.with_overrides(km=km), name=name)
    how = f"balance test (guide §3.3): level at u_l = {u_l:g}, u_r = {u_r:g} PWM"
    text_out = params_toml(
        p, header=(f"k_m from the {how}; the other values are {base.source}'s.",),
        notes={"km": f"(m1·l1 − m2·l2)·g / (l1·(u_l + u_r)) with u_l = {u_l:g}, u_r = {u_r:g}"})
    target = out if out is not None else Path(KM_FILE)
    written = write_new_file(target, text_out, force, "parameter file")
    if as_json:
        print_json({"km": km, "u_l": u_l, "u_r": u_r, "written": written})
        return
    if written is None:  # -o -: the file went to stdout, and nothing else may
        return
    c = console()
    c.print(f"k_m = {km:.6g} N/PWM from the {how}")
    c.print(f"  (m1ℓ1 − m2ℓ2)g / (ℓ1(u_l + u_r)) with m1 = {base.m1:g} kg, ℓ1 = {base.l1:g} m, "
            f"m2 = {base.m2:g} kg, ℓ2 = {base.l2:g} m, g = {base.g:g} m/s² ({base.source})")
    c.print(f"wrote {written}: give it to simulate, linearize, design, animate or export as "
            f"--params {written}, or name it in a rubric's controller_params / plant_params")
