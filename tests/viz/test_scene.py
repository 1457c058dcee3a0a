"""meshcat replay: standalone HTML (no server, no network), content, animation, live server."""

from __future__ import annotations

import base64
import dataclasses
import json
import re
import shutil
import subprocess
from pathlib import Path

import numpy as np
import pytest
import umsgpack
from viz_cases import make_log

from rattle6d.model.robot import load_robot
from rattle6d.scenario import load_scenario
from rattle6d.viz import (
    RunLog,
    VizError,
    build_scene_html,
    plot_estimates,
    plot_trajectory,
    serve_replay,
)
from rattle6d.viz.footprint import body_poses, payload_part_names
from rattle6d.viz.scene import MAX_FRAMES

SCENARIOS = Path(__file__).resolve().parents[2] / "scenarios"


def _commands(html: str) -> list[dict]:
    block = re.search(r"var rattle6dCommands = \[(.*?)\];", html, re.S).group(1)
    blobs = re.findall(r'"([A-Za-z0-9+/=]+)"', block)
    return [umsgpack.unpackb(base64.b64decode(b)) for b in blobs]


def _manifest(html: str) -> dict:
    text = re.search(
        r'<script type="application/json" id="rattle6d-scene">(.*?)</script>', html, re.S
    ).group(1)
    return json.loads(text.replace("<\\/", "</"))


def _objects(cmds: list[dict]) -> dict[str, dict]:
    return {c["path"]: c for c in cmds if c["type"] == "set_object"}


def _transforms(cmds: list[dict]) -> dict[str, np.ndarray]:
    return {
        c["path"]: np.array(c["matrix"]).reshape(4, 4).T
        for c in cmds
        if c["type"] == "set_transform"
    }


def _animation_keys(cmds: list[dict], path: str, prop: str) -> list[dict]:
    anim = next(c for c in cmds if c["type"] == "set_animation")
    clip = next(a["clip"] for a in anim["animations"] if a["path"] == path)
    return next(t["keys"] for t in clip["tracks"] if t["name"] == "." + prop), clip["fps"]


@pytest.fixture(scope="module")
def granite_html(granite_case, tmp_path_factory):
    scenario, robot, log = granite_case
    path = build_scene_html(log, scenario, robot, tmp_path_factory.mktemp("g") / "scene.html")
    return path, path.read_text(encoding="utf-8")


def test_html_is_standalone(granite_html):
    path, html = granite_html
    assert [p.name for p in path.parent.iterdir()] == ["scene.html"]
    assert html.startswith("<!DOCTYPE html>")
    assert not re.search(r"<script[^>]*\bsrc\s*=", html, re.I)
    assert not re.search(r"<link[^>]*\bhref\s*=", html, re.I)
    urls = set(re.findall(r"https?://[^\s\"'<>)]+", html))
    assert urls <= {"http://www.w3.org/1999/xhtml"}, urls  # only the XHTML namespace name
    assert "MeshCat.Viewer" in html and "handle_command_bytearray" in html
    assert 0.5e6 < len(html) < 5e6


def test_scene_holds_world_plans_and_robot(granite_case, granite_html):
    scenario, robot, log = granite_case
    _, html = granite_html
    cmds = _commands(html)
    objs = _objects(cmds)
    expected = {
        "/meshcat/world/keep_in/0/faces",
        "/meshcat/world/keep_in/0/edges",
        "/meshcat/world/keep_out/0",
        "/meshcat/plans/global",
        "/meshcat/plans/waypoints",
        "/meshcat/trajectory/executed",
        "/meshcat/markers/start",
        "/meshcat/markers/goal",
    }
    expected |= {f"/meshcat/world/obstacles/{o.name}" for o in scenario.world.obstacles}
    expected |= {f"/meshcat/plans/local/{i:03d}" for i in range(len(log.local_plans))}
    expected |= {f"/meshcat/robot/{p.name}" for p in robot.collision_parts}
    assert expected <= set(objs)
    manifest = _manifest(html)
    assert set(manifest["objects"]) == set(objs)
    assert manifest["scenario"] == "granite_payload" and manifest["mode"] == "granite"
    assert "granite_payload_0" in html  # the names are also readable in the manifest
    geo = {p: o["object"]["geometries"][0] for p, o in objs.items()}
    # Boxes keep the coal full side lengths; the payload is drawn in orange.
    (payload,) = payload_part_names(robot)
    part = next(p for p in robot.collision_parts if p.name == payload)
    g = geo[f"/meshcat/robot/{payload}"]
    assert [g["width"], g["height"], g["depth"]] == pytest.approx(2 * part.geometry.halfSide)
    mat = objs[f"/meshcat/robot/{payload}"]["object"]["materials"][0]
    assert mat["color"] == 0xFF8C1A
    # The carriage cylinder (coal: axis z) is rotated so meshcat's y axis maps onto z.
    carriage = next(p for p in robot.collision_parts if p.name.startswith("carriage"))
    assert geo[f"/meshcat/robot/{carriage.name}"]["type"] == "CylinderGeometry"
    t = _transforms(cmds)[f"/meshcat/robot/{carriage.name}"]
    assert np.allclose(t[:3, :3] @ [0, 1, 0], carriage.placement_in_body[:3, 2], atol=1e-12)
    # The executed path line goes through the truth positions (z = 0 on the table).
    line = geo["/meshcat/trajectory/executed"]["data"]["attributes"]["position"]
    xyz = np.frombuffer(line["array"].data, dtype=np.float32).reshape(-1, 3)
    assert np.allclose(xyz, log.positions_true_m, atol=1e-6)


