"""Bodies, shapes and contacts of the pymunk space behind :class:`mapf_gym.sim.World`.

* :func:`build_space`: walls as static boxes, robots as dynamic frictionless discs.
* :class:`ContactTracker`: pymunk callbacks that count contact *begin* events (robot-robot and
  robot-wall, per robot, with a log) and the pairs touching now. They only run on contact.
* :class:`ContactBlocker`: removes, for every touching pair, the part of each robot's imposed
  velocity that points into the other shape. pymunk integrates positions before it solves
  contacts, so without this a velocity imposed every step would drive a body a little deeper
  into what it touches each step.
"""

from __future__ import annotations

import math

import numpy as np
import pymunk
import pymunk.batch as pb

from mapf_gym.robot import RobotModel
from mapf_gym.sim import kernels

ROBOT_COLLISION_TYPE = 1
"""pymunk collision type of robot discs."""
WALL_COLLISION_TYPE = 2
"""pymunk collision type of wall boxes."""

_ARB = pb.ArbiterFields
_ARB_FIELDS = _ARB.BODY_A_ID | _ARB.BODY_B_ID | _ARB.NORMAL | _ARB.CONTACT_COUNT
_ARB_LAYOUT = pb.get_arbiter_layout(_ARB_FIELDS)
_ARB_INT_COLS = np.array(
    [_ARB_LAYOUT[f][0] for f in (_ARB.BODY_A_ID, _ARB.BODY_B_ID, _ARB.CONTACT_COUNT)]
)
_ARB_NORMAL_COL = _ARB_LAYOUT[_ARB.NORMAL][0]


def build_space(
    walls: np.ndarray, robot: RobotModel, positions: np.ndarray, angles: np.ndarray
) -> tuple[pymunk.Space, list[pymunk.Body]]:
    """A fresh pymunk space with the wall boxes and one disc per robot.

    Args:
        walls: ``[R, 4]`` rectangles ``(x0, y0, x1, y1)``, metres.
        robot: disc radius and mass, cell size.
        positions: ``[N, 2]`` disc centres, metres.
        angles: ``[N]`` headings, radians.

    Returns:
        The space and the robots' bodies in robot order. Each disc carries its robot index
        as ``shape.robot_index``.
    """
    space = pymunk.Space()
    space.collision_slop = 1e-3 * robot.cell_size  # the default 0.1 is meant for pixels
    for x0, y0, x1, y1 in np.asarray(walls, dtype=np.float64).tolist():
        box = pymunk.Poly(space.static_body, [(x0, y0), (x1, y0), (x1, y1), (x0, y1)])
        box.collision_type = WALL_COLLISION_TYPE
        box.friction = 0.0
        box.elasticity = 0.0
        space.add(box)
    moment = pymunk.moment_for_circle(robot.mass, 0.0, robot.radius)
    bodies = []
    for i, ((x, y), a) in enumerate(zip(positions.tolist(), angles.tolist())):
        body = pymunk.Body(robot.mass, moment)
        body.position = (x, y)
        body.angle = a
        disc = pymunk.Circle(body, robot.radius)
        disc.collision_type = ROBOT_COLLISION_TYPE
        disc.robot_index = i
        disc.friction = 0.0  # contacts never turn a robot
        disc.elasticity = 0.0
        space.add(body, disc)
        bodies.append(body)
    return space, bodies


class ContactTracker:
    """Contact bookkeeping of one episode, updated by pymunk callbacks (only on contact).

    Attributes:
        robot: robot-robot contact begin events.
        wall: robot-wall contact begin events.
        touching: robot-robot and robot-wall pairs touching now.
        min_sep: smallest robot centre distance at a robot-robot contact begin, metres.
        per_robot: ``[N]`` begin events each robot took part in.
        log: ``(time s, robot i, robot j or -1 for a wall)`` per begin event, ``i < j``.
        time: end time (s) of the physics step being simulated; the World sets it.
    """

    __slots__ = ("robot", "wall", "touching", "min_sep", "per_robot", "log", "time")

    def __init__(self, num_robots: int) -> None:
        self.robot = 0
        self.wall = 0
        self.touching = 0
        self.min_sep = math.inf
        self.per_robot = np.zeros(num_robots, dtype=np.int64)
        self.log: list[tuple[float, int, int]] = []
        self.time = 0.0

    def install(self, space: pymunk.Space) -> None:
        """Register this tracker's callbacks on ``space``."""

        def robot_begin(arbiter: pymunk.Arbiter, space: pymunk.Space, data: object) -> None:
            self.robot += 1
            self.touching += 1
            sa, sb = arbiter.shapes
            i, j = sorted((sa.robot_index, sb.robot_index))
            self.per_robot[i] += 1
            self.per_robot[j] += 1
            self.log.append((self.time, i, j))
            d = math.dist(sa.body.position, sb.body.position)
            if d < self.min_sep:
                self.min_sep = d

        def wall_begin(arbiter: pymunk.Arbiter, space: pymunk.Space, data: object) -> None:
            self.wall += 1
            self.touching += 1
            sa, sb = arbiter.shapes
            i = sa.robot_index if sa.collision_type == ROBOT_COLLISION_TYPE else sb.robot_index
            self.per_robot[i] += 1
            self.log.append((self.time, i, -1))

        def separate(arbiter: pymunk.Arbiter, space: pymunk.Space, data: object) -> None:
            self.touching -= 1

        r, w = ROBOT_COLLISION_TYPE, WALL_COLLISION_TYPE
        space.on_collision(r, r, begin=robot_begin, separate=separate)
        space.on_collision(r, w, begin=wall_begin, separate=separate)


class ContactBlocker:
    """Stops imposed motion into touching obstacles (see :func:`kernels.block_contacts`).

    Args:
        native_ids: ``[bodies]`` body ids in pymunk's batch (native) order.
        order: ``[N]`` native row of each robot's body.
    """

    def __init__(self, native_ids: np.ndarray, order: np.ndarray):
        is_robot = np.zeros(len(native_ids), dtype=bool)
        is_robot[order] = True
        sort = np.argsort(native_ids)
        self._sorted_ids = np.ascontiguousarray(native_ids[sort])
        self._rows = np.where(is_robot[sort], sort, -1).astype(np.int64)
        self._buf = pb.Buffer()

    def __call__(self, space: pymunk.Space, records: np.ndarray, vel_col: int) -> None:
        """Edit the velocity records (``[bodies, stride]``, velocity at ``vel_col``) in place."""
        buf = self._buf
        buf.clear()
        pb.get_space_arbiters(space, _ARB_FIELDS, buf)
        ints = np.frombuffer(buf.int_buf(), dtype=np.uintp)
        k = len(ints) // _ARB_LAYOUT.int_stride
        if k == 0:
            return
        ints = ints.reshape(k, _ARB_LAYOUT.int_stride)
        floats = np.frombuffer(buf.float_buf(), dtype=np.float64).reshape(k, -1)
        kernels.block_contacts(
            records, vel_col, ints, _ARB_INT_COLS, floats, _ARB_NORMAL_COL,
            self._sorted_ids, self._rows, 2,
        )  # fmt: skip
