"""Benchmark: ADG build time for every plan in ../shared/smart-plans, memory, tracker speed.

Usage: ``python benchmarks/adg_build.py [--repeat 3] [--shared PATH]``

Prints, per smart-plans file, the sparse build time (best of ``--repeat``); for the
1000-robot warehouse plan the build time against a baseline that materialises every dense
type-2 pair (vectorised numpy, same run), the peak memory of both (tracemalloc) and bytes per
action; the feature time; and the tracker's ``complete()`` and batch ``deliver()`` throughput
on the largest plan.
Target: the 1000-robot warehouse plan builds in under 0.5 s on one core, memory linear in
actions.
"""

from __future__ import annotations

import argparse
import gc
import os
import re
import time
import tracemalloc
from pathlib import Path

import numpy as np

from mapf_gym.adg import build_adg
from mapf_gym.adg.actions import plan_actions
from mapf_gym.adg.build import _Index, time_ranks
from mapf_gym.maps import load_instance
from mapf_gym.plan.io import read_plan
from mapf_gym.robot import RobotModel

WAREHOUSE = "warehouse-10-20-10-2-1-random-1-1000.paths.txt"


def shared_dir(arg: str | None) -> Path:
    for c in (
        arg,
        os.environ.get("MAPF_GYM_SHARED"),
        Path(__file__).resolve().parents[1].parent / "shared",
    ):
        if c and (Path(c) / "smart-plans").is_dir():
            return Path(c)
    raise SystemExit("shared data not found: pass --shared or set MAPF_GYM_SHARED")


def load(shared: Path, path: Path):
    m = re.match(r"(.+)-random-1-(\d+)\.paths\.txt", path.name)
    mp, n = m.group(1), int(m.group(2))
    mv = shared / "movingai"
    inst = load_instance(mv / "maps" / f"{mp}.map", mv / "scens" / f"{mp}-random-1.scen", n)
    return read_plan(path), inst


def best_time(fn, repeat: int) -> float:
    best = float("inf")
    for _ in range(repeat):
        gc.collect()
        t = time.perf_counter()
        fn()
        best = min(best, time.perf_counter() - t)
    return best


def dense_baseline(plan, inst):
    """Materialise every dense type-2 pair (vectorised) on the same action arrays."""
    acts = plan_actions(plan, inst, split_moves=True)
    rank, nr = time_ranks(acts.planned_time)
    idx = _Index(acts, rank, nr)
    cnt = idx.upto - idx.loc_lo
    dst = np.repeat(np.arange(len(cnt)), cnt)
    pos = np.arange(int(cnt.sum())) - np.repeat(np.cumsum(cnt) - cnt - idx.loc_lo, cnt)
    src = idx.order[pos]
    keep = acts.robot[src] != acts.robot[dst]
    return src[keep], dst[keep]


def peak_memory(fn) -> int:
    gc.collect()
    tracemalloc.start()
    fn()
    peak = tracemalloc.get_traced_memory()[1]
    tracemalloc.stop()
    return peak


def adg_bytes(adg) -> int:
    """Bytes held by the ADG's numpy arrays."""
    return sum(v.nbytes for v in vars(adg).values() if isinstance(v, np.ndarray))