def test_granite_animation_follows_the_truth_state(granite_case, granite_html):
    _, _, log = granite_case
    cmds = _commands(granite_html[1])
    keys, fps = _animation_keys(cmds, "/meshcat/robot", "position")
    qkeys, _ = _animation_keys(cmds, "/meshcat/robot", "quaternion")
    assert len(keys) == len(log.t_s) <= MAX_FRAMES  # 301 samples: no subsampling needed
    times = np.array([k["time"] for k in keys]) / fps
    assert np.allclose(times, log.t_s - log.t_s[0], atol=0.5 / fps)
    p = np.array([k["value"] for k in keys])
    assert np.allclose(p, log.positions_true_m, atol=1e-12)
    q = np.array([k["value"] for k in qkeys])  # three.js order x, y, z, w
    yaw = log.x_true[:, 2]
    sign = np.sign(q[:, 3])[:, None]
    assert np.allclose(
        q * sign,
        np.column_stack([0 * yaw, 0 * yaw, np.sin(yaw / 2), np.cos(yaw / 2)])
        * np.sign(np.cos(yaw / 2))[:, None],
        atol=1e-9,
    )


def test_iss_scene_subsamples_and_poses_in_3d(iss_case, tmp_path):
    scenario, robot, log = iss_case
    path = build_scene_html(
        log, scenario, robot, tmp_path / "scene.html", max_frames=50, playback_speed=4.0
    )
    cmds = _commands(path.read_text(encoding="utf-8"))
    keys, fps = _animation_keys(cmds, "/meshcat/robot", "position")
    assert 2 <= len(keys) <= 50
    idx = np.unique(np.linspace(0, len(log.t_s) - 1, 50).round().astype(int))
    p = np.array([k["value"] for k in keys])
    assert np.allclose(p, log.x_true[idx, :3], atol=1e-12)
    frames = np.array([k["time"] for k in keys])
    assert np.all(np.diff(frames) > 0)
    assert frames[-1] / fps == pytest.approx((log.t_s[-1] - log.t_s[0]) / 4.0, abs=1 / fps)
    qk, _ = _animation_keys(cmds, "/meshcat/robot", "quaternion")
    q_three = np.array([k["value"] for k in qk])
    q_log = log.x_true[idx, 3:7] / np.linalg.norm(log.x_true[idx, 3:7], axis=1, keepdims=True)
    assert np.allclose(np.abs(np.sum(q_three * q_log, axis=1)), 1.0, atol=1e-9)
    objs = _objects(cmds)
    assert len([p for p in objs if p.startswith("/meshcat/world/keep_in/")]) == 2 * len(
        scenario.world.keep_in
    )
    # A rotated box obstacle keeps its world pose.
    rack = next(o for o in scenario.world.obstacles if o.name == "rack")
    t = _transforms(cmds)["/meshcat/world/obstacles/rack"]
    assert np.allclose(t[:3, :3], rack.rotation) and np.allclose(t[:3, 3], rack.center_m)
    first = body_poses("iss", log.x_true[:1])[0]
    assert np.allclose(_transforms(cmds)["/meshcat/robot"], first)


def test_bad_playback_arguments(granite_case, tmp_path):
    scenario, robot, log = granite_case
    with pytest.raises(VizError, match="playback_speed must be > 0"):
        build_scene_html(log, scenario, robot, tmp_path / "s.html", playback_speed=0.0)
    assert not (tmp_path / "s.html").exists()


