"""Execution uncertainty: seeded, composable perturbations of the robots' motion.

Every model draws only from the :class:`numpy.random.Generator` handed to :meth:`reset`, so
the same seed reproduces the same execution. The :class:`mapf_gym.sim.World` calls the hooks
each control step when given ``uncertainty=...``:

1. :meth:`Uncertainty.apply` perturbs the *commands* before the World enforces the speed,
   acceleration and turn-rate limits (a delayed robot therefore brakes at the deceleration
   limit, and noisy speeds never exceed the limits);
2. :meth:`Uncertainty.disturbance` returns errors in *executing* this step's limited commands
   (wheel slip, drift), as body-velocity offsets added for that one control step; they are
   zero for a robot commanded to rest, and the controller corrects the resulting pose errors
   in the following steps;
3. :meth:`Uncertainty.release_delay` is for the executor: the communication latency (s)
   between an action's completion and the release of the actions that depend on it.

Safety: a controller's stopping curve bounds the robot's actual motion only if the
perturbations respect it, so :meth:`mapf_gym.sim.World.step` takes an optional per-robot
ceiling (``v_ceiling=``, e.g. :attr:`mapf_gym.sim.MotionController.speed_ceiling`) that
bounds the forward speed after steps 1 and 2: noise may make a robot slower or faster than
commanded, but never faster than the speed from which it can still stop at its target.

Ownership: a model keeps its episode state (random stream, delays, noise factors) on itself,
so the object given to a World (or to ``execute`` / ``make_executor``) is a template: each
World deep-copies it, and several live Worlds or executors built from one model never share
state. Read a running episode's state on ``world.uncertainty``.

Models: :class:`RandomDelay`, :class:`SpeedNoise`, :class:`ActuationDisturbance`,
:class:`CommunicationLatency`, combined with :class:`Composite` or ``+``. The default
everywhere is no uncertainty (``None``).

Example:
    >>> import numpy as np
    >>> model = RandomDelay(prob_per_second=0.1, duration=2.0) + SpeedNoise(std=0.05)
    >>> model.reset(np.random.default_rng(7), num_robots=3)
    >>> v, w = model.apply(0.0, 0.1, np.full(3, 0.4), np.zeros(3))
    >>> v.shape, bool(np.all(v >= 0))
    ((3,), True)
"""

from __future__ import annotations

from collections.abc import Iterable

import numpy as np

from mapf_gym.errors import ConfigError
from mapf_gym.numbers import check_non_negative
from mapf_gym.robot import RobotModel


class Uncertainty:
    """Base class: no effect. Subclasses override the hooks they need."""

    def reset(
        self, rng: np.random.Generator, num_robots: int, robot: RobotModel | None = None
    ) -> None:
        """Start a new episode for ``num_robots`` robots, drawing only from ``rng``.

        Args:
            rng: the only source of randomness of the episode.
            num_robots: number of robots.
            robot: the robots' model (its limits scale motion-relative errors); default
                :class:`~mapf_gym.robot.RobotModel` ``()``.
        """
        if not isinstance(rng, np.random.Generator):
            raise ConfigError(f"uncertainty needs a numpy Generator, got {type(rng).__name__}")
        self.rng = rng
        self.num_robots = int(num_robots)
        self.robot = RobotModel() if robot is None else robot

    def apply(
        self, time: float, dt: float, v_cmd: np.ndarray, w_cmd: np.ndarray
    ) -> tuple[np.ndarray, np.ndarray]:
        """Perturbed ``(v_cmd, w_cmd)`` (m/s, rad/s) for the step ``[time, time + dt)`` (s).

        Implementations must not modify the input arrays in place.
        """
        return v_cmd, w_cmd

    def disturbance(
        self,
        time: float,
        dt: float,
        angles: np.ndarray,
        speeds: np.ndarray | None = None,
        angular_speeds: np.ndarray | None = None,
    ) -> tuple[np.ndarray, np.ndarray] | None:
        """Body-velocity offsets ``([N, 2] m/s, [N] rad/s)`` for this step, or ``None``.

        Args:
            time: start of the step, seconds.
            dt: step length, seconds.
            angles: ``[N]`` headings, radians.
            speeds: ``[N]`` forward speeds commanded for this step after the limits, m/s
                (``None``: unknown; motion-relative models then assume full speed).
            angular_speeds: ``[N]`` turn rates commanded after the limits, rad/s.

        Implementations must not modify the input arrays.
        """
        return None

    def release_delay(self, n: int) -> np.ndarray:
        """``[n]`` communication latencies, seconds (zeros unless a latency model)."""
        return np.zeros(int(n))

    def __add__(self, other: Uncertainty) -> Composite:
        if not isinstance(other, Uncertainty):
            return NotImplemented
        return Composite([self, other])

    def __repr__(self) -> str:
        hidden = ("rng", "num_robots", "robot")
        params = ", ".join(
            f"{k}={v!r}" for k, v in vars(self).items() if k not in hidden and k[0] != "_"
        )
        return f"{type(self).__name__}({params})"


