"""The ``tasks:`` and ``obstacles:`` sections of a scenario file, checked field by field.

Part of the schema (:mod:`smoothstack.scenario.schema`): the task types and their keys, the
targets (poses, CoM positions, joint values, masks) and the obstacle shapes, each problem
recorded in a :class:`~smoothstack.scenario.problems.Checker`.
"""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import dataclass, replace
from functools import partial
from typing import Any

import numpy as np

from .problems import Checker, FieldPath, Key, describe, suggest

TASK_TYPES = (
    "frame",
    "relative_frame",
    "posture",
    "joint",
    "com",
    "linear",
    "frame_bound",
    "com_polygon",
    "collision",
)
#: Obstacle shapes of ``obstacles:`` and the keys each needs (besides its placement).
OBSTACLE_SHAPES = {
    "sphere": ("radius",),
    "box": ("size",),
    "capsule": ("radius", "length"),
    "cylinder": ("radius", "length"),
    "halfspace": ("normal", "offset"),
}
UNITS = ("rad", "deg")
DAMPING_UNIT = "units of J², e.g. m²"

ROTATION_KEYS = ("rpy_deg", "rpy_rad", "quaternion", "matrix")
CONFIG = "a reference configuration name"
FRAMES = ("world", "local")


@dataclass(frozen=True)
class TaskSpec:
    """A checked task of the ``tasks:`` section (parameters in SI units, angles in rad)."""

    name: str
    type: str
    params: dict[str, Any]
    line: int | None


@dataclass(frozen=True)
class ObstacleSpec:
    """A checked obstacle of the ``obstacles:`` section (m; the placement in the world)."""

    name: str
    shape: str
    params: dict[str, Any]  # radius, size, length, normal, offset: those of its shape
    position: np.ndarray
    rotation: np.ndarray | None
    links: tuple[str, ...]
    line: int | None
    velocity: np.ndarray | None = None  # m/s, world: the position at t is position + t velocity

    def position_at(self, t: float) -> np.ndarray:
        """Its position at time ``t`` [s] of the run [m, world]."""
        return self.position if self.velocity is None else self.position + t * self.velocity


def _rpy_matrix(rpy: np.ndarray) -> np.ndarray:
    import pinocchio as pin

    return np.array(pin.rpy.rpyToMatrix(*[float(a) for a in rpy]))


def _rotation(ck: Checker, spec: Mapping[str, Any], path: FieldPath) -> np.ndarray | None:
    """The rotation of a target mapping (one of rpy_deg, rpy_rad, quaternion, matrix)."""
    given = [k for k in ROTATION_KEYS if k in spec]
    if not given:
        return None
    if len(given) > 1:
        ck.add(path + (given[1],), f"give one rotation only, got {', '.join(given)}")
        return None
    key = given[0]
    value, kpath = spec[key], path + (key,)
    if key in ("rpy_deg", "rpy_rad"):
        unit = "deg" if key == "rpy_deg" else "rad"
        rpy = ck.vector(value, kpath, 3, unit, what="angles roll, pitch, yaw")
        if rpy is None:
            return None
        return _rpy_matrix(np.deg2rad(rpy) if key == "rpy_deg" else rpy)
    if key == "quaternion":
        quat = ck.vector(value, kpath, 4, what="numbers [x, y, z, w]")
        if quat is None:
            return None
        norm = float(np.linalg.norm(quat))
        if abs(norm - 1.0) > 1e-3:
            ck.add(kpath, f"expected a unit quaternion [x, y, z, w], got norm {norm:.6g}")
            return None
        x, y, z, w = quat / norm
        import pinocchio as pin

        return np.array(pin.Quaternion(w, x, y, z).toRotationMatrix())
    mat = ck.matrix(value, kpath, 3, "a 3x3 rotation matrix")
    if mat is None:
        return None
    if mat.shape != (3, 3):
        ck.add(kpath, f"expected a 3x3 rotation matrix, got {mat.shape[0]} rows")
        return None
    if np.abs(mat.T @ mat - np.eye(3)).max() > 1e-6 or np.linalg.det(mat) < 0.0:
        ck.add(kpath, "expected a rotation matrix (orthonormal, determinant 1, within 1e-6)")
        return None
    return mat


