"""``wblab export mathscript``: the Lab 7 PID controller as MathScript text for the hardware."""

from __future__ import annotations

from pathlib import Path
from typing import Optional

import typer

from wblab.cli.common import console, friendly
from wblab.cli.params_cmd import PARAMS_HELP


def register(app: typer.Typer) -> None:
    sub = typer.Typer(help="Lab 7: the PID controller as MathScript text for the hardware.", no_args_is_help=True)
    sub.command("mathscript")(mathscript)
    app.add_typer(sub, name="export")


@friendly
def mathscript(
    gains: Optional[Path] = typer.Option(None, "--gains", help="Gains file from design pid (default: design pid's defaults)."),
    out: Path = typer.Option(Path("whirlybird_ctrl.m"), "--out", "-o", help="The .m file to write."),
    inline_gains: bool = typer.Option(False, "--inline-gains", help="Write the numbers in instead of reading Gain1..Gain9."),
    derivative: str = typer.Option("dirty", "--derivative", help="dirty (θ, ψ by dirty derivative) | rates (PitchRate, YawRate)."),
    radians: bool = typer.Option(False, "--radians", help="Set points typed in radians (default: degrees)."),
    params_file: Optional[Path] = typer.Option(None, "--params", help=PARAMS_HELP),
) -> None:
    """Write the Lab 7 PID controller for LabVIEW's MathScript node (guide §7.2, Appendix B)."""
    from wblab.design.gains import load_gains
    from wblab.design.presets import default_gains
    from wblab.errors import WblabError
    from wblab.mathscript.exporter import export_pid, gain_slots
    from wblab.params import load_params

    if derivative not in ("dirty", "rates"):
        raise WblabError(f"--derivative: expected dirty or rates, got {derivative!r}")
    p = load_params(params_file)
    g = load_gains(gains)[0] if gains else default_gains("pid", p)
    text = export_pid(p, g, derivative=derivative, inline_gains=inline_gains,
                      setpoints="radians" if radians else "degrees",
                      source=str(gains) if gains else "design pid defaults")
    try:
        out.parent.mkdir(parents=True, exist_ok=True)
        out.write_text(text)
    except OSError as exc:
        raise WblabError(f"{out}: cannot write ({exc})") from None
    c = console()
    c.print(f"wrote {out} ({len(text.splitlines())} lines)")
    if not inline_gains:
        c.print("type these into the front panel:")
        for i, v in enumerate(gain_slots(g), start=1):
            c.print(f"  Gain{i} = {v:.6g}")