class RandomDelay(Uncertainty):
    """A robot stops for ``duration`` seconds, starting with probability ``prob_per_second``.

    Delays start as a Poisson process of rate ``prob_per_second`` (1/s) per robot while the
    robot is not already delayed (probability ``1 - exp(-p dt)`` per control step). A delayed
    robot is commanded to stop (``v = w = 0``; it brakes at the deceleration limit). The
    long-run fraction of time spent delayed is ``p d / (1 + p d)`` (about ``p d`` when small).

    Args:
        prob_per_second: delay rate ``p``, 1/s.
        duration: delay length ``d``, seconds.
    """

    def __init__(self, prob_per_second: float, duration: float):
        self.prob_per_second = check_non_negative("prob_per_second", prob_per_second)
        self.duration = check_non_negative("duration", duration)

    def reset(
        self, rng: np.random.Generator, num_robots: int, robot: RobotModel | None = None
    ) -> None:
        """Start a new episode: nobody is delayed."""
        super().reset(rng, num_robots, robot)
        self._until = np.full(self.num_robots, -np.inf)

    def delayed(self, time: float) -> np.ndarray:
        """``[N]`` bool: robots delayed at ``time`` (s)."""
        return self._until > time

    def apply(
        self, time: float, dt: float, v_cmd: np.ndarray, w_cmd: np.ndarray
    ) -> tuple[np.ndarray, np.ndarray]:
        """Zero the commands of delayed robots, starting new delays at random."""
        free = self._until <= time
        p = 1.0 - np.exp(-self.prob_per_second * dt)
        start = free & (self.rng.random(self.num_robots) < p)
        self._until[start] = time + self.duration
        stopped = self._until > time
        if not stopped.any():
            return v_cmd, w_cmd
        return np.where(stopped, 0.0, v_cmd), np.where(stopped, 0.0, w_cmd)


class SpeedNoise(Uncertainty):
    """Multiplicative noise on the forward speed command: ``v * f``, ``f ~ 1 + std * N(0, 1)``.

    The factor ``f`` (clipped at 0) is drawn per robot and follows an Ornstein-Uhlenbeck
    process with correlation time ``correlation_time`` seconds (0: independent every control
    step), so it models both jitter and robots that run slow or fast for a while.

    The noisy command then meets the World's limits (so never above ``max_speed``, nor
    changing faster than the acceleration limits) and, when :meth:`mapf_gym.sim.World.step`
    is given ``v_ceiling`` (the executor passes the controller's stopping curve), never above
    the ceiling: a robot may run slower or faster than commanded, but always stops before
    the end of its target. At full speed only slow-downs remain, since ``max_speed`` caps.

    Args:
        std: standard deviation of ``f``, dimensionless (e.g. 0.1 = 10 %).
        correlation_time: correlation time of ``f``, seconds.
    """

    def __init__(self, std: float, correlation_time: float = 0.0):
        self.std = check_non_negative("std", std)
        self.correlation_time = check_non_negative("correlation_time", correlation_time)

    def reset(
        self, rng: np.random.Generator, num_robots: int, robot: RobotModel | None = None
    ) -> None:
        """Start a new episode with fresh factors drawn from the stationary distribution."""
        super().reset(rng, num_robots, robot)
        self._z = self.rng.standard_normal(self.num_robots)

    def factors(self) -> np.ndarray:
        """``[N]`` current speed factors (dimensionless, >= 0)."""
        return np.maximum(1.0 + self.std * self._z, 0.0)

    def apply(
        self, time: float, dt: float, v_cmd: np.ndarray, w_cmd: np.ndarray
    ) -> tuple[np.ndarray, np.ndarray]:
        """Scale the speed commands by each robot's current factor."""
        fresh = self.rng.standard_normal(self.num_robots)
        if self.correlation_time > 0:
            rho = np.exp(-dt / self.correlation_time)
            self._z = rho * self._z + np.sqrt(1.0 - rho * rho) * fresh
        else:
            self._z = fresh
        return v_cmd * self.factors(), w_cmd


