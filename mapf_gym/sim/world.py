"""The physics world: robots as pymunk discs among the map's walls.

Conventions (as in :mod:`mapf_gym.aliases`): positions in metres, cell ``(x, y)`` centred at
``((x + 0.5) c, (y + 0.5) c)`` for cell size ``c``, world y growing downwards as in the map
file; headings in radians from +x towards +y (0 = east, pi/2 = south), reported wrapped to
``(-pi, pi]``.

Physics: each robot is a dynamic pymunk disc (mass and radius from the
:class:`~mapf_gym.robot.RobotModel`, no friction, no bounce). Blocked cells are merged into a
few static rectangles, and the map is enclosed by a border. Every control step the World
limits the commanded forward speed and turn rate (speed in ``[0, max_speed]``, acceleration
and deceleration, turn rate and angular acceleration), sets each body's velocity to the
limited command along its heading (the chord direction of the step's arc, one bulk
``pymunk.batch`` call), and lets pymunk advance ``physics_substeps`` steps.

Contacts: pymunk detects them and separates overlapping shapes. Because pymunk integrates
positions before it solves contacts, a velocity imposed every step would otherwise drive a
body a little deeper into what it touches each step; so for every touching pair the World
removes the component of each robot's imposed velocity that points into the other shape
(a blocked robot stops, a robot touching a wall slides along it). No contact is hidden:
contact *begin* events are counted (:attr:`World.contacts`, :attr:`World.wall_contacts`),
and :attr:`World.touching` is the number of pairs in contact now. Discs have no friction, so
contacts never turn a robot. Robots never slide on their own: any motion other than the
commanded one comes from a contact (counted) or an explicit disturbance.
"""

from __future__ import annotations

import math

import numpy as np
import pymunk
import pymunk.batch as pb

from mapf_gym.errors import ConfigError, ExecutionError
from mapf_gym.maps.grid import GridMap
from mapf_gym.robot import RobotModel
from mapf_gym.sim import kernels
from mapf_gym.sim.uncertainty import Uncertainty
from mapf_gym.sim.walls import blocked_rectangles, border_rectangles

ROBOT_COLLISION_TYPE = 1
"""pymunk collision type of robot discs."""
WALL_COLLISION_TYPE = 2
"""pymunk collision type of wall boxes."""

_SET_FIELDS = pb.BodyFields.VELOCITY | pb.BodyFields.ANGULAR_VELOCITY
_GET_FIELDS = pb.BodyFields.ANGLE | pb.BodyFields.POSITION
_ARB = pb.ArbiterFields
_ARB_FIELDS = _ARB.BODY_A_ID | _ARB.BODY_B_ID | _ARB.NORMAL | _ARB.CONTACT_COUNT
_ARB_LAYOUT = pb.get_arbiter_layout(_ARB_FIELDS)
_ARB_INT_COLS = np.array(
    [_ARB_LAYOUT[f][0] for f in (_ARB.BODY_A_ID, _ARB.BODY_B_ID, _ARB.CONTACT_COUNT)]
)
_ARB_FLOAT_COLS = [_ARB_LAYOUT[_ARB.NORMAL][0], _ARB_LAYOUT[_ARB.NORMAL][0] + 1]


class _Contacts:
    """Contact bookkeeping of one episode, updated by pymunk callbacks (only on contact)."""

    __slots__ = ("robot", "wall", "touching", "min_sep", "per_robot", "log", "time")

    def __init__(self, num_robots: int) -> None:
        self.robot = 0  # robot-robot begin events
        self.wall = 0  # robot-wall begin events
        self.touching = 0  # pairs touching now
        self.min_sep = math.inf  # smallest robot centre distance seen at a contact begin
        self.per_robot = np.zeros(num_robots, dtype=np.int64)  # begin events per robot
        self.log: list[tuple[float, int, int]] = []  # (time s, robot, other robot or -1)
        self.time = 0.0  # end time of the physics step being simulated, s

    def install(self, space: pymunk.Space) -> None:
        """Register this episode's callbacks on ``space``."""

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


