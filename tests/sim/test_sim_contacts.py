"""Space building and contact callbacks."""

import numpy as np
import pymunk

from mapf_gym.robot import RobotModel
from mapf_gym.sim.contacts import (
    ROBOT_COLLISION_TYPE,
    WALL_COLLISION_TYPE,
    ContactTracker,
    build_space,
)

ROBOT = RobotModel()


def test_build_space_shapes():
    walls = np.array([[0.0, 0.0, 2.0, 1.0], [3.0, 0.0, 4.0, 4.0]])
    pos = np.array([[1.0, 2.0], [2.0, 3.0]])
    space, bodies = build_space(walls, ROBOT, pos, np.array([0.5, -1.0]))
    discs = [s for s in space.shapes if isinstance(s, pymunk.Circle)]
    boxes = [s for s in space.shapes if isinstance(s, pymunk.Poly)]
    assert len(discs) == 2 and len(boxes) == 2
    assert {s.collision_type for s in discs} == {ROBOT_COLLISION_TYPE}
    assert {s.collision_type for s in boxes} == {WALL_COLLISION_TYPE}
    assert [s.robot_index for s in discs] == [0, 1]
    assert all(s.friction == 0 and s.radius == ROBOT.radius for s in discs)
    assert [tuple(b.position) for b in bodies] == [(1.0, 2.0), (2.0, 3.0)]
    assert bodies[1].angle == -1.0 and bodies[0].mass == ROBOT.mass
    assert sorted(boxes[0].bb) == sorted(pymunk.BB(0, 0, 2, 1))


def test_tracker_counts_begin_and_separate():
    walls = np.array([[3.0, 0.0, 4.0, 4.0]])
    pos = np.array([[1.0, 2.0], [1.3, 2.0], [2.9, 1.0]])  # 0 and 1 overlap, 2 in the wall
    space, bodies = build_space(walls, ROBOT, pos, np.zeros(3))
    tracker = ContactTracker(3)
    tracker.install(space)
    tracker.time = 0.1
    space.step(0.1)
    assert (tracker.robot, tracker.wall, tracker.touching) == (1, 1, 2)
    assert tracker.per_robot.tolist() == [1, 1, 1]
    assert sorted(tracker.log) == [(0.1, 0, 1), (0.1, 2, -1)]
    assert abs(tracker.min_sep - 0.3) < 0.01  # measured at the begin event
    bodies[1].position = (10.0, 10.0)
    bodies[2].position = (1.0, 3.5)
    for _ in range(5):
        space.step(0.1)
    assert tracker.touching == 0 and (tracker.robot, tracker.wall) == (1, 1)