class ActuationDisturbance(Uncertainty):
    """Errors in executing the motion commands (wheel slip, uneven floor), applied after limits.

    Each control step, each robot's body gets an extra velocity ``std * s * N(0, I2)`` (m/s,
    any direction: along-track and sideways alike) and turn rate ``angular_std * q * N(0, 1)``
    (rad/s) for that one step, where ``s = |v| / max_speed`` and ``q = min(1, s + |w| /
    max_angular_speed)`` scale with the forward speed ``v`` and turn rate ``w`` commanded
    for the step (after the limits; limits from the World's
    :class:`~mapf_gym.robot.RobotModel`). So ``std`` and ``angular_std`` are the error sizes
    at full speed, and a robot commanded to rest does not move; a robot turning in place gets
    heading errors only. The commanded speeds are not changed; the controller sees the
    resulting pose errors and corrects them (the cross-track loop steers a driving robot back
    onto its line, so it still ends on its target). With a ``v_ceiling`` given to
    :meth:`mapf_gym.sim.World.step`, the along-heading part never lifts the forward speed
    above the ceiling (a slip cannot carry a robot past the end of its stopping curve).

    Being white at the control rate, the offsets make a random walk: with ``std = 0.05`` m/s
    (10 % of the default 0.5 m/s top speed) at 10 Hz the uncorrected lateral drift over a
    1 m move (about 3 s) would be about 3 cm; the controller keeps it well below that.

    Args:
        std: standard deviation of each velocity component at full speed, m/s.
        angular_std: standard deviation of the turn-rate offset at full motion, rad/s.
    """

    def __init__(self, std: float, angular_std: float = 0.0):
        self.std = check_non_negative("std", std)
        self.angular_std = check_non_negative("angular_std", angular_std)

    def disturbance(
        self,
        time: float,
        dt: float,
        angles: np.ndarray,
        speeds: np.ndarray | None = None,
        angular_speeds: np.ndarray | None = None,
    ) -> tuple[np.ndarray, np.ndarray] | None:
        """Draw this step's offsets, scaled by the commanded motion (full when unknown)."""
        n = self.num_robots
        vel = self.rng.standard_normal((n, 2))
        ang = self.rng.standard_normal(n)
        s = np.ones(n) if speeds is None else np.abs(speeds) / self.robot.max_speed
        q = s
        if angular_speeds is not None:
            q = np.minimum(s + np.abs(angular_speeds) / self.robot.max_angular_speed, 1.0)
        vel *= (self.std * s)[:, None]
        ang *= self.angular_std * q
        return vel, ang


class CommunicationLatency(Uncertainty):
    """Latency between an action's completion and the release it causes.

    Each release is delayed by ``U(mean - jitter, mean + jitter)`` seconds.

    Args:
        mean: mean latency, seconds.
        jitter: half-width of the uniform spread, seconds (``0 <= jitter <= mean``).
    """

    def __init__(self, mean: float, jitter: float = 0.0):
        self.mean = check_non_negative("mean", mean)
        self.jitter = check_non_negative("jitter", jitter)
        if self.jitter > self.mean:
            raise ConfigError(f"jitter ({jitter}) must not exceed mean ({mean}): latency >= 0")

    def release_delay(self, n: int) -> np.ndarray:
        """``[n]`` latencies, seconds."""
        if self.jitter == 0:
            return np.full(int(n), self.mean)
        return self.mean + self.jitter * self.rng.uniform(-1.0, 1.0, int(n))


