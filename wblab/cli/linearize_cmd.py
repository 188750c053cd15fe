"""``wblab linearize``: Lab 4's design models beside the full plant's numerical Jacobian."""

from __future__ import annotations

import math
from pathlib import Path
from typing import Optional

import typer

from wblab.cli.common import console, equilibrium_pitch, friendly, print_json
from wblab.cli.params_cmd import PARAMS_HELP


def register(app: typer.Typer) -> None:
    app.command("linearize")(linearize)


@friendly
def linearize(
    theta_e: float = typer.Option(0.0, "--theta-e", help="Equilibrium pitch (degrees)."),
    params_file: Optional[Path] = typer.Option(None, "--params", help=PARAMS_HELP),
    as_json: bool = typer.Option(False, "--json", help="Print one JSON object."),
) -> None:
    """Lab 4: design models beside the full plant's numerical Jacobian.

    The longitudinal and lateral models (eqs. 4.4–4.5, 4.10–4.12), their transfer functions, and
    the full model's Jacobian at the same equilibrium (state φ, θ, ψ, φ̇, θ̇, ψ̇; inputs F, τ)."""
    from wblab.design_models import linearize as lin_fn
    from wblab.design_models import transfer_functions
    from wblab.params import load_params

    equilibrium_pitch(theta_e)
    p = load_params(params_file)
    lin = lin_fn(p, math.radians(theta_e))
    tfs = transfer_functions(lin)
    if as_json:
        print_json({
            "theta_e_deg": theta_e, "F_e": lin.F_e,
            "A_lon": lin.lon.A, "B_lon": lin.lon.B, "C_lon": lin.lon.C,
            "A_lat": lin.lat.A, "B_lat": lin.lat.B, "C_lat": lin.lat.C,
            "A_full": lin.A_full, "B_full": lin.B_full,
            "full_states": ["phi", "theta", "psi", "phi_dot", "theta_dot", "psi_dot"],
            "full_inputs": ["F", "tau"],
            "max_difference": lin.max_difference, "max_coupling": lin.max_coupling,
            "transfer_functions": {k: _tf_dict(v) for k, v in tfs.items()},
        })
        return
    c = console()
    c.print(f"Equilibrium at θ_e = {theta_e:g}°: F_e = {lin.F_e:.5g} N "
            f"({lin.F_e / (2 * p.km):.4g} PWM per motor)")
    c.print(_matrix_text("A_lon", lin.lon.A), _matrix_text("B_lon", lin.lon.B),
            _matrix_text("C_lon", lin.lon.C), sep="\n")
    c.print(_matrix_text("A_lat", lin.lat.A), _matrix_text("B_lat", lin.lat.B),
            _matrix_text("C_lat", lin.lat.C), sep="\n")
    for name, tf in tfs.items():
        c.print(f"{name} = {_tf_text(tf)}")
    c.print(_matrix_text("A_full (numerical Jacobian)", lin.A_full))
    c.print(_matrix_text("B_full (columns F, τ)", lin.B_full))
    c.print(f"largest |design model − Jacobian| over the entries the design models keep: "
            f"{lin.max_difference:.3g}")
    c.print(f"largest Jacobian entry the decoupled models leave out (coupling): {lin.max_coupling:.3g}")
    if theta_e != 0:
        c.print("note: the lateral design model assumes θ = 0 (guide §4.2), so away from level "
                "it differs from the Jacobian by design.")


def _matrix_text(name: str, m) -> str:
    rows = ["  [" + ", ".join(f"{v: .5g}" for v in row) + "]" for row in m]
    return f"{name} =\n" + "\n".join(rows)


def _tf_dict(tf) -> dict:
    return {"num": [float(v) for v in tf.num], "den": [float(v) for v in tf.den]}


def _poly_text(c) -> str:
    n = len(c) - 1
    terms = []
    for i, v in enumerate(c):
        if abs(v) < 1e-12:
            continue
        k = n - i
        s = "" if k == 0 else "s" if k == 1 else f"s^{k}"
        terms.append(f"{v:.5g}{('·' + s) if s else ''}" if (abs(v - 1) > 1e-12 or not s) else s)
    return (" + ".join(terms) or "0").replace("+ -", "− ")


def _tf_text(tf) -> str:
    d = _tf_dict(tf)
    return f"({_poly_text(d['num'])}) / ({_poly_text(d['den'])})"
