"""Execute a plan file written by an external planner and report AET and ADG features.

    python examples/external_plan.py MAP.map SCEN.scen PLAN.txt [--delay-prob 0.02]

The plan format (MAPF-LNS / SMART `Agent i:(x,y,t)->`, PBS / CBSH2-RTC `(row,col)`, LaCAM,
pypibt or mapf-gym JSON) is detected automatically.
"""

from __future__ import annotations

import argparse

from mapf_gym.execution import execute
from mapf_gym.maps import load_instance
from mapf_gym.plan import read_plan, validate
from mapf_gym.sim import RandomDelay


def main(argv: list[str] | None = None) -> dict:
    """Validate and execute the plan; print and return the result row."""
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("map")
    parser.add_argument("scen")
    parser.add_argument("plan")
    parser.add_argument("--delay-prob", type=float, default=0.0, help="delays per second")
    parser.add_argument("--delay-duration", type=float, default=3.0, help="seconds")
    parser.add_argument("--seed", type=int, default=0)
    args = parser.parse_args(argv)

    plan = read_plan(args.plan)
    instance = load_instance(args.map, args.scen, plan.num_robots)
    validate(plan, instance).raise_if_invalid()
    delays = RandomDelay(args.delay_prob, args.delay_duration) if args.delay_prob > 0 else None
    result = execute(plan, instance, uncertainty=delays, seed=args.seed)
    row = result.to_dict()
    print(result.summary())
    return row


if __name__ == "__main__":
    main()
