"""Robot tasks on Pinocchio: one class per module.

Every task has a ``name``, a number of rows ``dim``, a ``gain`` (1/s), an optional
``feedforward`` and ``damping``, and, once its robot has been updated at ``q``,
``compute_error(robot)``, ``compute_jacobian(robot)`` (``∂e/∂q`` in the tangent space)
and ``compute_reference(robot)`` (``−gain·e + feedforward``).
"""

from __future__ import annotations

from .base import Task, parse_mask
from .com import ComTask
from .frame import FrameTask
from .joint import JointSpaceTask, JointTask
from .posture import PostureTask
from .relative_frame import RelativeFrameTask

__all__ = [
    "ComTask",
    "FrameTask",
    "JointSpaceTask",
    "JointTask",
    "PostureTask",
    "RelativeFrameTask",
    "Task",
    "parse_mask",
]
