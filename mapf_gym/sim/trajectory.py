"""Recorded robot motion, shared by the executor (which records it) and the renderers."""

from __future__ import annotations

import math
import os
import zipfile
import zlib
from dataclasses import dataclass
from pathlib import Path

import numpy as np
from numpy.lib.npyio import NpzFile

from mapf_gym.errors import ConfigError, DataFormatError, DataNotFoundError

#: The arrays a saved trajectory must hold (``goals`` and ``finished`` are optional).
_REQUIRED = ("times", "positions", "angles", "radius")


@dataclass(frozen=True, eq=False)
class Trajectory:
    """Robot poses sampled over time.

    Attributes:
        times: float array ``[T]`` of sample times, seconds, increasing.
        positions: float array ``[T, robots, 2]`` of disc centres (x, y), metres, in the world
            frame (cell (x, y) is centred at (x + 0.5, y + 0.5); y grows downwards).
        angles: float array ``[T, robots]`` of headings, radians (0 = +x / east, pi/2 = +y /
            south; see :mod:`mapf_gym.aliases`).
        radius: robot disc radius, metres.
        goals: int array ``[robots, 2]`` of goal cells (x, y), or ``None``.
        finished: bool array ``[T, robots]``, True once a robot has finished, or ``None``.

    Raises:
        ConfigError: on inconsistent shapes, non-finite or decreasing times, or a radius
            that is not a positive finite number. (Positions are not checked: a renderer
            names the robot with a non-finite pose.)
    """

    times: np.ndarray  # [T] s
    positions: np.ndarray  # [T, robots, 2] m
    angles: np.ndarray  # [T, robots] rad
    radius: float = 0.175
    goals: np.ndarray | None = None  # [robots, 2] cells
    finished: np.ndarray | None = None  # [T, robots] bool

    def __post_init__(self) -> None:
        t = np.asarray(self.times, dtype=np.float64).reshape(-1)
        p = np.asarray(self.positions, dtype=np.float32)
        a = np.asarray(self.angles, dtype=np.float32)
        if p.ndim != 3 or p.shape[0] != len(t) or p.shape[2] != 2:
            raise ConfigError(f"positions must have shape [T={len(t)}, robots, 2], got {p.shape}")
        if a.shape != p.shape[:2]:
            raise ConfigError(f"angles must have shape {p.shape[:2]}, got {a.shape}")
        bad = np.flatnonzero(~np.isfinite(t) | (np.diff(t, prepend=-np.inf) < 0))
        if len(bad):
            raise ConfigError(
                "times must be finite and non-decreasing: "
                f"sample {int(bad[0])} is at {float(t[bad[0]])} s"
            )
        radius = self.radius
        if isinstance(radius, bool) or not isinstance(radius, (int, float, np.floating)):
            raise ConfigError(f"radius must be a number of metres, got {radius!r}")
        if not (radius > 0 and math.isfinite(radius)):
            raise ConfigError(f"radius must be a positive finite number of metres, got {radius!r}")
        object.__setattr__(self, "times", t)
        object.__setattr__(self, "positions", p)
        object.__setattr__(self, "angles", a)
        object.__setattr__(self, "radius", float(radius))
        if self.goals is not None:
            g = np.asarray(self.goals)
            if g.shape != (p.shape[1], 2):
                raise ConfigError(f"goals must have shape ({p.shape[1]}, 2), got {g.shape}")
            object.__setattr__(self, "goals", g)
        if self.finished is not None:
            f = np.asarray(self.finished, dtype=bool)
            if f.shape != p.shape[:2]:
                raise ConfigError(f"finished must have shape {p.shape[:2]}, got {f.shape}")
            object.__setattr__(self, "finished", f)

    @property
    def num_robots(self) -> int:
        """Number of robots."""
        return int(self.positions.shape[1])

    @property
    def duration(self) -> float:
        """Time of the last sample, seconds."""
        return float(self.times[-1]) if len(self.times) else 0.0

    def __len__(self) -> int:
        return int(len(self.times))

    def resample(self, fps: float) -> Trajectory:
        """Poses at a fixed rate of ``fps`` samples per second (linear interpolation).

        Raises:
            ConfigError: if ``fps`` is not a positive finite number.
        """
        if not (isinstance(fps, (int, float, np.number)) and 0 < fps < math.inf):
            raise ConfigError(f"fps must be a positive finite number, got {fps!r}")
        if len(self.times) < 2:
            return self
        new_t = np.arange(self.times[0], self.times[-1] + 1e-9, 1.0 / fps)
        idx = np.clip(np.searchsorted(self.times, new_t, side="right") - 1, 0, len(self.times) - 2)
        t0, t1 = self.times[idx], self.times[idx + 1]
        w = np.clip((new_t - t0) / np.maximum(t1 - t0, 1e-12), 0.0, 1.0)[:, None]
        pos = self.positions[idx] * (1 - w[..., None]) + self.positions[idx + 1] * w[..., None]
        da = np.angle(np.exp(1j * (self.angles[idx + 1] - self.angles[idx])))
        ang = self.angles[idx] + w * da
        fin = None if self.finished is None else self.finished[idx]
        return Trajectory(new_t, pos, ang, self.radius, self.goals, fin)

    def save(self, path: str | os.PathLike[str]) -> Path:
        """Save as a compressed ``.npz`` file; returns the path written.

        numpy appends ``.npz`` to a path without that suffix; the returned path says so.

        Raises:
            ConfigError: if the file cannot be written (naming the path and the reason).
        """
        extra = {} if self.goals is None else {"goals": self.goals}
        if self.finished is not None:
            extra["finished"] = self.finished
        out = Path(path)
        if out.suffix != ".npz":
            out = out.with_name(out.name + ".npz")
        try:
            np.savez_compressed(
                out,
                times=self.times,
                positions=self.positions,
                angles=self.angles,
                radius=self.radius,
                **extra,
            )
        except OSError as exc:
            raise ConfigError(f"cannot write trajectory {out}: {exc.strerror or exc}") from exc
        return out

    @classmethod
    def load(cls, path: str | os.PathLike[str]) -> Trajectory:
        """Load a trajectory saved by :meth:`save`.

        Raises:
            DataNotFoundError: if the file does not exist.
            DataFormatError: if it is not a trajectory ``.npz`` file (not a zip archive,
                truncated, an array missing or of the wrong shape), naming the file.
        """
        path = Path(path)
        if not path.exists():
            raise DataNotFoundError(f"{path}: trajectory file not found")
        if path.is_dir():
            raise DataFormatError("is a directory, not a trajectory .npz file", path)
        try:
            data = np.load(path)
            if not isinstance(data, NpzFile):
                raise DataFormatError("a single .npy array, not a trajectory .npz file", path)
            with data:
                missing = [k for k in _REQUIRED if k not in data]
                if missing:
                    raise DataFormatError(f"no {', '.join(missing)} array in the archive", path)
                return cls(
                    data["times"],
                    data["positions"],
                    data["angles"],
                    float(data["radius"]),
                    data["goals"] if "goals" in data else None,
                    data["finished"] if "finished" in data else None,
                )
        except DataFormatError:
            raise
        except ConfigError as exc:
            raise DataFormatError(str(exc), path) from exc
        except (OSError, EOFError, ValueError, TypeError, zipfile.BadZipFile, zlib.error) as exc:
            reason = str(exc) or type(exc).__name__
            raise DataFormatError(f"not a readable trajectory .npz file ({reason})", path) from exc