_POSE_FORMS = (
    "a target is either {relative: {translation, rpy_deg, frame}} alone, or "
    "{position, rpy_deg} (or rpy_rad, quaternion, matrix) in the world frame"
)
_COM_FORMS = (
    "a CoM target is either {relative: {translation}} alone, or {position} in the world frame"
)


def _alone(
    ck: Checker, value: Mapping[str, Any], path: FieldPath, absolute: Any, forms: str
) -> None:
    """Refuse keys beside ``relative`` (a target is relative or absolute, not both)."""
    for key in value:
        if key == "relative":
            continue
        if key in absolute:
            ck.add(path + (key,), f"'{key}' cannot be combined with 'relative': {forms}")
        else:
            ck.add(
                path + (key,),
                f"unknown key next to 'relative'{suggest(key, ('relative', *absolute))}; " + forms,
            )


def _pose_target(ck: Checker, value: Any, path: FieldPath) -> tuple | None:
    """A frame target: ('absolute', position, rotation) or ('relative', t, R, frame)."""
    if not ck.mapping(value, path, "a target"):
        return None
    position = Key(partial(ck.vector, size=3, unit="m"))
    rotations = dict.fromkeys(ROTATION_KEYS, Key())  # read by _rotation
    if "relative" in value:
        _alone(ck, value, path, ("position", *ROTATION_KEYS), _POSE_FORMS)
        rel, rpath = value["relative"], path + ("relative",)
        if not ck.mapping(rel, rpath, "a relative target {translation, rpy_deg, frame}"):
            return None
        frame = Key(partial(ck.string, choices=FRAMES), default="world")
        keys = {"translation": replace(position, default=np.zeros(3)), **rotations, "frame": frame}
        got = ck.section(rel, rpath, keys, "in a relative target")
        rot = _rotation(ck, rel, rpath)
        if got["translation"] is None or got["frame"] is None:
            return None
        return ("relative", got["translation"], rot, got["frame"])
    keys = {"position": position, **rotations, "relative": Key()}
    pos = ck.section(value, path, keys, "in a target").get("position")
    return ("absolute", pos, _rotation(ck, value, path))


def _com_target(ck: Checker, value: Any, path: FieldPath) -> tuple | None:
    """A CoM target: ('absolute', position) or ('relative', translation)."""
    if not ck.mapping(value, path, "a target"):
        return None
    if "relative" in value:
        _alone(ck, value, path, ("position",), _COM_FORMS)
        key, value, path = "translation", value["relative"], path + ("relative",)
        if not ck.mapping(value, path, "a relative target {translation}"):
            return None
        ck.keys(value, path, (key,), (), "in a CoM relative target")
    else:
        key = "position"
        ck.keys(value, path, (key,), ("relative",), "in a CoM target")
    if key not in value:
        return None
    vec = ck.vector(value[key], path + (key,), 3, "m")
    return None if vec is None else ("relative" if key == "translation" else "absolute", vec)


def joint_values(ck: Checker, value: Any, path: FieldPath, allow_list: bool) -> Any:
    """``{name: value}`` (numbers) or, if ``allow_list``, a list of joint names."""
    if allow_list and isinstance(value, list):
        names = []
        for i, v in enumerate(value):
            n = ck.string(v, path + (i,), what="a joint name")
            if n is not None:
                names.append(n)
        if not value:
            ck.add(path, "expected at least one joint")
        return names
    what = "joints {name: value}" + (" or a list of joint names" if allow_list else "")
    if not ck.mapping(value, path, what):
        return None
    if not value:
        ck.add(path, "expected at least one joint")
    out = {}
    for name, v in value.items():
        num = ck.number(v, path + (name,), what="a joint value", unit="rad/deg per 'unit', or m")
        if num is not None:
            out[name] = num
    return out


def _mask(ck: Checker, axes: str, mask: Any, path: FieldPath) -> Any:
    """A mask as the file gives it (axis letters, axis names or booleans).

    The task checks it (:func:`smoothstack.tasks.parse_mask`).
    """
    if not (
        isinstance(mask, str)
        or isinstance(mask, list)
        and (all(isinstance(m, bool) for m in mask) or all(isinstance(m, str) for m in mask))
    ):
        names = ", axis names (x y z rx ry rz)" if axes == "xyzrpy" else ""
        ck.add(
            path,
            f"expected a string of axes in the order {axes!r} "
            f"(e.g. 'xyz'){names} or a list of {len(axes)} true/false, got {describe(mask)}",
        )
    return mask


