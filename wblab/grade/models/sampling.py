"""Where a student's function is evaluated: deterministic draws from a rubric's ranges, plus the
corners of those ranges.

The draws come from the rubric's seed and the scenario's name only (never the student), so every
submission meets the same inputs and a regrade gives the same numbers. The corners are there on
purpose: every variable at an extreme at once is where the typical mistakes show (large roll and
pitch together, every rate non-zero, both motors saturated), and a uniform draw rarely lands
there.
"""

from __future__ import annotations

import hashlib
import itertools

import numpy as np

MAX_CORNER_AXES = 10  # 2**10 = 1024 corners: beyond that a rubric should fix some variables


def sample_seed(rubric_seed: int, scenario: str) -> int:
    """The seed of a scenario's draws, from the rubric alone (as ``engine.scenario_seed``)."""
    h = hashlib.sha256(f"samples\0{rubric_seed}\0{scenario}".encode()).digest()
    return int.from_bytes(h[:8], "little")


def draw(seed: int, ranges: list[tuple[float, float]], n: int, corners: bool) -> np.ndarray:
    """``n`` uniform draws inside the box ``ranges`` (one (low, high) per column; low == high fixes
    that column), then, if ``corners``, every corner of the box over the columns that vary.

    Returns an (n + corners, len(ranges)) array; rows are in a fixed order for a fixed seed.
    """
    lo = np.array([r[0] for r in ranges], dtype=float)
    hi = np.array([r[1] for r in ranges], dtype=float)
    rng = np.random.Generator(np.random.PCG64(seed))
    rows = lo + (hi - lo) * rng.random((n, len(ranges)))
    if not corners:
        return rows
    varying = [i for i in range(len(ranges)) if hi[i] > lo[i]]
    if len(varying) > MAX_CORNER_AXES:
        raise ValueError(f"{len(varying)} varying inputs have 2**{len(varying)} corners; "
                         f"at most {MAX_CORNER_AXES} may vary when corners are asked for")
    out = [rows]
    for signs in itertools.product((0, 1), repeat=len(varying)):
        c = lo.copy()
        for i, s in zip(varying, signs):
            c[i] = hi[i] if s else lo[i]
        out.append(c[None, :])
    return np.vstack(out)
