"""The 3D replay as a user sees it: the pose the page gives each mesh, and a browser.

The page (meshcat's static HTML) is a list of msgpack commands: ``set_transform`` gives
each mesh node its first pose (a 4x4 matrix, column-major, which three.js splits into
position, quaternion and scale), and ``set_animation`` gives, per node, key frames of
position, quaternion and (since the fix) scale. The tests decode them as the viewer does
and compare, frame by frame, with Pinocchio's placement of each geometry object at the
recorded q (``pin.updateGeometryPlacements``), the mesh scale included.
"""

from __future__ import annotations

import base64
import re
import shutil
import subprocess

import numpy as np
import pinocchio as pin
import pytest
import umsgpack
from paper_runs import paper_runs

from smoothstack.report.replay import decompose, write_replay
from smoothstack.robot import Robot


def _commands(html: str) -> list[dict]:
    blobs = re.findall(r"data:application/octet-binary;base64,([A-Za-z0-9+/=]+)", html)
    return [umsgpack.unpackb(base64.b64decode(b)) for b in blobs]


def _compose(position, quat_xyzw, scale) -> np.ndarray:
    """three.js Matrix4.compose: ``[R(q)·diag(s), p]``."""
    x, y, z, w = quat_xyzw
    m = np.eye(4)
    m[:3, :3] = pin.Quaternion(w, x, y, z).normalized().toRotationMatrix() @ np.diag(scale)
    m[:3, 3] = position
    return m


def page_poses(html: str) -> tuple[dict[str, np.ndarray], dict[str, dict[int, np.ndarray]]]:
    """The static pose of each node and its pose at each animation key frame."""
    cmds = _commands(html)
    static = {
        c["path"]: np.array(c["matrix"], dtype=np.float64).reshape(4, 4).T
        for c in cmds
        if c["type"] == "set_transform"
    }
    animated: dict[str, dict[int, np.ndarray]] = {}
    for c in cmds:
        if c["type"] != "set_animation":
            continue
        for a in c["animations"]:
            path = a["path"]
            # A property without a track keeps what three.js decomposed of the static pose.
            p0, q0, s0 = decompose(static[path])
            tracks = {
                t["name"]: {k["time"]: k["value"] for k in t["keys"]} for t in a["clip"]["tracks"]
            }
            frames = sorted(set().union(*(set(v) for v in tracks.values())))
            animated[path] = {
                f: _compose(
                    tracks.get(".position", {}).get(f, p0),
                    tracks.get(".quaternion", {}).get(f, q0),
                    tracks.get(".scale", {}).get(f, s0),
                )
                for f in frames
            }
    return static, animated


@pytest.fixture(scope="module")
def replay(tmp_path_factory):
    runs = paper_runs(rate=50.0, duration=1.2)
    robot = Robot.from_example("talos")
    path = tmp_path_factory.mktemp("replay") / "replay.html"
    info = write_replay(path, runs, robot=robot, fps=5)
    return path, info, runs, robot


def _expected(robot, geom_model, q) -> list[np.ndarray]:
    data = robot.model.createData()
    gdata = pin.GeometryData(geom_model)
    pin.forwardKinematics(robot.model, data, q)
    pin.updateGeometryPlacements(robot.model, data, geom_model, gdata)
    return [
        gdata.oMg[i].homogeneous @ np.diag([*g.meshScale, 1.0])
        for i, g in enumerate(geom_model.geometryObjects)
    ]


def test_mirrored_meshes_exist(replay):
    # The case that broke: TALOS draws its right leg with the left meshes mirrored.
    _, _, _, robot = replay
    scales = np.array([g.meshScale for g in robot.visual_model.geometryObjects])
    assert np.any(np.prod(scales, axis=1) < 0)


def test_page_places_every_mesh_where_pinocchio_does(replay):
    path, info, runs, robot = replay
    geom = robot.visual_model
    static, animated = page_poses(path.read_text(encoding="utf-8"))
    fps = info["fps"]
    checked = 0
    for label in info["labels"]:
        run = runs[label]
        offset = info["offsets"][label]
        nodes = [f"/meshcat/robot_{label}/visuals/{g.name}" for g in geom.geometryObjects]
        for f in range(info["frames"]):
            k = min(int(round(f / fps * run.rate)), run.n_steps - 1)
            q = np.array(run.q[k])
            q[1] += offset  # the free-flyer base is shifted for the side-by-side view
            for node, want in zip(nodes, _expected(robot, geom, q), strict=True):
                got = animated[node][f]
                assert np.allclose(got, want, atol=1e-9), (label, f, node)
                checked += 1
            if f == 0:
                for node, want in zip(nodes, _expected(robot, geom, q), strict=True):
                    assert np.allclose(static[node], want, atol=1e-9), (label, node)
    assert checked == len(info["labels"]) * info["frames"] * geom.ngeoms


def test_decompose_matches_three_js_on_a_mirror():
    R = pin.rpy.rpyToMatrix(0.3, -0.2, 1.1)
    for s in ([1.0, -1.0, 1.0], [0.001, 0.001, 0.001], [-2.0, 1.0, 3.0], [1.0, 1.0, 1.0]):
        T = np.eye(4)
        T[:3, :3] = R @ np.diag(s)
        T[:3, 3] = [0.1, -0.2, 0.3]
        p, q, scale = decompose(T)
        assert np.allclose(_compose(p, q, scale), T, atol=1e-12)
        assert np.all(np.abs(scale) > 0) and scale[1] > 0 and scale[2] > 0


def _browser() -> str | None:
    for name in ("chromium", "chromium-browser", "google-chrome", "chrome"):
        found = shutil.which(name)
        if found:
            return found
    return None


def test_browser_shows_the_robots(replay, tmp_path):
    """Headless Chromium (software WebGL) renders the page; the robots fill its center."""
    browser = _browser()
    if browser is None:
        pytest.skip("no Chromium found (apt-get install chromium): browser smoke test not run")
    path, *_ = replay
    shot = tmp_path / "replay.png"
    cmd = [
        browser,
        "--headless",
        "--no-sandbox",
        "--disable-gpu",
        "--use-gl=swiftshader",
        "--enable-unsafe-swiftshader",
        "--window-size=800,600",
        "--virtual-time-budget=5000",
        f"--screenshot={shot}",
        path.as_uri(),
    ]
    subprocess.run(cmd, capture_output=True, timeout=180, check=False)
    assert shot.is_file(), "the browser wrote no screenshot"
    import matplotlib.image as mpimg

    img = mpimg.imread(shot)[..., :3]
    h, w = img.shape[:2]
    center = img[h // 8 : h * 5 // 8, w // 4 : w * 7 // 8]
    # The background is meshcat's blue gradient (blue > red): the robots are white, grey,
    # black and orange, all with red >= blue.
    robot_pixels = np.mean(center[..., 0] >= center[..., 2] - 0.02)
    assert robot_pixels > 0.05, f"only {robot_pixels:.1%} of the center looks like a robot"