def check_kind(ck: Checker, value: Mapping[str, Any], path: FieldPath, key: str, kinds: Any) -> Any:
    """The key that says which other keys a mapping has (a task's type, an entry's op)."""
    if key not in value:
        ck.add(path + (key,), f"missing field: '{key}' is required (one of {', '.join(kinds)})")
        return None
    return ck.string(value[key], path + (key,), kinds)


def _task_keys(ck: Checker, kind: str) -> dict[str, Key]:
    """The keys of a task of type ``kind``: each key once, with the types that have it."""
    frames, targets = ("frame", "relative_frame"), ("frame", "relative_frame", "com")
    robot = tuple(t for t in TASK_TYPES if t != "linear")
    frame = Key(partial(ck.string, what="a frame name"), required=True)
    joints = partial(joint_values, ck, allow_list=kind == "joint")
    meters = partial(ck.number, minimum=0.0, unit="m", what="a distance")
    bound = partial(ck.vector, size=3, unit="m", what="numbers x, y, z (.inf: none)", infinite=True)
    gain_unit = "m/s" if kind == "collision" else "1/s"
    table = {
        "type": (Key(required=True), TASK_TYPES),
        "frame": (frame, (*frames, "frame_bound")),
        "region": (Key(partial(_pose_target, ck)), ("frame_bound",)),
        "lower": (Key(bound), ("frame_bound",)),
        "upper": (Key(bound), ("frame_bound",)),
        "vertices": (
            Key(
                partial(ck.matrix, cols=2, what="the polygon's vertices [x, y] (m)"), required=True
            ),
            ("com_polygon",),
        ),
        "margin": (Key(meters), ("com_polygon",)),
        "pairs": (Key(partial(ck.string, choices=("all", "self", "obstacles"))), ("collision",)),
        "capacity": (Key(partial(ck.integer, minimum=1, what="a number of rows")), ("collision",)),
        "safety": (Key(meters), ("collision",)),
        "influence": (Key(meters), ("collision",)),
        "reference_frame": (frame, ("relative_frame",)),
        "J": (Key(required=True), ("linear",)),  # read with ref (one per row) in check_task
        "ref": (Key(required=True), ("linear",)),
        "configuration": (Key(partial(ck.string, what=CONFIG)), ("posture",)),
        "joints": (Key(joints, required=kind == "joint"), ("posture", "joint")),
        "target": (Key(partial(_com_target if kind == "com" else _pose_target, ck)), targets),
        "mask": (Key(partial(_mask, ck, "xyz" if kind == "com" else "xyzrpy")), targets),
        "unit": (Key(partial(ck.string, choices=UNITS)), ("posture", "joint")),
        "gain": (Key(partial(ck.number, minimum=0.0, unit=gain_unit, what="a gain")), robot),
        "error": (Key(partial(ck.string, choices=("log6", "decoupled"))), ("frame",)),
        "damping": (Key(partial(ck.number, minimum=0.0, unit=DAMPING_UNIT, what="a damping")),),
        "description": (Key(),),  # free text
    }
    return {k: key for k, (key, *kinds) in table.items() if not kinds or kind in kinds[0]}


def check_task(ck: Checker, name: str, value: Any, robot_free: bool) -> TaskSpec | None:
    """Check the parameters of task ``name``: its spec, or ``None``."""
    path: FieldPath = ("tasks", name)
    if not ck.mapping(value, path, f"the parameters of task {name!r}"):
        return None
    kind = check_kind(ck, value, path, "type", TASK_TYPES)
    if kind is None:
        return None
    keys = _task_keys(ck, kind)
    needs_robot = robot_free and kind != "linear"
    if needs_robot:  # its keys are checked, not read
        keys = {k: replace(key, read=None) for k, key in keys.items()}
    p = ck.section(value, path, keys, f"for a task of type '{kind}'")
    if needs_robot:
        ck.add(
            path + ("type",),
            f"a '{kind}' task needs a robot: add 'robot:' at the top of "
            "the file, or use type 'linear' (constant J and ref)",
        )
        return None
    for key in ("type", "description"):
        p.pop(key, None)
    if kind == "linear":  # ref has one number per row of J: both are read here
        both = "J" in value and "ref" in value
        p["J"] = (
            ck.matrix(p["J"], path + ("J",), None, "a Jacobian J (m rows of nv)") if both else None
        )
        if p["J"] is not None:
            rows = p["J"].shape[0]
            p["ref"] = ck.vector(p["ref"], path + ("ref",), rows, what="numbers (one per row of J)")
    return TaskSpec(name, kind, p, ck.line(path))


