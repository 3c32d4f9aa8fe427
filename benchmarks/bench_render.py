"""Rendering figures: frame time for 1000 robots on the warehouse map, GIF and HTML sizes.

Usage: ``python benchmarks/bench_render.py [--robots 1000] [--frames 3000]``.
The run is a synthetic random walk (1 m moves in 2 s with smooth-step speed, 90 degree
turns in 3 s, waits), sampled at 10 Hz, so it has the motion statistics of a real
execution (which matters for the HTML's delta compression).
"""

from __future__ import annotations

import argparse
import tempfile
import time
import warnings
from pathlib import Path

import numpy as np

from mapf_gym.maps.grid import GridMap
from mapf_gym.maps.movingai import read_map
from mapf_gym.render import FrameRenderer, render_frame, save_gif, save_html
from mapf_gym.sim.trajectory import Trajectory

ROOT = Path(__file__).resolve().parents[1]
WAREHOUSE = ROOT.parent / "shared" / "movingai" / "maps" / "warehouse-10-20-10-2-1.map"
STEPS = np.array([[0, -1], [1, 0], [0, 1], [-1, 0]])


def random_walk(grid: GridMap, robots: int, frames: int, seed: int) -> Trajectory:
    """A 10 Hz random-walk trajectory of ``robots`` robots over ``frames`` samples."""
    rng = np.random.default_rng(seed)
    dt, horizon = 0.1, (frames - 1) * 0.1
    times = np.arange(frames) * dt
    starts = grid.free_cells()[rng.choice(grid.num_free, robots, replace=False)]
    pos = np.empty((frames, robots, 2))
    ang = np.empty((frames, robots))
    for i in range(robots):
        cell, head = starts[i].copy(), int(rng.integers(4))
        kt, kx, ky, ka = [0.0], [cell[0] + 0.5], [cell[1] + 0.5], [head * np.pi / 2 - np.pi / 2]
        t = 0.0
        while t < horizon:
            choice = rng.random()
            nxt = cell + STEPS[head]
            if choice < 0.6 and grid.is_free(int(nxt[0]), int(nxt[1])):
                cell, t = nxt, t + 2.0
            elif choice < 0.85:
                head = (head + (1 if rng.random() < 0.5 else -1)) % 4
                t += 3.0
            else:
                t += 2.0
            kt.append(t)
            kx.append(cell[0] + 0.5)
            ky.append(cell[1] + 0.5)
            ka.append(ka[-1] + np.angle(np.exp(1j * (head * np.pi / 2 - np.pi / 2 - ka[-1]))))
        kt_a = np.array(kt)
        seg = np.clip(np.searchsorted(kt_a, times, side="right") - 1, 0, len(kt_a) - 2)
        w = np.clip((times - kt_a[seg]) / (kt_a[seg + 1] - kt_a[seg]), 0, 1)
        w = w * w * (3 - 2 * w)  # smooth start and stop
        for arr, out in (
            (np.array(kx), pos[:, i, 0]),
            (np.array(ky), pos[:, i, 1]),
            (np.array(ka), ang[:, i]),
        ):
            out[:] = arr[seg] + (arr[seg + 1] - arr[seg]) * w
    goals = starts[rng.permutation(robots)]
    finished = times[:, None] >= rng.uniform(0.3, 1.0, robots)[None, :] * horizon
    return Trajectory(times, pos, ang, 0.175, goals, finished)


def timed(fn, repeat: int) -> float:
    """Best-of-``repeat`` wall time of ``fn()``, milliseconds."""
    best = float("inf")
    for _ in range(repeat):
        t0 = time.perf_counter()
        fn()
        best = min(best, time.perf_counter() - t0)
    return best * 1000.0


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__)
    ap.add_argument("--robots", type=int, default=1000)
    ap.add_argument("--frames", type=int, default=3000)
    ap.add_argument("--gif-frames", type=int, default=200)
    ap.add_argument(
        "--jitter",
        type=float,
        default=0.0,
        help="std of Gaussian position noise added to every sample, metres",
    )
    ap.add_argument(
        "--trajectory",
        type=Path,
        default=None,
        help="use a recorded Trajectory .npz (on the warehouse map) instead",
    )
    args = ap.parse_args()
    grid = read_map(WAREHOUSE)
    t0 = time.perf_counter()
    if args.trajectory is not None:
        traj = Trajectory.load(args.trajectory)
        args.robots = traj.num_robots
    else:
        traj = random_walk(grid, args.robots, args.frames, seed=0)
    if args.jitter > 0:
        noise = np.random.default_rng(1).normal(0.0, args.jitter, traj.positions.shape)
        traj = Trajectory(
            traj.times, traj.positions + noise, traj.angles, traj.radius, traj.goals, traj.finished
        )
    print(
        f"synthetic run: {args.robots} robots x {len(traj)} samples "
        f"({time.perf_counter() - t0:.1f} s to build)"
    )
    k = len(traj) // 2
    p, a, f = traj.positions[k], traj.angles[k], traj.finished[k]
    for ppm in (16.0, 8.0):
        r = FrameRenderer(grid, traj.radius, goals=traj.goals, pixels_per_metre=ppm)
        r.render(p, a, f)
        ms = timed(lambda r=r: r.render(p, a, f), 30)
        copy_ms = timed(lambda r=r: r._background(len(p)).copy(), 30)
        print(
            f"FrameRenderer.render ppm={ppm:g} {r.width}x{r.height}: {ms:.2f} ms/frame "
            f"(background copy alone {copy_ms:.2f} ms)"
        )
    ms = timed(lambda: render_frame(grid, p, a, traj.radius, goals=traj.goals, finished=f), 5)
    print(f"render_frame (builds the renderer each call) ppm=16: {ms:.1f} ms")
    with tempfile.TemporaryDirectory() as tmp:
        short = Trajectory(
            traj.times[: args.gif_frames],
            traj.positions[: args.gif_frames],
            traj.angles[: args.gif_frames],
            traj.radius,
            traj.goals,
            traj.finished[: args.gif_frames],
        )
        t0 = time.perf_counter()
        with warnings.catch_warnings():
            warnings.simplefilter("ignore")
            gif = save_gif(short, grid, Path(tmp) / "run.gif", fps=10)
        print(
            f"save_gif {args.robots} robots x {len(short)} frames (auto scale): "
            f"{gif.stat().st_size / 1e6:.2f} MB in {time.perf_counter() - t0:.1f} s"
        )
        for compress in (True, False):
            t0 = time.perf_counter()
            page = save_html(traj, grid, Path(tmp) / "run.html", fps=10, compress=compress)
            print(
                f"save_html {args.robots} robots x {len(traj)} frames compress={compress}: "
                f"{page.stat().st_size / 1e6:.2f} MB in {time.perf_counter() - t0:.1f} s"
            )


if __name__ == "__main__":
    main()
