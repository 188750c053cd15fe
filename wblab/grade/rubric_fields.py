"""The validators every rubric table is read with, so that each mistake is one line naming the
file and the key (``rubric.toml: scenario[0].duration: expected a positive number``). Shared by
the controller rubrics (:mod:`wblab.grade.rubric`) and the labs 1–4 rubrics
(:mod:`wblab.grade.models.schema`)."""

from __future__ import annotations

import math
from pathlib import Path
from typing import Any

from wblab.errors import WblabError
from wblab.params import Params, load_params


class Where:
    """Builds 'file: key: message' lines."""

    def __init__(self, path: Path) -> None:
        self.path = path

    def err(self, key: str, msg: str) -> WblabError:
        return WblabError(f"{self.path}: {key}: {msg}")


def number(w: Where, key: str, v: Any, *, positive: bool = False, min_value: float | None = None) -> float:
    if isinstance(v, bool) or not isinstance(v, (int, float)) or not math.isfinite(v):
        raise w.err(key, f"expected a finite number, got {v!r}")
    if positive and not v > 0:
        raise w.err(key, f"expected a positive number, got {v!r}")
    if min_value is not None and v < min_value:
        raise w.err(key, f"expected a number ≥ {min_value:g}, got {v!r}")
    return float(v)


def string(w: Where, key: str, v: Any, choices: tuple[str, ...] | None = None) -> str:
    if not isinstance(v, str) or not v.strip():
        raise w.err(key, f"expected a non-empty string, got {v!r}")
    if choices and v not in choices:
        raise w.err(key, f"expected one of {', '.join(choices)}, got {v!r}")
    return v


def table(w: Where, key: str, v: Any) -> dict:
    if not isinstance(v, dict):
        raise w.err(key, f"expected a table, got {type(v).__name__}")
    return v


def no_unknown(w: Where, key: str, table: dict, allowed: set[str]) -> None:
    extra = sorted(set(table) - allowed)
    if extra:
        raise w.err(f"{key}.{extra[0]}" if key else extra[0],
                    f"unknown key; expected one of {', '.join(sorted(allowed))}")


def requires(w: Where, key: str, v: Any) -> tuple[str, ...]:
    """A check's ``requires``: one check name or a list of them (of the same scenario)."""
    if isinstance(v, str):
        v = [v]
    if not isinstance(v, list) or not all(isinstance(r, str) for r in v):
        raise w.err(key, "expected a list of check names of the same scenario")
    return tuple(v)


def params_file(w: Where, key: str, v: Any) -> Params:
    rel = string(w, key, v)
    target = (w.path.parent / rel).resolve()
    try:
        return load_params(target)
    except WblabError as exc:
        raise w.err(key, str(exc)) from None


def named_scenarios(w: Where, items, parse, what: str = "") -> dict:
    """``[[scenario]]`` tables parsed by ``parse(i, table)``, by their unique names (at least one)."""
    if not isinstance(items, list) or not items:
        raise w.err("scenario", f"expected at least one [[scenario]]{what}")
    out: dict = {}
    for i, t in enumerate(items):
        s = parse(i, t)
        if s.name in out:
            raise w.err(f"scenario[{i}].name", f"duplicate scenario name {s.name!r}")
        out[s.name] = s
    return out


def unique_checks(w: Where, items, parse) -> tuple:
    """``[[check]]`` tables parsed by ``parse(i, table)``, unique by (scenario, name), at least one."""
    if not isinstance(items, list) or not items:
        raise w.err("check", "expected at least one [[check]]")
    checks, seen = [], set()
    for i, t in enumerate(items):
        c = parse(i, t)
        if (c.scenario, c.name) in seen:
            raise w.err(f"check[{i}].name", f"duplicate check {c.name!r} in scenario {c.scenario!r}")
        seen.add((c.scenario, c.name))
        checks.append(c)
    return tuple(checks)