def check_obstacles(ck: Checker, value: Any, robot_free: bool) -> dict[str, ObstacleSpec]:
    """The ``obstacles:`` section: name -> {shape, its sizes, position, rotation, links}.

    Shapes (:data:`OBSTACLE_SHAPES`): ``sphere`` (radius), ``box`` (size: full side lengths),
    ``capsule`` and ``cylinder`` (radius, length along their z axis), ``halfspace`` (the
    points x with normal . x <= offset, in the world). ``position`` [m] and a rotation
    (``rpy_deg``, ``rpy_rad``, ``quaternion`` or ``matrix``) place it; ``velocity`` [m/s, world]
    moves it during the run (its position at t is position + t velocity; not for a halfspace);
    ``links`` pairs it with those links' geometries only (default: every robot geometry).
    """
    path: FieldPath = ("obstacles",)
    out: dict[str, ObstacleSpec] = {}
    if not ck.mapping(value, path, "the obstacles {name: {shape: ..., ...}}"):
        return out
    if robot_free:
        ck.add(path, "obstacles need a robot: add 'robot:' at the top of the file")
        return out
    positive = partial(ck.number, positive=True, unit="m", what="a size")
    for name, spec in value.items():
        opath = path + (name,)
        if not ck.mapping(spec, opath, f"the obstacle {name!r} {{shape: ..., ...}}"):
            continue
        shape = check_kind(ck, spec, opath, "shape", tuple(OBSTACLE_SHAPES))
        if shape is None:
            continue
        needs = OBSTACLE_SHAPES[shape]
        sizes = {
            "radius": Key(positive),
            "length": Key(positive),
            "size": Key(partial(ck.vector, size=3, unit="m", what="side lengths x, y, z")),
            "normal": Key(partial(ck.vector, size=3, what="numbers (a direction)")),
            "offset": Key(partial(ck.number, unit="m", what="an offset")),
        }
        keys = {
            "shape": Key(),
            **{k: replace(sizes[k], required=True) for k in needs},
            "position": Key(partial(ck.vector, size=3, unit="m"), default=np.zeros(3)),
            "velocity": Key(partial(ck.vector, size=3, unit="m/s", what="a velocity x, y, z")),
            **dict.fromkeys(ROTATION_KEYS, Key()),  # read by _rotation
            "links": Key(partial(_names, ck, "a link name")),
            "description": Key(),
        }
        if shape == "halfspace":  # in the world: no placement
            keys = {
                k: v for k, v in keys.items() if k not in ("position", "velocity", *ROTATION_KEYS)
            }
        before = len(ck.problems)
        got = ck.section(spec, opath, keys, f"for an obstacle of shape '{shape}'")
        rotation = _rotation(ck, spec, opath) if shape != "halfspace" else None
        size = got.get("size")
        if size is not None and np.any(size <= 0.0):
            ck.add(opath + ("size",), "expected side lengths > 0 m")
        normal = got.get("normal")
        if normal is not None and not np.linalg.norm(normal) > 0.0:
            ck.add(opath + ("normal",), "expected a non-zero normal")
        if len(ck.problems) > before:
            continue
        out[name] = ObstacleSpec(
            name,
            shape,
            {k: got[k] for k in needs},
            got.get("position", np.zeros(3)),
            rotation,
            tuple(got.get("links") or ()),
            ck.line(opath),
            got.get("velocity"),
        )
    return out


def _names(ck: Checker, what: str, value: Any, path: FieldPath) -> list[str] | None:
    """A non-empty list of names."""
    if not isinstance(value, list) or not value:
        ck.add(path, f"expected a list of names, got {describe(value)}")
        return None
    names = [ck.string(v, path + (i,), what=what) for i, v in enumerate(value)]
    return None if None in names else names
