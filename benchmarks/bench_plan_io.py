"""Plan-file IO figures: read / write time per format and validation time on the 1000-robot plans.

Usage: ``python benchmarks/bench_plan_io.py [--repeat 3]``. Reads the SMART plans in
``../shared/smart-plans/*-1000.paths.txt``; prints, per file, the best-of-``repeat`` time to
read it, to write and re-read it in every format, and to validate it (k = 0), plus the ratio
of the timed read to a bare ``str.split`` + ``float`` baseline over the same text (the cost of
the format checks).
"""

from __future__ import annotations

import argparse
import time
from pathlib import Path

import numpy as np

from mapf_gym.maps import load_instance
from mapf_gym.plan import FORMATS, format_plan, parse_plan, read_plan, validate

SHARED = Path(__file__).resolve().parents[1].parent / "shared"


def best(repeat: int, fn, *args) -> float:
    """Best wall time of ``repeat`` calls ``fn(*args)``, seconds."""
    times = []
    for _ in range(repeat):
        t = time.perf_counter()
        fn(*args)
        times.append(time.perf_counter() - t)
    return min(times)


def baseline(text: str) -> np.ndarray:
    """Numbers of the text without any format check (a lower bound for a reader)."""
    flat = text.replace("->", " ").translate(str.maketrans("(),:", "    "))
    return np.array([t for t in flat.split() if t != "Agent"], dtype=np.float64)


def main() -> None:
    """Print the figures."""
    parser = argparse.ArgumentParser(description=__doc__)
    parser.add_argument("--repeat", type=int, default=3)
    args = parser.parse_args()
    files = sorted((SHARED / "smart-plans").glob("*-1000.paths.txt"))
    if not files:
        raise SystemExit(f"no 1000-robot plans under {SHARED / 'smart-plans'}")
    for f in files:
        text = f.read_text()
        plan = read_plan(f)
        tuples = sum(len(p) for p in plan.paths)
        t_read = best(args.repeat, read_plan, f)
        t_base = best(args.repeat, baseline, text)
        print(f"{f.name}: {len(text) / 1e6:.1f} MB, {tuples} tuples")
        print(
            f"  read timed      {t_read * 1e3:7.1f} ms  ({t_read / t_base:.2f}x bare split+float)"
        )
        for fmt in FORMATS:
            out = format_plan(plan, fmt)
            t_w = best(args.repeat, format_plan, plan, fmt)
            t_r = best(args.repeat, parse_plan, out)
            print(f"  {fmt:8s} write {t_w * 1e3:7.1f} ms  read {t_r * 1e3:7.1f} ms")
        name = f.name.removesuffix("-random-1-1000.paths.txt")
        movingai = SHARED / "movingai"
        instance = load_instance(
            movingai / "maps" / f"{name}.map", movingai / "scens" / f"{name}-random-1.scen", 1000
        )
        t_v = best(args.repeat, validate, plan, instance)
        print(f"  validate k=0    {t_v * 1e3:7.1f} ms")


if __name__ == "__main__":
    main()
