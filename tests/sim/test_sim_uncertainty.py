"""Uncertainty models: reproducible from the seed, with the statistical effect they claim."""

import math

import numpy as np
import pytest

from mapf_gym.errors import ConfigError
from mapf_gym.maps.grid import GridMap
from mapf_gym.robot import RobotModel
from mapf_gym.sim import (
    ActuationDisturbance,
    CommunicationLatency,
    Composite,
    RandomDelay,
    SpeedNoise,
    Uncertainty,
    World,
)

DT = 0.1


def _drive(model, seed, steps, n=50, v=0.3):
    model.reset(np.random.default_rng(seed), n)
    out = []
    for k in range(steps):
        vv, ww = model.apply(k * DT, DT, np.full(n, v), np.full(n, 0.2))
        out.append(vv.copy())
    return np.array(out)


@pytest.mark.parametrize(
    "model",
    [RandomDelay(0.2, 1.5), SpeedNoise(0.1), SpeedNoise(0.1, correlation_time=2.0)],
    ids=repr,
)
def test_same_seed_same_result(model):
    a = _drive(model, 5, 200)
    b = _drive(model, 5, 200)
    c = _drive(model, 6, 200)
    assert np.array_equal(a, b) and not np.array_equal(a, c)


def test_random_delay_fraction():
    p, d = 0.05, 2.0
    v = _drive(RandomDelay(p, d), 1, 4000, n=200)
    stopped = (v == 0.0).mean()
    expected = p * d / (1 + p * d)
    assert stopped == pytest.approx(expected, rel=0.1)
    # each delay lasts d seconds: runs of zeros are d / dt steps long (except at the end)
    col = np.concatenate(([1.0], v[:, 0], [1.0])) == 0
    edges = np.flatnonzero(np.diff(col.astype(int)))
    runs = edges[1::2] - edges[0::2]
    assert np.all(runs[:-1] == round(d / DT))


def test_random_delay_also_stops_turning():
    model = RandomDelay(1e9, 1.0)  # certain to start at once
    model.reset(np.random.default_rng(0), 3)
    v, w = model.apply(0.0, DT, np.full(3, 0.4), np.full(3, 0.5))
    assert v.tolist() == [0, 0, 0] and w.tolist() == [0, 0, 0]
    assert model.delayed(0.5).all() and not model.delayed(1.0).any()


def test_speed_noise_statistics():
    v = _drive(SpeedNoise(0.1), 2, 400, n=100)
    f = v / 0.3
    assert f.mean() == pytest.approx(1.0, abs=0.005)
    assert f.std() == pytest.approx(0.1, rel=0.05)
    assert abs(np.corrcoef(f[1:, 0], f[:-1, 0])[0, 1]) < 0.15  # white


def test_speed_noise_correlation_time():
    tau = 1.0
    v = _drive(SpeedNoise(0.1, correlation_time=tau), 3, 2000, n=50) / 0.3
    lag = round(tau / DT)
    x = v - 1.0
    rho = (x[lag:] * x[:-lag]).mean() / x.var()
    assert rho == pytest.approx(math.exp(-1.0), abs=0.06)
    assert x.std() == pytest.approx(0.1, rel=0.1)