class Composite(Uncertainty):
    """Several models at once: commands pass through each in order, offsets and latencies add.

    Each part draws from its own child generator spawned from the one given to :meth:`reset`,
    so adding a part does not change the random streams of the others.

    Args:
        parts: the models (nested composites are flattened).
    """

    def __init__(self, parts: Iterable[Uncertainty]):
        flat: list[Uncertainty] = []
        for p in parts:
            if not isinstance(p, Uncertainty):
                raise ConfigError(f"Composite parts must be Uncertainty models, got {p!r}")
            flat.extend(p.parts if isinstance(p, Composite) else [p])
        self.parts = flat

    def reset(
        self, rng: np.random.Generator, num_robots: int, robot: RobotModel | None = None
    ) -> None:
        """Reset every part with its own child generator."""
        super().reset(rng, num_robots, robot)
        if hasattr(rng, "spawn"):  # numpy >= 1.25
            children = rng.spawn(len(self.parts))
        else:
            seeds = rng.integers(0, 2**63, size=len(self.parts))
            children = [np.random.default_rng(int(s)) for s in seeds]
        for part, child in zip(self.parts, children):
            part.reset(child, num_robots, self.robot)

    def apply(
        self, time: float, dt: float, v_cmd: np.ndarray, w_cmd: np.ndarray
    ) -> tuple[np.ndarray, np.ndarray]:
        """Apply every part in order."""
        for part in self.parts:
            v_cmd, w_cmd = part.apply(time, dt, v_cmd, w_cmd)
        return v_cmd, w_cmd

    def disturbance(
        self,
        time: float,
        dt: float,
        angles: np.ndarray,
        speeds: np.ndarray | None = None,
        angular_speeds: np.ndarray | None = None,
    ) -> tuple[np.ndarray, np.ndarray] | None:
        """Sum of the parts' offsets (``None`` if no part has any)."""
        total = None
        for part in self.parts:
            d = part.disturbance(time, dt, angles, speeds, angular_speeds)
            if d is not None:
                total = d if total is None else (total[0] + d[0], total[1] + d[1])
        return total

    def release_delay(self, n: int) -> np.ndarray:
        """Sum of the parts' latencies, seconds."""
        total = np.zeros(int(n))
        for part in self.parts:
            total = total + part.release_delay(n)
        return total

    def __add__(self, other: Uncertainty) -> Composite:
        if not isinstance(other, Uncertainty):
            return NotImplemented
        return Composite([*self.parts, other])


def from_settings(
    delay_prob: float = 0.0,
    delay_duration: float = 5.0,
    speed_noise: float = 0.0,
    latency: float = 0.0,
    latency_jitter: float = 0.0,
) -> Uncertainty | None:
    """The uncertainty model of flat settings (CLI options, a study's ``[uncertainty]``).

    Args:
        delay_prob: rate of random stops, per second (0: none).
        delay_duration: length of each random stop, seconds.
        speed_noise: relative std of the forward speed (0: none).
        latency: mean communication latency, seconds (0 with no jitter: none).
        latency_jitter: half-width of the uniform latency spread, seconds.

    Returns:
        One model, their :class:`Composite`, or ``None`` when every setting is off.

    >>> from_settings() is None
    True
    >>> type(from_settings(delay_prob=0.02, latency=0.3)).__name__
    'Composite'
    """
    parts: list[Uncertainty] = []
    if delay_prob > 0:
        parts.append(RandomDelay(delay_prob, delay_duration))
    if speed_noise > 0:
        parts.append(SpeedNoise(speed_noise))
    if latency > 0 or latency_jitter > 0:
        parts.append(CommunicationLatency(latency, latency_jitter))
    if not parts:
        return None
    return parts[0] if len(parts) == 1 else Composite(parts)
