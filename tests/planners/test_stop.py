"""The compiled kernels' stop check: a deadline and a real SIGINT end a running kernel."""

import os
import signal
import subprocess
import sys
import time
from pathlib import Path

import numpy as np
import pytest

from mapf_gym.errors import PlannerTimeoutError
from mapf_gym.planners.stop import NO_DEADLINE_NS, deadline_ns

ROOT = Path(__file__).resolve().parents[2]

KERNEL = """
import numba as nb
from mapf_gym.planners.stop import POLL_MASK, stop_requested

@nb.njit(cache=False)
def spin(deadline):
    i = 0
    while True:
        i += 1
        if (i & POLL_MASK) == 0 and stop_requested(deadline):
            return i
"""

SPIN = (
    KERNEL
    + """
import sys, time
from mapf_gym.planners.stop import deadline_ns, resume_interrupt

spin(deadline_ns(time.perf_counter() + 0.01))  # compile first
print("ready", flush=True)
try:
    spin(deadline_ns(None))
    resume_interrupt()
except KeyboardInterrupt:
    sys.exit(130)
"""
)

_scope: dict = {}
exec(KERNEL, _scope)
_spin = _scope["spin"]


def test_deadline_ends_a_running_kernel():
    _spin(deadline_ns(time.perf_counter() + 0.01))
    t0 = time.perf_counter()
    _spin(deadline_ns(t0 + 0.2))
    elapsed = time.perf_counter() - t0
    assert 0.19 <= elapsed < 1.0


def test_deadline_ns_none_is_never():
    assert deadline_ns(None) == NO_DEADLINE_NS


def _interrupt(code: str) -> float:
    """Run ``code`` in a subprocess, SIGINT it after it prints "ready"; the latency (s)."""
    env = dict(os.environ, PYTHONPATH=str(ROOT))
    proc = subprocess.Popen(
        [sys.executable, "-c", code], stdout=subprocess.PIPE, text=True, env=env, cwd=ROOT
    )
    try:
        assert proc.stdout.readline().strip() == "ready"
        time.sleep(0.3)  # the kernel is now running
        t0 = time.perf_counter()
        proc.send_signal(signal.SIGINT)
        proc.communicate(timeout=30)
        latency = time.perf_counter() - t0
    finally:
        proc.kill()
    assert proc.returncode == 130
    return latency


def test_sigint_ends_a_running_kernel_with_keyboard_interrupt():
    assert _interrupt(SPIN) < 3.0


SCAN = """
import numpy as np
from mapf_gym.planners.conflict_index import ConflictIndex

n, k = {n}, 1024
index = ConflictIndex(n, k, np.arange(n))
for i in range(n):
    index.set(i, np.full(1000, i, np.int64))  # nobody meets: every pair is scanned in full
"""


def _scan_index(n):
    scope = {}
    exec(SCAN.format(n=n), scope)
    return scope["index"]


def test_conflict_scan_stops_at_the_deadline():
    index = _scan_index(600)  # a full scan of robot 0: about 3 s
    index.conflicting(0, np.array([1]))  # load the kernel
    t0 = time.perf_counter()
    with pytest.raises(PlannerTimeoutError):
        index.conflicting(0, deadline=t0 + 0.05)
    assert time.perf_counter() - t0 < 1.0
    assert index.conflicting(0, np.array([1, 2]))[0].size == 0  # no deadline: a full answer


def test_sigint_ends_a_long_conflict_scan():
    code = SCAN.format(n=3000) + (  # a full scan: about 15 s
        "index.conflicting(0, np.array([1]))\nprint('ready', flush=True)\n"
        "try:\n    index.conflicting(0)\nexcept KeyboardInterrupt:\n    raise SystemExit(130)\n"
    )
    assert _interrupt(code) < 3.0
