"""A self-contained 3D replay of runs (meshcat), viewable offline from the report folder.

The runs are shown side by side in one scene (the first at the origin, the others
shifted along ``y``), animated in sync with meshcat's animation player. The file is
meshcat's static HTML: the viewer's JavaScript, the meshes and the animation in one
page that needs no server and no network.

meshcat-python needs its zmq server to assemble the page: it is started as a local
subprocess (on localhost) and terminated when the file is written.
"""

from __future__ import annotations

import contextlib
import io
import warnings
from collections.abc import Mapping
from pathlib import Path
from typing import Any

import numpy as np

from ..extras import require
from ..runner import Run

__all__ = ["write_replay", "decompose", "DEFAULT_MAX_BYTES"]

#: Above this size the visual meshes are replaced by the (lighter) collision meshes.
DEFAULT_MAX_BYTES = 40_000_000


def _mesh_bytes(geometry_model: Any) -> int:
    seen: set[str] = set()
    total = 0
    for obj in geometry_model.geometryObjects:
        path = getattr(obj, "meshPath", "")
        if path and path not in seen and Path(path).is_file():
            seen.add(path)
            total += Path(path).stat().st_size
    return total


def _geometry(robot: Any, choice: str, max_bytes: int) -> tuple[Any, str]:
    """The geometry model to show and a note on the choice."""
    import pinocchio as pin

    visual = robot.visual_model
    collision = None
    if robot.urdf_path is not None and choice in ("collision", "auto"):
        with contextlib.suppress(Exception), warnings.catch_warnings():
            warnings.simplefilter("ignore")
            collision = pin.buildGeomFromUrdf(
                robot.model, robot.urdf_path, pin.GeometryType.COLLISION, robot.package_dirs
            )
    if choice == "collision" and collision is not None:
        return collision, "collision meshes (requested)"
    if visual is None:
        return collision, "collision meshes (no visual model)"
    size = _mesh_bytes(visual)
    # base64 in the page inflates the meshes by 4/3, twice for two robots, etc.
    if choice == "auto" and collision is not None and size * 4 / 3 > max_bytes:
        return collision, f"collision meshes (visual meshes {size / 1e6:.0f} MB too large)"
    return visual, f"visual meshes ({size / 1e6:.1f} MB on disk)"


