"""How long a GIF frame of `wblab animate` takes, against a naive baseline in the same run.

The library moves each part's artist in place (guide §1.4, Lab 1 hint 2); the baseline builds the
whole figure and scene again for every frame, as a first animation often does. Both encode the
same GIF the same way, so the difference is the cost of rebuilding.

    python bench/bench_animate.py                  # 20 s at 20 fps: 401 frames each way
    python bench/bench_animate.py --baseline-frames 100
"""

from __future__ import annotations

import argparse
import tempfile
import time
from pathlib import Path

import numpy as np

from wblab.params import Params
from wblab.trajectory import Trajectory
from wblab.viz import animate


def sample_run(seconds: float, ts: float = 0.01) -> Trajectory:
    """A lively 20 s run at the loop rate: roll, pitch and yaw all moving, references stepping."""
    t = np.arange(int(round(seconds / ts)) + 1) * ts
    x = np.zeros((len(t), 6))
    x[:, 0] = np.radians(25) * np.sin(1.3 * t)
    x[:, 1] = np.radians(15) * np.sin(0.7 * t)
    x[:, 2] = np.radians(60) * np.sin(0.25 * t)
    ref = np.column_stack([np.radians(10) * np.sign(np.sin(0.5 * t)), np.radians(30) * (t > 5)])
    return Trajectory(t=t, x=x, u=np.full((len(t), 2), 48.0), ref=ref)


def naive_gif(traj: Trajectory, path: Path, params: Params, fps: float, limit: int) -> int:
    """The baseline: a new figure and scene per frame, then the same GIF encoding as the library."""
    gif = animate.GifFrames(fps)
    indices = animate.frame_indices(traj.t, fps)[:limit]
    for i in indices:
        scene, panel = animate.movie_scene(traj, params, inset=True)  # the library's frame
        scene.update(*traj.x[i, :3], t=traj.t[i], ref=tuple(traj.ref[i]))
        panel.update(traj.t[i])
        gif.grab(scene.fig)
    gif.save(path)
    return len(indices)


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--seconds", type=float, default=20.0)
    ap.add_argument("--fps", type=float, default=20.0)
    ap.add_argument("--baseline-frames", type=int, default=None,
                    help="frames for the naive baseline (default: all of them)")
    args = ap.parse_args()
    params, traj = Params(), sample_run(args.seconds)
    with tempfile.TemporaryDirectory() as tmp:
        out = Path(tmp)
        t0 = time.perf_counter()
        n = animate.animate_trajectory(traj, out / "in_place.gif", params, fps=args.fps)
        in_place = (time.perf_counter() - t0) / n
        limit = args.baseline_frames or n
        t0 = time.perf_counter()
        m = naive_gif(traj, out / "naive.gif", params, args.fps, limit)
        naive = (time.perf_counter() - t0) / m
        size = (out / "in_place.gif").stat().st_size
    w, h = (round(v * animate.MOVIE_DPI) for v in animate.MOVIE_SIZE)
    print(f"{args.seconds:g} s run at {args.fps:g} fps, {w}x{h} GIF with the inset ({size / 1e6:.1f} MB)")
    print(f"in place (wblab.viz.animate): {n:4d} frames, {1e3 * in_place:6.1f} ms/frame")
    print(f"naive rebuild per frame:      {m:4d} frames, {1e3 * naive:6.1f} ms/frame")
    print(f"speed-up: {naive / in_place:.1f}x")


if __name__ == "__main__":
    main()
