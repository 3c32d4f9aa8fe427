"""External velocity offsets (pushes) accumulated for the World's next control step."""

from __future__ import annotations

import numpy as np

from mapf_gym.errors import ConfigError


class Pushes:
    """Body-velocity offsets for ``n`` robots, summed until :meth:`clear`.

    Attributes:
        velocity: ``[N, 2]`` m/s in world coordinates.
        angular: ``[N]`` rad/s.
        pending: whether any offset was added since the last :meth:`clear`.
    """

    def __init__(self, n: int) -> None:
        self.velocity = np.zeros((n, 2))
        self.angular = np.zeros(n)
        self.pending = False

    def add(self, velocity: np.ndarray | None, angular_velocity: np.ndarray | None) -> None:
        """Add finite offsets (``None`` adds nothing); ConfigError on a wrong shape."""
        n = len(self.angular)
        if velocity is not None:
            vel = np.asarray(velocity, dtype=np.float64)
            if vel.shape != (n, 2) or not np.isfinite(vel).all():
                raise ConfigError(f"velocity offsets must be finite [{n}, 2], got {vel.shape}")
            self.velocity += vel
            self.pending = True
        if angular_velocity is not None:
            w = np.asarray(angular_velocity, dtype=np.float64)
            if w.shape != (n,) or not np.isfinite(w).all():
                raise ConfigError(f"angular offsets must be finite [{n}], got {w.shape}")
            self.angular += w
            self.pending = True

    def clear(self) -> None:
        """Zero the offsets once a step has applied them."""
        if self.pending:
            self.velocity[:] = 0.0
            self.angular[:] = 0.0
            self.pending = False