def write_replay(
    path: str | Path,
    runs: Mapping[str, Run],
    robot: Any = None,
    fps: float = 25.0,
    geometry: str = "auto",
    spacing: float = 1.2,
    max_bytes: int = DEFAULT_MAX_BYTES,
) -> dict[str, Any]:
    """Write the runs as one animated, self-contained meshcat HTML page.

    Args:
        path: The ``.html`` file to write.
        runs: label -> run; all of the same robot.
        robot: The :class:`smoothstack.robot.Robot` of the runs; loaded from
            ``run.meta["robot"]`` (example-robot-data) when ``None``.
        fps: Frame rate of the animation (frames per second of run time); the runs are
            subsampled to it.
        geometry: ``"visual"``, ``"collision"`` or ``"auto"`` (visual unless its meshes
            would make the page larger than ``max_bytes``).
        spacing: Offset between the robots along ``y`` (m).
        max_bytes: Size limit of ``"auto"`` (bytes).

    Returns:
        A summary: ``path``, ``bytes``, ``frames``, ``fps``, ``geometry`` (a note),
        ``labels``, ``offsets`` (m) and ``problems`` (the meshes that could not be
        loaded, in words; the page is written without them).
    """
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", DeprecationWarning)  # meshcat's old zmq imports
        require("meshcat", "writing the report's 3D replay")  # absent: the extra named
        import meshcat
        import meshcat.animation
        import meshcat.servers.zmqserver  # noqa: F401
        from pinocchio.visualize import MeshcatVisualizer

    path = Path(path)
    labels = list(runs)
    first = runs[labels[0]]
    if robot is None:
        from ..robot import Robot

        robot = Robot.from_example(str(first.meta.get("robot", "talos")))
    geom, note = _geometry(robot, geometry, max_bytes)
    if geom is None:
        raise ValueError("the robot has no visual or collision model to draw")

    # meshcat prints the server's URL; keep the report's output clean.
    with contextlib.redirect_stdout(io.StringIO()):
        viewer = meshcat.Visualizer()
    server = getattr(viewer.window, "server_proc", None)
    problems: dict[str, None] = {}  # in order, without repeats (one per robot otherwise)
    try:
        visualizers = []
        for label in labels:
            viz = MeshcatVisualizer(robot.model, None, geom)
            # pinocchio warns, and goes on, about each mesh it cannot load: collected.
            with warnings.catch_warnings(record=True) as caught:
                warnings.simplefilter("always")
                viz.initViewer(viewer=viewer)
                viz.loadViewerModel(rootNodeName=f"robot_{label}")
            for w in caught:
                if issubclass(w.category, UserWarning) and not issubclass(
                    w.category, DeprecationWarning
                ):
                    problems[" ".join(str(w.message).split())] = None
            visualizers.append(viz)
        if geom is None or geom.ngeoms == 0:
            problems["the robot has no geometry to draw"] = None

        free_flyer = bool(getattr(robot, "free_flyer", False))
        offsets = {label: float(i * spacing) for i, label in enumerate(labels)}
        n_frames = max(
            [1] + [int(np.floor((runs[lbl].t[-1] - runs[lbl].t[0]) * fps)) + 1 for lbl in labels]
        )
        # The scene itself at the first frame, so that it is right before (and without) the
        # animation playing.
        for viz, label in zip(visualizers, labels, strict=True):
            q = np.array(runs[label].q[0], dtype=np.float64)
            if free_flyer:
                q[1] += offsets[label]
            viz.display(q)
        anim = meshcat.animation.Animation(default_framerate=int(round(fps)))
        for f in range(n_frames):
            t = f / fps
            with anim.at_frame(viewer, f) as frame:
                for viz, label in zip(visualizers, labels, strict=True):
                    run = runs[label]
                    k = min(int(round(t * run.rate)), run.n_steps - 1)
                    q = np.array(run.q[k], dtype=np.float64)
                    shift = offsets[label]
                    if free_flyer:
                        q[1] += shift  # move the floating base; else the root node is shifted
                    # Record the placements into the animation, decomposed as the page does.
                    viz.viewer = _AnimationRecorder(frame)
                    viz.display(q)
        for viz in visualizers:
            viz.viewer = viewer
        if not free_flyer:
            for label in labels:
                viewer[f"robot_{label}"].set_transform(_translation(0.0, offsets[label], 0.0))
        viewer.set_animation(anim, play=True, repetitions=1000)
        html = viewer.static_html()
    finally:
        socket = getattr(viewer.window, "zmq_socket", None)
        if socket is not None:  # else left to the garbage collector, with a ResourceWarning
            socket.close(linger=0)
        if server is not None:
            server.terminate()
            try:
                server.wait(timeout=5)
            except Exception:  # noqa: BLE001 - a server that will not stop is killed
                server.kill()
    path.write_text(html, encoding="utf-8")
    return {
        "path": str(path),
        "bytes": path.stat().st_size,
        "frames": n_frames,
        "fps": fps,
        "geometry": note,
        "labels": labels,
        "offsets": offsets,
        "problems": list(problems),
    }


def decompose(matrix: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Split ``T = [R·diag(s), p]`` into position, quaternion ``[x, y, z, w]`` and scale.

    The split is three.js's (``Matrix4.decompose``, what the page does with a static
    transform): the scales are the column norms, the first one negated when ``det < 0``
    (a mirrored mesh, e.g. TALOS's right leg drawn with meshScale ``[1, -1, 1]``), so that
    what is left is a proper rotation.
    """
    import pinocchio as pin

    m = np.asarray(matrix, dtype=np.float64)
    a = m[:3, :3]
    scale = np.linalg.norm(a, axis=0)
    if np.linalg.det(a) < 0.0:
        scale[0] = -scale[0]
    rotation = a / scale
    quat = pin.Quaternion(rotation).normalized().coeffs()  # x, y, z, w
    return m[:3, 3].copy(), np.array(quat), scale


class _AnimationRecorder:
    """Stands for meshcat's animation frame where pinocchio's visualizer sets transforms.

    meshcat's own frame keeps only position and quaternion, and takes the quaternion of
    the whole matrix: with a mesh scale (a mirror, ``[1, -1, 1]``, or mm meshes) that is
    not the mesh's rotation, and the page drew such links turned over, detached from the
    robot. Here each transform is decomposed as the page decomposes a static one, scale
    included.
    """

    def __init__(self, frame: Any) -> None:
        self._frame = frame

    def __getitem__(self, path: str) -> _AnimationRecorder:
        return _AnimationRecorder(self._frame[path])

    def set_transform(self, matrix: np.ndarray) -> None:
        position, quat, scale = decompose(matrix)
        self._frame.set_property("position", "vector3", [float(v) for v in position])
        self._frame.set_property("quaternion", "quaternion", [float(v) for v in quat])
        self._frame.set_property("scale", "vector3", [float(v) for v in scale])

    def set_property(self, prop: str, jstype: str, value: Any) -> None:
        self._frame.set_property(prop, jstype, value)


def _translation(x: float, y: float, z: float) -> np.ndarray:
    m = np.eye(4)
    m[:3, 3] = (x, y, z)
    return m
