"""Fuzz tests: parse_plan either returns a Plan or raises PlanFormatError, nothing else."""

from pathlib import Path

from hypothesis import HealthCheck, example, given, settings
from hypothesis import strategies as st

from mapf_gym.errors import PlanFormatError
from mapf_gym.plan import Plan
from mapf_gym.plan.io import FORMATS, format_plan, parse_plan

SAMPLE = Plan.from_cell_paths([[(0, 0), (1, 0), (1, 1)], [(3, 2), (3, 2), (2, 2)], [(5, 5)]])
SEEDS = [format_plan(SAMPLE, f) for f in FORMATS] + [
    "Agent 0:(1,2,0)->(2,2,1.5)->(2,2,3e0)->\nAgent 1:(0,0,0)->",
    "agents=1\nmsg\nsolution=\n0:(1,1),\n1:(1,2),\n",
]
SHARED = Path(__file__).resolve().parents[2].parent / "shared" / "smart-plans"
if SHARED.is_dir():
    SEEDS += [f.read_text()[:3000] for f in sorted(SHARED.glob("*-20.paths.txt"))[:2]]

ALPHABET = 'Agent:()->,=0123456789 .-+eE\n\r\t{}[]"solution' + "xyz\u00e9\u0663\ufeff\x00"
SETTINGS = settings(max_examples=300, deadline=None, suppress_health_check=[HealthCheck.too_slow])


def parse_or_format_error(text, fmt=None, order=None):
    try:
        plan = parse_plan(text, format=fmt, order=order, path="fuzz.txt")
    except PlanFormatError as exc:
        assert exc.path == "fuzz.txt"
        return None
    assert isinstance(plan, Plan) and plan.num_robots >= 0
    return plan


@SETTINGS
@given(st.text(alphabet=ALPHABET, max_size=200), st.sampled_from((None, *FORMATS)))
@example("Agent 0:(1,2,\u0663)->", None)
@example("0:(1,2),(3,4)\n1:", None)
@example('{"format":"mapf-gym-plan","version":1,"paths":[{"cells":[[1e400,1]],"times":[0]}]}', None)
def test_arbitrary_text(text, fmt):
    parse_or_format_error(text, fmt)


@SETTINGS
@given(st.text(max_size=120))
def test_arbitrary_unicode(text):
    parse_or_format_error(text)


@st.composite
def mutated(draw):
    text = draw(st.sampled_from(SEEDS))
    for _ in range(draw(st.integers(1, 4))):
        i = draw(st.integers(0, len(text)))
        op = draw(st.sampled_from(("insert", "delete", "replace", "duplicate")))
        piece = draw(st.text(alphabet=ALPHABET, min_size=1, max_size=4))
        if op == "insert":
            text = text[:i] + piece + text[i:]
        elif op == "delete":
            text = text[:i] + text[i + len(piece) :]
        elif op == "replace":
            text = text[:i] + piece + text[i + len(piece) :]
        else:
            text = text[:i] + text[i : i + 20] + text[i:]
    return text


@SETTINGS
@given(mutated(), st.sampled_from((None, "xy", "yx")))
def test_mutated_real_plans(text, order):
    plan = parse_or_format_error(text, None, order)
    if plan is not None and plan.num_robots and not plan.has_headings:
        # whatever parses can be written back in its own format (or says why not)
        fmt = plan.metadata.get("format", "json")
        try:
            again = parse_plan(format_plan(plan, fmt, order), order=order)
        except Exception as exc:  # only the documented "format cannot hold it" refusal
            assert type(exc).__name__ == "ConfigError", exc
        else:
            assert again.num_robots == plan.num_robots