@pytest.mark.skipif(shutil.which("node") is None, reason="needs node to run the page's script")
def test_page_script_replays_exactly_the_recorded_commands(granite_html, tmp_path):
    """Run the page's replay script in node with a stub viewer: same bytes, same order."""
    _, html = granite_html
    scripts = re.findall(r"<script>\n(.*?)</script>", html, re.S)
    (replay,) = [s for s in scripts if "var rattle6dCommands" in s]
    stub = (
        "const sent = [];\nconst document = {getElementById: () => null};\n"
        "const MeshCat = {Viewer: class { handle_command_bytearray(b) {"
        " sent.push(Buffer.from(b).toString('base64')); } }};\n"
    )
    js = tmp_path / "replay.js"
    js.write_text(stub + replay + "\nconsole.log(JSON.stringify(sent));\n")
    out = subprocess.run(
        ["node", str(js)], capture_output=True, text=True, timeout=60, check=True
    ).stdout
    sent = [umsgpack.unpackb(base64.b64decode(b)) for b in json.loads(out)]
    assert sent == _commands(html)
    check = subprocess.run(
        ["node", "--check", "-"], input=scripts[0], capture_output=True, text=True, timeout=60
    )  # the inlined viewer bundle parses
    assert check.returncode == 0, check.stderr[:500]


def test_shipped_scenarios_render(tmp_path):
    """Every scenarios/*.toml gets a top view and a replay page from a straight-line run."""
    files = sorted(SCENARIOS.glob("*.toml"))
    assert files
    for f in files:
        scenario = load_scenario(f)
        robot = load_robot(scenario.robot)
        log = make_log(scenario, robot, k=40, duration_s=20.0)
        plot_trajectory(log, scenario, robot, tmp_path / f"{f.stem}.png")
        html = build_scene_html(log, scenario, robot, tmp_path / f"{f.stem}.html")
        assert f"/meshcat/robot/{robot.collision_parts[0].name}" in _objects(
            _commands(html.read_text(encoding="utf-8"))
        )


def test_live_server_receives_the_scene_and_closes(granite_case, tmp_path):
    scenario, robot, log = granite_case
    log.save_npz(tmp_path / "log.npz")
    server = serve_replay(tmp_path, scenario, robot)
    try:
        assert server.url.startswith("http://127.0.0.1:")
        proc = server.server_process
        assert proc is not None and proc.poll() is None
        served = server.vis.static_html()  # the server's own scene dump
        assert served.count("data:application/octet-binary;base64") == len(
            _manifest_free_commands(tmp_path, granite_case)
        )
    finally:
        server.close()
    assert proc.poll() is not None
    assert server.server_process is None
    server.close()  # idempotent


def _manifest_free_commands(tmp_path, case) -> list[dict]:
    scenario, robot, log = case
    return _commands(
        build_scene_html(log, scenario, robot, tmp_path / "ref.html").read_text(encoding="utf-8")
    )


def test_serve_replay_rejects_missing_log_and_wrong_mode(granite_case, iss_case, tmp_path):
    scenario, robot, _log = granite_case
    with pytest.raises(VizError, match="run log not found"):
        serve_replay(tmp_path, scenario, robot)
    iss_case[2].save_npz(tmp_path / "log.npz")
    with pytest.raises(VizError, match="does not match the scenario's mode"):
        serve_replay(tmp_path, scenario, robot)


def _truncated(log, n: int):
    keys = ("t_s", "x_true", "x_meas", "u_cmd", "theta_true", "theta_est", "theta_std", "gamma")
    return dataclasses.replace(log, **{k: getattr(log, k)[:n] for k in keys})


def test_empty_run_still_gets_log_figures_and_page(granite_case, tmp_path):
    """A run that failed before its first step: K = 0 samples, nothing raises."""
    scenario, robot, log = granite_case
    empty = _truncated(log, 0)
    back = RunLog.load_npz(empty.save_npz(tmp_path / "log.npz"))
    assert back.t_s.shape == (0,) and back.x_true.shape == (0, 6)
    assert np.isnan(back.final["theta_est"]["m"])
    for f in (
        plot_estimates(empty, tmp_path / "e.png"),
        plot_trajectory(empty, scenario, robot, tmp_path / "t.png"),
    ):
        assert f.read_bytes()[:4] == b"\x89PNG"
    cmds = _commands(
        build_scene_html(empty, scenario, robot, tmp_path / "s.html").read_text(encoding="utf-8")
    )
    assert not any(c["type"] == "set_animation" for c in cmds)
    start = np.eye(4)
    start[:3, 3] = scenario.start.position_m
    assert np.allclose(_transforms(cmds)["/meshcat/robot"], start)


def test_diverged_tail_is_skipped(iss_case, tmp_path):
    scenario, robot, log = iss_case
    x = log.x_true.copy()
    x[-30:] = np.nan
    bad = dataclasses.replace(log, x_true=x)
    plot_trajectory(bad, scenario, robot, tmp_path / "t.png")
    cmds = _commands(
        build_scene_html(bad, scenario, robot, tmp_path / "s.html").read_text(encoding="utf-8")
    )
    keys, _ = _animation_keys(cmds, "/meshcat/robot", "position")
    p = np.array([k["value"] for k in keys])
    assert len(p) == len(log.t_s) - 30 and np.all(np.isfinite(p))
    assert np.allclose(p, x[:-30, :3])