def tracker_throughput(adg) -> tuple[float, float]:
    """Seconds per action of one execution in topological order.

    Wall and CPU per complete(), wall per released()+complete(), CPU per action of
    deliver() in batches of 100.
    """
    order = adg.topological_order()
    robots = adg.robot[order].tolist()
    local = (order - adg.offsets[adg.robot[order]]).tolist()
    tr = adg.tracker()
    t, c = time.perf_counter(), time.process_time()
    for r, a in zip(robots, local):
        tr.complete(r, a)
    t_complete = (time.perf_counter() - t) / max(adg.num_actions, 1)
    c_complete = (time.process_time() - c) / max(adg.num_actions, 1)
    assert tr.done
    tr = adg.tracker()
    t = time.perf_counter()
    for r, a in zip(robots, local):
        if a in tr.released(r):
            tr.complete(r, a)
    t_both = (time.perf_counter() - t) / max(adg.num_actions, 1)
    assert tr.done
    tr = adg.tracker()
    tr.deliver(order[:0])  # compile / load the kernel outside the timing
    c = time.process_time()
    for k in range(0, len(order), 100):
        tr.deliver(order[k : k + 100])
    c_deliver = (time.process_time() - c) / max(adg.num_actions, 1)
    assert tr.done
    return t_complete, c_complete, t_both, c_deliver


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--repeat", type=int, default=3)
    ap.add_argument("--shared", default=None)
    args = ap.parse_args()
    shared = shared_dir(args.shared)
    print(f"load average: {os.getloadavg()[0]:.2f} on {os.cpu_count()} cores")
    files = sorted((shared / "smart-plans").glob("*.paths.txt"))
    print(f"{'plan':<48} {'robots':>6} {'actions':>8} {'type2':>7} {'dense':>9} {'build ms':>9}")
    largest = None
    for path in files:
        plan, inst = load(shared, path)
        secs = best_time(lambda: build_adg(plan, inst), args.repeat)  # noqa: B023
        adg = build_adg(plan, inst)
        print(
            f"{path.name:<48} {adg.num_robots:>6} {adg.num_actions:>8} "
            f"{adg.num_type2_edges:>7} {adg.num_type2_dense:>9} {secs * 1000:>9.1f}"
        )
        if largest is None or adg.num_actions > largest[0].num_actions:
            largest = (adg, path.name)
    plan, inst = load(shared, shared / "smart-plans" / WAREHOUSE)
    sparse = best_time(lambda: build_adg(plan, inst), max(args.repeat, 5))
    with_count = best_time(lambda: build_adg(plan, inst).num_type2_dense, max(args.repeat, 5))
    dense = best_time(lambda: dense_baseline(plan, inst), args.repeat)
    cpu = time.process_time()
    build_adg(plan, inst)
    cpu = time.process_time() - cpu
    adg = build_adg(plan, inst)
    a = adg.num_actions
    mem_sparse = peak_memory(lambda: build_adg(plan, inst))
    mem_dense = peak_memory(lambda: dense_baseline(plan, inst))
    print(
        f"\n{WAREHOUSE}: {adg.num_robots} robots, {a} actions, "
        f"{adg.num_type2_edges} type-2 edges kept, {adg.num_type2_dense} dense pairs"
    )
    print(
        f"  sparse build: {sparse * 1000:.1f} ms wall, best of {max(args.repeat, 5)} "
        f"({cpu * 1000:.1f} ms CPU in one more run; target < 500 ms)"
    )
    print(f"  build + dense pair count (lazy, on first use): {with_count * 1000:.1f} ms wall")
    print(
        "  baseline that only materialises every dense pair (vectorised; no graph, no cycle "
        f"check): {dense * 1000:.1f} ms; sparse build / baseline = {sparse / dense:.2f}"
    )
    print(
        f"  peak memory during the build: {mem_sparse / 1e6:.1f} MB = {mem_sparse / a:.0f} "
        f"B/action (dense baseline: {mem_dense / 1e6:.1f} MB = {mem_dense / a:.0f} B/action)"
    )
    small_in = load(shared, shared / "smart-plans" / WAREHOUSE.replace("1000", "100"))
    small = build_adg(*small_in)
    mem_small = peak_memory(lambda: build_adg(*small_in))
    print(
        f"  peak memory, 100-robot warehouse plan: {mem_small / 1e6:.1f} MB = "
        f"{mem_small / small.num_actions:.0f} B/action"
    )
    print(
        f"  finished ADG arrays: {adg_bytes(adg) / a:.0f} B/action here, "
        f"{adg_bytes(small) / small.num_actions:.0f} B/action for the 100-robot plan"
    )
    t = time.perf_counter()
    adg.features()
    first = time.perf_counter() - t
    fresh = build_adg(plan, inst)
    warm = best_time(lambda: fresh.features(robot_model=RobotModel()), args.repeat)
    print(f"  features: first call {first * 1000:.0f} ms (numba load), then {warm * 1000:.0f} ms")
    big, name = largest
    per, cpu_per, both, deliver = tracker_throughput(big)
    print(
        f"\ntracker on {name} ({big.num_actions} actions): complete() {per * 1e9:.0f} ns/call "
        f"wall, {cpu_per * 1e9:.0f} ns CPU ({1 / per / 1e6:.2f} M/s wall); "
        f"released()+complete() {both * 1e9:.0f} ns/action; "
        f"deliver() in batches of 100: {deliver * 1e9:.0f} ns/action CPU"
    )


if __name__ == "__main__":
    main()
