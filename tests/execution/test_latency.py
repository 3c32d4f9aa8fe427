import numpy as np

from mapf_gym.execution.latency import LatencyQueue, has_latency
from mapf_gym.sim.uncertainty import CommunicationLatency, RandomDelay


def test_has_latency():
    assert not has_latency(None) and not has_latency(RandomDelay(0.1, 1.0))
    assert has_latency(CommunicationLatency(0.5)) and not has_latency(CommunicationLatency(0.0))
    assert has_latency(RandomDelay(0.1, 1.0) + CommunicationLatency(0.2, 0.1))


def test_queue_releases_completions_after_their_latency():
    model = CommunicationLatency(1.0)
    model.reset(np.random.default_rng(0), 2)
    q = LatencyQueue(model)
    q.push(0.0, np.array([3, 4]))
    q.push(0.5, np.array([7]))
    assert q.pop_due(0.9) is None and len(q) == 3
    assert q.pop_due(1.0).tolist() == [3, 4]
    assert q.pop_due(1.2) is None
    assert q.pop_due(1.6).tolist() == [7] and len(q) == 0
    q.push(2.0, np.array([1]))
    q.clear()
    assert q.pop_due(10.0) is None
