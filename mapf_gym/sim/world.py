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
commanded one comes from a contact (counted), an explicit disturbance, or the uncertainty
model's execution errors (zero for a robot commanded to rest).
"""

from __future__ import annotations

import copy
import math

import numpy as np
import pymunk

from mapf_gym.errors import ConfigError, ExecutionError
from mapf_gym.maps.grid import GridMap
from mapf_gym.robot import RobotModel
from mapf_gym.seeding import np_random
from mapf_gym.sim import kernels
from mapf_gym.sim.bodies import BodyBatch
from mapf_gym.sim.commands import checked_commands, command_limits, disturbance_offsets
from mapf_gym.sim.contacts import ContactBlocker, ContactTracker, build_space
from mapf_gym.sim.placement import check_placement
from mapf_gym.sim.pushes import Pushes
from mapf_gym.sim.separation import NeighbourList
from mapf_gym.sim.uncertainty import Uncertainty
from mapf_gym.sim.walls import blocked_rectangles, border_rectangles


class World:
    r"""Robots on a grid map, simulated with pymunk. Call :meth:`reset` before stepping.

    Args:
        grid: the map; blocked cells become walls, the map's outside too.
        robot: physical parameters, limits and rates.
        uncertainty: optional perturbation model (see :mod:`mapf_gym.sim.uncertainty`),
            applied by :meth:`step`; needs a seed at :meth:`reset`. The object passed is a
            template: the World keeps its own deep copy (as does every other World built
            from it), so several live Worlds never share random streams or episode state.
        separation_horizon: bin size (m) of the minimum-separation check; separations below
            it are tracked exactly (default: one cell).

    Attributes:
        grid, robot: as given.
        uncertainty: the World's own copy of the model (``None`` for none); read its episode
            state (e.g. ``RandomDelay.delayed``) here, not on the template. Assigning a model
            stores a copy too (it takes effect at the next :meth:`reset`).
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
        if not math.isclose(grid.cell_size, robot.cell_size):
            raise ConfigError(
                f"grid cell size {grid.cell_size} m differs from RobotModel.cell_size "
                f"{robot.cell_size} m"
            )
        self.grid = grid
        self.robot = robot
        self.uncertainty = uncertainty  # a deep copy: see the property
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
        self._neighbours = NeighbourList(grid.width * c, grid.height * c, h)
        self._dt = robot.control_dt
        self._limits = command_limits(robot)
        self._bodies = BodyBatch()
        self.space: pymunk.Space | None = None
        self._n = 0

    # ---- episode ---------------------------------------------------------------------------

    @property
    def uncertainty(self) -> Uncertainty | None:
        """The World's own uncertainty model (a copy of the one given), or ``None``."""
        return self._uncertainty

    @uncertainty.setter
    def uncertainty(self, model: Uncertainty | None) -> None:
        if model is not None and not isinstance(model, Uncertainty):
            raise ConfigError(f"uncertainty must be an Uncertainty, got {model!r}")
        try:
            own = None if model is None else copy.deepcopy(model)
        except (TypeError, copy.Error) as exc:  # e.g. a custom model holding a file handle
            raise ConfigError(f"uncertainty model {model!r} cannot be deep-copied: {exc}") from exc
        self._template = model
        self._uncertainty = own

    def owns_model(self, model: Uncertainty | None) -> bool:
        """Whether ``model`` is this World's uncertainty model or the template it copies."""
        return model is self._uncertainty or model is self._template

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
        check_placement(self.grid, self.robot.cell_size, pos, ang)
        if self.uncertainty is not None:
            if seed is None:
                raise ConfigError("World.reset needs a seed when an uncertainty model is set")
            self.uncertainty.reset(np_random(seed), n, self.robot)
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
        self._pushes = Pushes(n)
        self._trig = np.full((n, 3), np.nan)  # (angle, cos, sin) cache of the motion direction
        for a in (self._pos, self._ang, self._v, self._w):
            a.setflags(write=False)
        self._neighbours.reset(n)
        self._min_sep = self._neighbours.rebuild(self._pos)

    def _build_space(self, pos: np.ndarray, ang: np.ndarray) -> None:
        """A fresh pymunk space, contact callbacks and the batch buffers."""
        self.space, bodies = build_space(self._walls, self.robot, pos, ang)
        self._cs = ContactTracker(len(pos))
        self._cs.install(self.space)
        self._bodies.attach(self.space, bodies)
        self._blocker = ContactBlocker(self._bodies.native, self._bodies.order)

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

        How: a Verlet neighbour list (:class:`~mapf_gym.sim.separation.NeighbourList`) of all
        pairs closer than ``horizon + skin`` (skin = 0.4 horizon), built with a cell list in
        O(N) and rebuilt whenever some robot has moved more than ``skin / 2`` since; in
        between only the listed pairs are measured. No O(N^2) work at any step.
        """
        return min(self._min_sep, self._cs.min_sep)

    # ---- stepping --------------------------------------------------------------------------

    def apply_disturbance(
        self, velocity: np.ndarray | None = None, angular_velocity: np.ndarray | None = None
    ) -> None:
        """Add body-velocity offsets for the next control step only (after the limits).

        Models external effects (pushes): the offset moves the body, whatever its commands,
        but is not seen as commanded speed; the controller corrects the resulting pose error.
        Calls before one step accumulate. (Errors in executing the commands, which vanish at
        rest, come from the uncertainty model's ``disturbance`` hook instead.)

        Args:
            velocity: ``[N, 2]`` m/s in world coordinates (any direction), or ``None``.
            angular_velocity: ``[N]`` rad/s, or ``None``.
        """
        self._pushes.add(velocity, angular_velocity)

    def step(
        self, v_cmd: np.ndarray, w_cmd: np.ndarray, *, v_ceiling: np.ndarray | None = None
    ) -> None:
        """Advance one control step (``robot.control_dt`` s = ``physics_substeps`` steps).

        Order: the uncertainty model perturbs the commands, the ceilings cap the forward
        speeds, the limits apply, then the model's execution errors are added (their
        along-heading part also within the ceilings), as are :meth:`apply_disturbance`'s
        external offsets (not capped: a push is not a motion command).

        Args:
            v_cmd: ``[N]`` requested forward speeds, m/s (limited to ``[0, max_speed]`` and by
                the acceleration/deceleration limits relative to :attr:`speeds`).
            w_cmd: ``[N]`` requested turn rates, rad/s (limited by ``max_angular_speed`` and
                ``max_angular_acceleration``).
            v_ceiling: optional ``[N]`` hard ceilings on the forward speed after the
                uncertainty model, m/s (e.g. :attr:`MotionController.speed_ceiling`, the
                stopping curve towards each robot's target). Only the deceleration limit can
                keep a robot above its ceiling (it cannot brake harder).

        Raises:
            ExecutionError: if :meth:`reset` was not called, a shape is wrong, or a command or
                ceiling is not finite (naming the robot and time).
        """
        if self.space is None:
            raise ExecutionError("World.step called before World.reset")
        n = self._n
        v_cmd, w_cmd, ceil = checked_commands(n, v_cmd, w_cmd, v_ceiling)
        dt = self._dt
        unc = self.uncertainty
        if unc is not None:
            v_cmd, w_cmd = unc.apply(self.time, dt, v_cmd, w_cmd)
        v_out = np.empty(n)
        w_out = np.empty(n)
        b, p = self._bodies, self._pushes
        bad = kernels.limit_and_pack(
            v_cmd, w_cmd, self._v, self._w, self._ang, self._limits, p.velocity, p.angular,
            b.order, b.set_rec, b.set_vel, b.set_ang, v_out, w_out, self._trig, ceil,
        )  # fmt: skip
        if bad < 0 and unc is not None:
            d = unc.disturbance(self.time, dt, self._ang, v_out, w_out)
            if d is not None:
                bad = kernels.add_motion_error(
                    *disturbance_offsets(d, n), self._ang, v_out, w_out, dt, b.order, b.set_rec,
                    b.set_vel, b.set_ang, self._trig, ceil,
                )  # fmt: skip
        if bad >= 0:
            c = ceil[bad] if len(ceil) else None
            raise ExecutionError(
                f"robot {bad}: non-finite command v={v_cmd[bad]!r}, w={w_cmd[bad]!r}, ceiling "
                f"{c!r} or disturbance at t={self.time:.3f} s"
            )
        if self._cs.touching > 0:
            self._blocker(self.space, b.set_rec, b.set_vel)
        self._pushes.clear()
        space = self.space
        b.push(space)
        pdt = self.robot.physics_dt
        for k in range(self.robot.physics_substeps):
            self._cs.time = self.time + (k + 1) * pdt
            space.step(pdt)
        self._read_state(v_out, w_out)
        self._steps += 1
        self.time = float(self._steps * dt)

    def _read_state(self, v_out: np.ndarray, w_out: np.ndarray) -> None:
        """Bulk-read the bodies into fresh read-only arrays and update the separation."""
        n = self._n
        b = self._bodies
        rec = b.pull(self.space)
        pos = np.empty((n, 2))
        ang = np.empty(n)
        nl = self._neighbours
        d = kernels.unpack_and_separation(
            rec, b.order, b.get_ang, b.get_pos, pos, ang, nl.ref, nl.pairs, nl.count,
            nl.half_skin,
        )  # fmt: skip
        if d < 0.0:
            d = nl.rebuild(pos)
        if d < self._min_sep:
            self._min_sep = d
        for a in (pos, ang, v_out, w_out):
            a.setflags(write=False)
        self._prev_pos = self._pos
        self._pos, self._ang, self._v, self._w = pos, ang, v_out, w_out
