"""Bulk I/O of the robots' pymunk bodies through ``pymunk.batch``, in robot order.

pymunk lists a space's bodies in its own (native) order, the static wall body among them.
:class:`BodyBatch` maps robot ``i`` to its native record (:attr:`BodyBatch.order`) and keeps
the two flat float buffers the World exchanges with pymunk every control step: velocities
in (m/s, rad/s) and poses out (m, rad).
"""

from __future__ import annotations

import numpy as np
import pymunk
import pymunk.batch as pb

SET_FIELDS = pb.BodyFields.VELOCITY | pb.BodyFields.ANGULAR_VELOCITY
GET_FIELDS = pb.BodyFields.ANGLE | pb.BodyFields.POSITION


class BodyBatch:
    """The batch layouts of the World's body records and, once attached, one space's buffers.

    Attributes:
        set_stride, set_vel, set_ang: floats per record written and the offsets of the
            velocity (x, y, m/s) and angular velocity (rad/s) in it.
        get_stride, get_ang, get_pos: floats per record read and the offsets of the angle
            (rad) and position (x, y, m) in it.
        native: ``[M]`` pymunk body ids in native order (robots and the static body).
        order: ``[N]`` native record index of each robot.
        set_rec: ``[M, set_stride]`` records written by :meth:`push` (the static body's row
            stays zero).
    """

    def __init__(self) -> None:
        set_layout = pb.get_body_layout(SET_FIELDS)
        get_layout = pb.get_body_layout(GET_FIELDS)
        self.set_stride = set_layout.float_stride
        self.set_vel = set_layout[pb.BodyFields.VELOCITY][0]
        self.set_ang = set_layout[pb.BodyFields.ANGULAR_VELOCITY][0]
        self.get_stride = get_layout.float_stride
        self.get_ang = get_layout[pb.BodyFields.ANGLE][0]
        self.get_pos = get_layout[pb.BodyFields.POSITION][0]

    def attach(self, space: pymunk.Space, bodies: list[pymunk.Body]) -> None:
        """Index ``space``'s native records by robot (``bodies[i]`` is robot ``i``)."""
        buf = pb.Buffer()
        pb.get_space_bodies(space, pb.BodyFields.BODY_ID, buf)
        self.native = np.frombuffer(buf.int_buf(), dtype=np.uintp).copy()
        row = {int(body_id): k for k, body_id in enumerate(self.native.tolist())}
        self.order = np.array([row[b.id] for b in bodies], dtype=np.int64)
        self.set_rec = np.zeros((len(self.native), self.set_stride))
        self._set_buf = pb.Buffer()
        self._set_buf.set_float_buf(self.set_rec.reshape(-1))
        self._get_buf = pb.Buffer()

    def push(self, space: pymunk.Space) -> None:
        """Write :attr:`set_rec` into the bodies' velocities."""
        pb.set_space_bodies(space, SET_FIELDS, self._set_buf)

    def pull(self, space: pymunk.Space) -> np.ndarray:
        """The bodies' poses now: ``[M, get_stride]`` records in native order (a view)."""
        buf = self._get_buf
        buf.clear()
        pb.get_space_bodies(space, GET_FIELDS, buf)
        rec = np.frombuffer(buf.float_buf(), dtype=np.float64)
        return rec.reshape(len(self.native), self.get_stride)