class World:
    r"""Robots on a grid map, simulated with pymunk. Call :meth:`reset` before stepping.

    Args:
        grid: the map; blocked cells become walls, the map's outside too.
        robot: physical parameters, limits and rates.
        uncertainty: optional perturbation model (see :mod:`mapf_gym.sim.uncertainty`),
            applied by :meth:`step`; needs a seed at :meth:`reset`.
        separation_horizon: bin size (m) of the minimum-separation check; separations below
            it are tracked exactly (default: one cell).

    Attributes:
        grid, robot, uncertainty: as given.
        space: the current ``pymunk.Space`` (rebuilt by every :meth:`reset`).

    Example:
        >>> import numpy as np
        >>> world = World(GridMap.from_ascii("...\n.@."))
        >>> world.reset(np.array([[0.5, 0.5]]), np.array([0.0]))
        >>> for _ in range(10):
        ...     world.step(np.array([0.5]), np.array([0.0]))
        >>> world.time, world.positions.round(2).tolist(), world.speeds.round(3).tolist()
        (1.0, [[0.72, 0.5]], [0.4])
    """

    def __init__(
        self,
        grid: GridMap,
        robot: RobotModel = RobotModel(),  # noqa: B008  (frozen dataclass: immutable default)
        *,
        uncertainty: Uncertainty | None = None,
        separation_horizon: float | None = None,
    ):
        if not isinstance(grid, GridMap):
            raise ConfigError(f"grid must be a GridMap, got {type(grid).__name__}")
        if not isinstance(robot, RobotModel):
            raise ConfigError(f"robot must be a RobotModel, got {type(robot).__name__}")
        if uncertainty is not None and not isinstance(uncertainty, Uncertainty):
            raise ConfigError(f"uncertainty must be an Uncertainty, got {uncertainty!r}")
        if not math.isclose(grid.cell_size, robot.cell_size):
            raise ConfigError(
                f"grid cell size {grid.cell_size} m differs from RobotModel.cell_size "
                f"{robot.cell_size} m"
            )
        self.grid = grid
        self.robot = robot
        self.uncertainty = uncertainty
        c = robot.cell_size
        self._walls = (
            np.concatenate(
                [blocked_rectangles(grid), border_rectangles(grid.width, grid.height)]
            ).astype(np.float64)
            * c
        )
        h = c if separation_horizon is None else float(separation_horizon)
        if not (h > 0 and math.isfinite(h)):
            raise ConfigError(f"separation_horizon must be > 0 m, got {separation_horizon!r}")
        self.separation_horizon = h
        # Verlet neighbour list: pairs closer than h + skin, rebuilt once a robot moved skin/2
        self._skin = 0.4 * h
        reach = h + self._skin
        self._nbx = int(math.ceil(grid.width * c / reach)) + 2
        self._nby = int(math.ceil(grid.height * c / reach)) + 2
        self._head = np.full(self._nbx * self._nby, -1, dtype=np.int64)
        dt = self._dt = robot.control_dt
        dw = robot.max_angular_acceleration * dt
        self._limits = np.array(
            [
                dt,
                robot.max_speed,
                robot.max_acceleration * dt,
                robot.max_deceleration * dt,
                robot.max_angular_speed,
                dw if math.isfinite(dw) else 1e300,
            ]
        )
        set_layout = pb.get_body_layout(_SET_FIELDS)
        get_layout = pb.get_body_layout(_GET_FIELDS)
        self._set_stride = set_layout.float_stride
        self._set_vel = set_layout[pb.BodyFields.VELOCITY][0]
        self._set_ang = set_layout[pb.BodyFields.ANGULAR_VELOCITY][0]
        self._get_stride = get_layout.float_stride
        self._get_ang = get_layout[pb.BodyFields.ANGLE][0]
        self._get_pos = get_layout[pb.BodyFields.POSITION][0]
        self.space: pymunk.Space | None = None
        self._n = 0

    # ---- episode ---------------------------------------------------------------------------

    def reset(
        self,
        positions: np.ndarray,
        angles: np.ndarray,
        seed: int | np.random.Generator | None = None,
    ) -> None:
        """Place the robots and rebuild the pymunk space; time and counters restart at 0.

        Args:
            positions: ``[N, 2]`` disc centres, metres; each must lie in a free cell.
            angles: ``[N]`` headings, radians.
            seed: seed or generator for the uncertainty model (required when there is one).

        Raises:
            ConfigError: on wrong shapes, non-finite values, a robot outside the free cells,
                or a missing seed for the uncertainty model.
        """
        pos = np.array(positions, dtype=np.float64)
        if pos.size == 0:
            pos = pos.reshape(0, 2)
        ang = np.array(angles, dtype=np.float64).reshape(-1)
        n = len(pos)
        if pos.ndim != 2 or pos.shape[1] != 2 or ang.shape != (n,):
            raise ConfigError(
                f"positions must be [N, 2] and angles [N]; got {np.shape(positions)} and "
                f"{np.shape(angles)}"
            )
        self._check_placement(pos, ang)
        if self.uncertainty is not None:
            if seed is None:
                raise ConfigError("World.reset needs a seed when an uncertainty model is set")
            rng = seed if isinstance(seed, np.random.Generator) else np.random.default_rng(seed)
            self.uncertainty.reset(rng, n)
        self._n = n
        self._build_space(pos, ang)
        self.time = 0.0
        self._steps = 0
        self._min_sep = math.inf
        self._pos = pos.copy()
        self._ang = np.angle(np.exp(1j * ang))
        self._prev_pos = self._pos
        self._v = np.zeros(n)
        self._w = np.zeros(n)
        self._dist_v = np.zeros((n, 2))
        self._dist_w = np.zeros(n)
        self._has_dist = False
        self._nxt = np.empty(n, dtype=np.int64)
        self._pairs = np.empty((4 * n + 16, 2), dtype=np.int64)
        for a in (self._pos, self._ang, self._v, self._w):
            a.setflags(write=False)
        self._min_sep = self._rebuild_pairs(self._pos)

    def _check_placement(self, pos: np.ndarray, ang: np.ndarray) -> None:
        """Raise ConfigError naming the first robot placed badly."""
        bad = ~(np.isfinite(pos).all(axis=1) & np.isfinite(ang))
        if bad.any():
            raise ConfigError(f"robot {int(np.argmax(bad))}: non-finite position or angle")
        cells = np.floor(pos / self.robot.cell_size).astype(np.int64)
        g = self.grid
        inside = (cells[:, 0] >= 0) & (cells[:, 0] < g.width)
        inside &= (cells[:, 1] >= 0) & (cells[:, 1] < g.height)
        ok = inside.copy()
        ok[inside] = g.free[cells[inside, 1], cells[inside, 0]]
        if not ok.all():
            i = int(np.argmin(ok))
            raise ConfigError(
                f"robot {i}: position {pos[i].tolist()} m is not in a free cell of the map"
            )

    def _build_space(self, pos: np.ndarray, ang: np.ndarray) -> None:
        """A fresh pymunk space with the walls and one disc per robot."""
        r = self.robot
        space = pymunk.Space()
        space.collision_slop = 1e-3 * r.cell_size  # default 0.1 is meant for pixel units
        for x0, y0, x1, y1 in self._walls.tolist():
            box = pymunk.Poly(space.static_body, [(x0, y0), (x1, y0), (x1, y1), (x0, y1)])
            box.collision_type = WALL_COLLISION_TYPE
            box.friction = 0.0
            box.elasticity = 0.0
            space.add(box)
        moment = pymunk.moment_for_circle(r.mass, 0.0, r.radius)
        bodies = []
        for i in range(len(pos)):
            body = pymunk.Body(r.mass, moment)
            body.position = (float(pos[i, 0]), float(pos[i, 1]))
            body.angle = float(ang[i])
            disc = pymunk.Circle(body, r.radius)
            disc.collision_type = ROBOT_COLLISION_TYPE
            disc.robot_index = i
            disc.friction = 0.0
            disc.elasticity = 0.0
            space.add(body, disc)
            bodies.append(body)
        self._cs = _Contacts(len(pos))
        self._cs.install(space)
        self.space = space
        self._order = self._native_order(bodies)
        # one record per native body: the static wall body's record stays all zero
        self._set_rec = np.zeros((self._n_native, self._set_stride))
        self._set_buf = pb.Buffer()
        self._set_buf.set_float_buf(self._set_rec.reshape(-1))
        self._get_buf = pb.Buffer()

    def _native_order(self, bodies: list[pymunk.Body]) -> np.ndarray:
        """Row of each robot's body in pymunk's batch (native iteration) order.

        Also prepares the body-id lookup used to map contacts to records.
        """
        buf = pb.Buffer()
        pb.get_space_bodies(self.space, pb.BodyFields.BODY_ID, buf)
        native = np.frombuffer(buf.int_buf(), dtype=np.uintp).copy()
        self._n_native = len(native)  # the robots plus the static body of the walls
        row = {int(body_id): k for k, body_id in enumerate(native.tolist())}
        order = np.array([row[b.id] for b in bodies], dtype=np.int64)
        is_robot = np.zeros(len(native), dtype=bool)
        is_robot[order] = True
        sort = np.argsort(native)
        self._sorted_ids = native[sort]
        self._id_rows = np.where(is_robot[sort], sort, -1).astype(np.int64)
        self._arb_buf = pb.Buffer()
        return order

    # ---- state -----------------------------------------------------------------------------

    @property
    def num_robots(self) -> int:
        """Number of robots."""
        return self._n

    @property
    def positions(self) -> np.ndarray:
        """``[N, 2]`` disc centres, metres (read-only; a new array every step)."""
        return self._pos

    @property
    def angles(self) -> np.ndarray:
        """``[N]`` headings, radians in ``(-pi, pi]`` (read-only; a new array every step)."""
        return self._ang

    @property
    def velocities(self) -> np.ndarray:
        """``[N, 2]`` actual mean velocities over the last step, m/s (contacts included).

        The displacement of the last control step divided by its length (zeros after reset).
        """
        return (self._pos - self._prev_pos) * self.robot.control_rate

    @property
    def speeds(self) -> np.ndarray:
        """``[N]`` forward speeds commanded in the last step after the limits, m/s."""
        return self._v

    @property
    def angular_speeds(self) -> np.ndarray:
        """``[N]`` turn rates commanded in the last step after the limits, rad/s."""
        return self._w

    @property
    def contacts(self) -> int:
        """Robot-robot contact begin events since reset."""
        return self._cs.robot

    @property
    def wall_contacts(self) -> int:
        """Robot-wall contact begin events since reset."""
        return self._cs.wall

    @property
    def contacts_per_robot(self) -> np.ndarray:
        """``[N]`` contact begin events (with robots or walls) each robot took part in."""
        return self._cs.per_robot.copy()

    @property
    def contact_log(self) -> list[tuple[float, int, int]]:
        """Every contact begin event since reset: ``(time s, robot i, robot j)``.

        ``i < j`` for robot-robot contacts; ``j = -1`` for a robot-wall contact. The time is
        the end of the physics step in which the contact began.
        """
        return list(self._cs.log)

    @property
    def touching(self) -> int:
        """Number of robot-robot and robot-wall pairs in contact now."""
        return self._cs.touching

    @property
    def min_separation(self) -> float:
        """Smallest centre distance between two robots seen since reset, metres.

        Sampled after every control step and at every robot-robot contact begin event
        (physics-substep resolution). Guarantee: whenever two robots are closer than
        :attr:`separation_horizon` (default one cell) at a control step, their distance is
        included, so a minimum below the horizon is exact (at control-step sampling; between
        samples two robots close in by at most ``2 max_speed control_dt``). Values at or above
        the horizon are upper bounds; ``inf`` with fewer than 2 robots or when no two robots
        were ever near each other.

        How: a Verlet neighbour list of all pairs closer than ``horizon + skin`` (skin = 0.4
        horizon), built with a cell list in O(N) and rebuilt whenever some robot has moved
        more than ``skin / 2`` since; in between only the listed pairs are measured. No
        O(N^2) work at any step.
        """
        return min(self._min_sep, self._cs.min_sep)

    # ---- stepping --------------------------------------------------------------------------

    def apply_disturbance(
        self, velocity: np.ndarray | None = None, angular_velocity: np.ndarray | None = None
    ) -> None:
        """Add body-velocity offsets for the next control step only (after the limits).

        Models external effects (pushes, wheel slip): the offset moves the body but is not
        seen as commanded speed; the controller corrects the resulting pose error. Calls
        before one step accumulate.

        Args:
            velocity: ``[N, 2]`` m/s in world coordinates (any direction), or ``None``.
            angular_velocity: ``[N]`` rad/s, or ``None``.
        """
        n = self._n
        if velocity is not None:
            vel = np.asarray(velocity, dtype=np.float64)
            if vel.shape != (n, 2) or not np.isfinite(vel).all():
                raise ConfigError(f"velocity offsets must be finite [{n}, 2], got {vel.shape}")
            self._dist_v += vel
            self._has_dist = True
        if angular_velocity is not None:
            w = np.asarray(angular_velocity, dtype=np.float64)
            if w.shape != (n,) or not np.isfinite(w).all():
                raise ConfigError(f"angular offsets must be finite [{n}], got {w.shape}")
            self._dist_w += w
            self._has_dist = True

    def step(self, v_cmd: np.ndarray, w_cmd: np.ndarray) -> None:
        """Advance one control step (``robot.control_dt`` s = ``physics_substeps`` steps).

        Args:
            v_cmd: ``[N]`` requested forward speeds, m/s (limited to ``[0, max_speed]`` and by
                the acceleration/deceleration limits relative to :attr:`speeds`).
            w_cmd: ``[N]`` requested turn rates, rad/s (limited by ``max_angular_speed`` and
                ``max_angular_acceleration``).

        Raises:
            ExecutionError: if :meth:`reset` was not called, a shape is wrong, or a command is
                not finite (naming the robot and time).
        """
        if self.space is None:
            raise ExecutionError("World.step called before World.reset")
        n = self._n
        v_cmd = np.asarray(v_cmd, dtype=np.float64)
        w_cmd = np.asarray(w_cmd, dtype=np.float64)
        if v_cmd.shape != (n,) or w_cmd.shape != (n,):
            raise ExecutionError(
                f"v_cmd and w_cmd must have shape ({n},), got {v_cmd.shape} and {w_cmd.shape}"
            )
        dt = self._dt
        if self.uncertainty is not None:
            v_cmd, w_cmd = self.uncertainty.apply(self.time, dt, v_cmd, w_cmd)
            d = self.uncertainty.disturbance(self.time, dt, self._ang)
            if d is not None:
                self.apply_disturbance(*d)
        v_out = np.empty(n)
        w_out = np.empty(n)
        bad = kernels.limit_and_pack(
            v_cmd, w_cmd, self._v, self._w, self._ang, self._limits, self._dist_v, self._dist_w,
            self._order, self._set_rec, self._set_vel, self._set_ang, v_out, w_out,
        )  # fmt: skip
        if bad >= 0:
            raise ExecutionError(
                f"robot {bad}: non-finite command v={v_cmd[bad]!r}, w={w_cmd[bad]!r} "
                f"at t={self.time:.3f} s"
            )
        if self._cs.touching > 0:
            self._block_contacts()
        if self._has_dist:
            self._dist_v[:] = 0.0
            self._dist_w[:] = 0.0
            self._has_dist = False
        space = self.space
        pb.set_space_bodies(space, _SET_FIELDS, self._set_buf)
        pdt = self.robot.physics_dt
        for k in range(self.robot.physics_substeps):
            self._cs.time = self.time + (k + 1) * pdt
            space.step(pdt)
        self._read_state(v_out, w_out)
        self._steps += 1
        self.time = float(self._steps * dt)

    def _block_contacts(self) -> None:
        """Stop commanded motion into touching obstacles (see kernels.block_contacts)."""
        buf = self._arb_buf
        buf.clear()
        pb.get_space_arbiters(self.space, _ARB_FIELDS, buf)
        ints = np.frombuffer(buf.int_buf(), dtype=np.uintp)
        k = len(ints) // _ARB_LAYOUT.int_stride
        if k == 0:
            return
        ints = ints.reshape(k, _ARB_LAYOUT.int_stride)
        floats = np.frombuffer(buf.float_buf(), dtype=np.float64).reshape(k, -1)
        kernels.block_contacts(
            self._set_rec, self._set_vel, ints, _ARB_INT_COLS, floats, _ARB_FLOAT_COLS[0],
            self._sorted_ids, self._id_rows, 2,
        )  # fmt: skip

    def _read_state(self, v_out: np.ndarray, w_out: np.ndarray) -> None:
        """Bulk-read the bodies into fresh read-only arrays and update the separation."""
        n = self._n
        buf = self._get_buf
        buf.clear()
        pb.get_space_bodies(self.space, _GET_FIELDS, buf)
        rec = np.frombuffer(buf.float_buf(), dtype=np.float64)
        rec = rec.reshape(self._n_native, self._get_stride)
        pos = np.empty((n, 2))
        ang = np.empty(n)
        d = kernels.unpack_and_separation(
            rec, self._order, self._get_ang, self._get_pos, pos, ang, self._ref_pos,
            self._pairs, self._npairs, 0.5 * self._skin,
        )  # fmt: skip
        if d < 0.0:
            d = self._rebuild_pairs(pos)
        if d < self._min_sep:
            self._min_sep = d
        for a in (pos, ang, v_out, w_out):
            a.setflags(write=False)
        self._prev_pos = self._pos
        self._pos, self._ang, self._v, self._w = pos, ang, v_out, w_out

    def _rebuild_pairs(self, pos: np.ndarray) -> float:
        """Rebuild the neighbour list at ``pos``; returns the smallest distance found, m."""
        self._ref_pos = pos
        self._npairs = 0
        if self._n < 2:
            return math.inf
        reach = self.separation_horizon + self._skin
        while True:
            count, best = kernels.neighbour_pairs(
                pos, reach, self._nbx, self._nby, self._head, self._nxt, self._pairs
            )
            if count <= len(self._pairs):
                self._npairs = count
                return best
            self._pairs = np.empty((2 * count, 2), dtype=np.int64)