def test_actuation_disturbance_is_an_error_in_executing_motion():
    grid = GridMap(np.ones((20, 20), dtype=bool))
    n = 200
    world = World(grid, RobotModel(), uncertainty=ActuationDisturbance(0.05, angular_std=0.1))
    cells = np.arange(n)
    pos = np.column_stack([cells % 20, cells // 20]) + 0.5  # 1 m apart: no contacts
    world.reset(pos, np.zeros(n), seed=4)
    for _ in range(20):  # commanded to rest: no drift at all
        world.step(np.zeros(n), np.zeros(n))
    assert np.array_equal(world.positions, pos) and np.all(world.angles == 0)
    # driving east at a constant speed v: offsets std * v / v_max per component
    v = 0.25
    moving = RobotModel(max_acceleration=1e9)  # at speed from the first step
    world = World(grid, moving, uncertainty=ActuationDisturbance(0.05))

    def drift(seed):
        world.reset(pos - [0.3, 0.0], np.zeros(n), seed=seed)
        start = world.positions.copy()
        for _ in range(20):
            world.step(np.full(n, v), np.zeros(n))
        assert np.all(world.speeds == v) and world.contacts == 0  # commands untouched
        return world.positions - start - [v * 2.0, 0.0]

    disp = drift(4)
    # random walk: each component has std sigma (v / v_max) dt sqrt(steps)
    expected = 0.05 * (v / moving.max_speed) * 0.1 * math.sqrt(20)
    assert disp.std() == pytest.approx(expected, rel=0.15)
    assert np.array_equal(drift(4), disp) and not np.array_equal(drift(5), disp)


def test_actuation_disturbance_scaling():
    model = ActuationDisturbance(0.1, angular_std=0.2)
    model.reset(np.random.default_rng(0), 4, RobotModel())
    w_max = RobotModel().max_angular_speed
    vel, ang = model.disturbance(0.0, DT, np.zeros(4), np.array([0.0, 0.0, 0.25, 0.5]),
                                 np.array([0.0, w_max, 0.0, 0.0]))  # fmt: skip
    assert np.all(vel[:2] == 0) and ang[0] == 0 and ang[1] != 0  # in-place turn: heading only
    # full scale without motion information
    vel, ang = model.disturbance(0.0, DT, np.zeros(4))
    assert np.all(vel != 0) and np.all(ang != 0)


def test_world_requires_seed_with_uncertainty():
    world = World(GridMap(np.ones((3, 3), dtype=bool)), uncertainty=SpeedNoise(0.1))
    with pytest.raises(ConfigError, match="seed"):
        world.reset(np.array([[0.5, 0.5]]), np.zeros(1))


def test_world_delay_brakes_within_limits():
    grid = GridMap(np.ones((3, 30), dtype=bool))
    robot = RobotModel()
    world = World(grid, robot, uncertainty=RandomDelay(0.5, 3.0))
    world.reset(np.array([[0.5, 1.5]]), np.zeros(1), seed=1)
    prev = 0.0
    stopped = 0
    for _ in range(300):
        world.step(np.full(1, 0.5), np.zeros(1))
        dv = world.speeds[0] - prev
        assert -robot.max_deceleration * robot.control_dt - 1e-12 <= dv
        stopped += world.speeds[0] == 0.0
        prev = world.speeds[0]
    assert stopped > 0


def test_communication_latency():
    model = CommunicationLatency(0.5, 0.2)
    model.reset(np.random.default_rng(0), 4)
    d = model.release_delay(20000)
    assert d.min() >= 0.3 and d.max() <= 0.7 and d.mean() == pytest.approx(0.5, abs=0.005)
    model.reset(np.random.default_rng(0), 4)
    assert np.array_equal(model.release_delay(20000), d)
    assert Uncertainty().release_delay(3).tolist() == [0, 0, 0]
    assert RandomDelay(0.1, 1).release_delay(2).tolist() == [0, 0]
    with pytest.raises(ConfigError):
        CommunicationLatency(0.1, 0.2)


def test_composition():
    combo = RandomDelay(0.05, 2.0) + SpeedNoise(0.1) + CommunicationLatency(0.3)
    assert isinstance(combo, Composite) and len(combo.parts) == 3
    v1 = _drive(combo, 9, 500, n=100)
    v2 = _drive(combo, 9, 500, n=100)
    assert np.array_equal(v1, v2)
    stopped = (v1 == 0).mean()
    assert stopped == pytest.approx(0.05 * 2 / 1.1, rel=0.15)
    moving = v1[v1 > 0] / 0.3
    assert moving.std() == pytest.approx(0.1, rel=0.1)
    assert combo.release_delay(4).tolist() == pytest.approx([0.3] * 4)
    # adding a part does not change the random streams of the others
    solo = Composite([RandomDelay(0.05, 2.0), SpeedNoise(0.0)])
    assert np.array_equal(_drive(solo, 9, 500, n=100) == 0, v1 == 0)


def test_composite_disturbances_add():
    combo = ActuationDisturbance(0.1) + ActuationDisturbance(0.1, angular_std=0.2)
    combo.reset(np.random.default_rng(0), 5000)
    vel, ang = combo.disturbance(0.0, DT, np.zeros(5000))
    assert vel.std() == pytest.approx(0.1 * math.sqrt(2), rel=0.05)
    assert ang.std() == pytest.approx(0.2, rel=0.05)


def test_bad_parameters():
    with pytest.raises(ConfigError):
        RandomDelay(-1, 1)
    with pytest.raises(ConfigError):
        SpeedNoise(float("nan"))
    with pytest.raises(ConfigError):
        Composite([1])
    with pytest.raises(ConfigError, match="Generator"):
        SpeedNoise(0.1).reset(5, 3)


def test_worlds_built_from_one_model_are_independent():
    grid = GridMap(np.ones((3, 30), dtype=bool))
    model = RandomDelay(0.5, 2.0) + SpeedNoise(0.1)
    start = np.array([[0.5, 0.5], [0.5, 2.5]])

    def speeds(worlds, seeds):
        for w, s in zip(worlds, seeds):
            w.reset(start, np.zeros(2), seed=s)
        out = [[] for _ in worlds]
        for _ in range(200):  # stepped in lock-step, interleaved
            for w, rec in zip(worlds, out):
                w.step(np.full(2, 0.5), np.zeros(2))
                rec.append(w.speeds.copy())
        return [np.array(r) for r in out]

    (alone1,) = speeds([World(grid, uncertainty=model)], [1])
    (alone2,) = speeds([World(grid, uncertainty=model)], [2])
    w1, w2 = World(grid, uncertainty=model), World(grid, uncertainty=model)
    assert w1.uncertainty is not model and w1.uncertainty is not w2.uncertainty
    assert w1.owns_model(model) and w1.owns_model(w1.uncertainty)
    assert not w1.owns_model(w2.uncertainty)
    both1, both2 = speeds([w1, w2], [1, 2])
    assert np.array_equal(both1, alone1) and np.array_equal(both2, alone2)
    assert not np.array_equal(alone1, alone2)
    assert not hasattr(model, "rng")  # the template itself is never reset
    w1.uncertainty = None
    assert w1.uncertainty is None
    with pytest.raises(ConfigError, match="Uncertainty"):
        w1.uncertainty = "delay"


def test_a_model_that_cannot_be_copied_is_named():
    import threading

    class Locked(Uncertainty):
        def __init__(self):
            self.lock = threading.Lock()

    with pytest.raises(ConfigError, match="cannot be deep-copied"):
        World(GridMap(np.ones((2, 2), dtype=bool)), uncertainty=Locked())
