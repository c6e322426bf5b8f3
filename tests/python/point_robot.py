"""A robot whose configuration is a point: three prismatic joints along x, y, z (q = v = p).

For tests of Python tasks (``smoothstack.tasks.Task`` subclasses) where J and ė* are
chosen by the test: :class:`PyLinearTask` returns a constant J and ``e = −ref`` (gain 1), so
that the stack sees ``(J, ref)`` as a LinearTask would, but through the Python callback path.
"""

from __future__ import annotations

import numpy as np

import smoothstack as ss

_INERTIA = '<inertia ixx="1" iyy="1" izz="1" ixy="0" ixz="0" iyz="0"/>'
_LINK = '<link name="{0}"><inertial><mass value="1"/>' + _INERTIA + "</inertial></link>"
_JOINT = (
    '<joint name="{0}" type="prismatic"><parent link="{1}"/><child link="{2}"/>'
    '<axis xyz="{3}"/><limit lower="-10" upper="10" effort="100" velocity="10"/></joint>'
)
POINT_URDF = "\n".join(
    [
        '<?xml version="1.0"?>',
        '<robot name="point">',
        '<link name="base"/>',
        *(_LINK.format(n) for n in ("lx", "ly", "tip")),
        _JOINT.format("x", "base", "lx", "1 0 0"),
        _JOINT.format("y", "lx", "ly", "0 1 0"),
        _JOINT.format("z", "ly", "tip", "0 0 1"),
        "</robot>",
    ]
)


def point_robot() -> ss.Robot:
    """A fresh point robot (nq = nv = 3)."""
    return ss.Robot(POINT_URDF)


class PyLinearTask(ss.tasks.Task):
    """A Python task with a constant J and reference; ``bad`` makes it return NaN."""

    def __init__(self, name, robot, J, ref):
        J = np.atleast_2d(np.asarray(J, dtype=float))
        super().__init__(name, robot, J.shape[0])
        self.J_value, self.ref_value, self.bad = J, np.asarray(ref, dtype=float), False
        self.calls = 0

    def compute_error(self):
        self.calls += 1
        return np.full(self.dim, np.nan) if self.bad else -self.ref_value

    def compute_jacobian(self):
        return self.J_value


class PyCoordinateTask(ss.tasks.Task):
    """A Python task on one coordinate of the point: e = q[row] − target, J = e_row."""

    def __init__(self, name, robot, row, target=0.0):
        super().__init__(name, robot, 1)
        self.row, self.target, self.bad = row, target, False

    def compute_error(self):
        if self.bad:
            return np.array([np.nan])
        return np.array([self.robot.q[self.row] - self.target])

    def compute_jacobian(self):
        J = np.zeros((1, 3))
        J[0, self.row] = 1.0
        return J
