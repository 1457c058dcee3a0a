"""The standalone replay page in a real headless browser, its sim-time clock, the path tube.

The browser tests need Debian's Chromium (``.ci/run`` installs it when absent). The
page renders offline from ``file://``; the robot and the path are found as the
pixels that change when they are removed from the page's command list (the
animation stripped, so both renders are deterministic). How far a headless
browser's animation clock gets within a virtual-time budget varies from run to
run, so the replay is checked in two steadier ways: a probe script appended to
the page samples meshcat's animation clock over up to 40 frames while it plays (it
must grow), and two copies of the page paused at two simulated times show the
payload in two places and the overlay showing exactly those times.
"""

from __future__ import annotations

import base64
import json
import re
import shutil
import subprocess
import tempfile
from html import unescape as html_unescape
from pathlib import Path

import matplotlib.image as mpimg
import numpy as np
import pytest
import umsgpack

from rattle6d.viz import build_scene_html
from rattle6d.viz.tube import tube_mesh

CHROMIUM = Path("/usr/bin/chromium")
needs_chromium = pytest.mark.skipif(not CHROMIUM.exists(), reason="no /usr/bin/chromium")
#: Replay speed of the page under test: 60 s of run in 15 s.
SPEED = 4.0


def _variant(html: str, keep) -> str:
    """The page with only the recorded commands for which ``keep(command)`` holds."""
    block = re.search(r"var rattle6dCommands = \[\n(.*?)\n\];", html, re.S)
    blobs = re.findall(r'"([A-Za-z0-9+/=]+)"', block.group(1))
    kept = [b for b in blobs if keep(umsgpack.unpackb(base64.b64decode(b)))]
    return html[: block.start(1)] + ",\n".join(f'"{b}"' for b in kept) + html[block.end(1) :]


def _render(page: Path, budget_ms: int, dom: bool = False) -> tuple[np.ndarray, str]:
    """Screenshot (RGB in [0, 1]) and, if asked, the DOM after ``budget_ms`` of virtual time."""
    work = Path(tempfile.mkdtemp(prefix="rattle6d-chromium-"))
    shot = work / "shot.png"
    args = [
        str(CHROMIUM),
        "--headless",
        "--no-sandbox",
        "--disable-gpu",
        "--enable-unsafe-swiftshader",
        "--use-angle=swiftshader",
        "--disable-background-networking",
        "--disable-component-update",
        "--disable-sync",
        "--no-first-run",
        f"--user-data-dir={work / 'profile'}",
        "--window-size=800,600",
        f"--virtual-time-budget={budget_ms}",
        f"--screenshot={shot}",
    ]
    args += ["--dump-dom"] if dom else []
    try:
        out = subprocess.run(
            [*args, page.resolve().as_uri()],
            capture_output=True,
            text=True,
            timeout=180,
            check=True,
        ).stdout
        return mpimg.imread(shot)[..., :3], out
    finally:
        shutil.rmtree(work, ignore_errors=True)


def _sim_time(dom: str) -> tuple[float, str]:
    match = re.search(r'<div id="rattle6d-clock" data-sim-time-s="([0-9.]+)">([^<]*)<', dom)
    assert match, dom[-2000:]
    return float(match.group(1)), match.group(2)


def _orange(rgb: np.ndarray) -> np.ndarray:
    r, g, b = rgb[..., 0], rgb[..., 1], rgb[..., 2]
    return (r > 0.6) & (g > 0.3 * r) & (g < 0.75 * r) & (b < 0.35 * r)  # payload 0xff8c1a


def _blue(rgb: np.ndarray) -> np.ndarray:
    r, g, b = rgb[..., 0], rgb[..., 1], rgb[..., 2]
    return (b > 0.3) & (r < 0.35 * b) & (g > 0.25 * b) & (g < 0.6 * b)  # path 0x1f4fbf


def _grey(rgb: np.ndarray) -> np.ndarray:
    lo, hi = rgb.min(axis=2), rgb.max(axis=2)
    return (lo > 0.45) & (hi - lo < 0.12)  # robot body 0xb8bec6


def _red(rgb: np.ndarray) -> np.ndarray:
    r, g, b = rgb[..., 0], rgb[..., 1], rgb[..., 2]
    return (r > 0.55) & (g < 0.35) & (b < 0.35)  # obstacles 0xcc3333


@pytest.fixture(scope="module")
def pages(granite_case, tmp_path_factory):
    scenario, robot, log = granite_case
    folder = tmp_path_factory.mktemp("pages")
    page = build_scene_html(log, scenario, robot, folder / "scene.html", playback_speed=SPEED)
    html = page.read_text(encoding="utf-8")

    def static(c):
        return c["type"] != "set_animation"

    def bare(c):
        return static(c) and not c["path"].startswith(("/meshcat/robot", "/meshcat/trajectory"))

    (folder / "static.html").write_text(_variant(html, static), encoding="utf-8")
    (folder / "bare.html").write_text(_variant(html, bare), encoding="utf-8")
    return folder


@needs_chromium
def test_page_renders_with_the_robot_and_the_path_visible(pages):
    full, _ = _render(pages / "static.html", 2000)
    again, _ = _render(pages / "static.html", 2000)
    bare, _ = _render(pages / "bare.html", 2000)
    assert np.array_equal(full, again)  # a static scene renders the same pixels
    assert full.std() > 0.1  # not a blank page
    assert _red(full).sum() > 200  # obstacles
    changed = np.abs(full - bare).max(axis=2) > 0.08  # where robot and path are drawn
    counts = {
        name: int((changed & test(full)).sum())
        for name, test in (("payload", _orange), ("body", _grey), ("path", _blue))
    }
    assert counts["payload"] > 300 and counts["body"] > 300 and counts["path"] > 40, counts
    box, sky = full[12:36, 12:200], full[60:84, 12:200]  # the sim-time overlay, the sky below
    assert box.mean() < 0.6 * sky.mean() and (box.min(axis=2) > 0.8).sum() > 50  # light text


PLAY_PROBE = """<script>
(function () {
  var samples = [], playing = viewer.animator.playing;
  function tick() {
    samples.push(viewer.animator.time);
    document.body.setAttribute("data-probe", JSON.stringify({playing: playing, times: samples}));
    if (samples.length < 40) requestAnimationFrame(tick);
  }
  requestAnimationFrame(tick);
})();
</script>
</body>"""

PAUSE_AT = """<script>
(function () {
  var a = viewer.animator;
  a.pause();
  a.seek(%(clip)r);
  a.display_progress(%(clip)r);
})();
</script>
</body>"""


def _with_script(html: str, script: str) -> str:
    head, tail = html.rsplit("</body>", 1)
    return head + script + tail


@needs_chromium
def test_replay_plays_its_clock_forward(pages):
    html = (pages / "scene.html").read_text(encoding="utf-8")
    (pages / "play.html").write_text(_with_script(html, PLAY_PROBE), encoding="utf-8")
    _, dom = _render(pages / "play.html", 3000, dom=True)
    probe = json.loads(html_unescape(re.search(r'data-probe="([^"]*)"', dom).group(1)))
    times = np.array(probe["times"])
    assert probe["playing"] and 3 <= len(times) <= 40  # frames come sparsely in virtual time
    assert np.all(np.diff(times) >= 0.0) and times[-1] > times[0] + 0.05  # clip seconds
    t_shown, _ = _sim_time(dom)
    assert t_shown > 0.0


@needs_chromium
def test_paused_replay_shows_the_robot_and_the_time_of_that_moment(pages, granite_case):
    _, _, log = granite_case
    html = (pages / "scene.html").read_text(encoding="utf-8")
    clock = _clock_data(html)
    centres = []
    for sim_s in (15.0, 45.0):
        clip = float(np.interp(sim_s, clock["sim_s"], clock["clip_s"]))
        page = pages / f"at_{sim_s:g}.html"
        page.write_text(_with_script(html, PAUSE_AT % {"clip": clip}), encoding="utf-8")
        rgb, dom = _render(page, 2000, dom=True)
        shown, text = _sim_time(dom)
        assert shown == pytest.approx(sim_s, abs=1e-3)
        assert text == f"sim time {sim_s:.1f} s / {log.t_s[-1]:.1f} s"
        centres.append(np.argwhere(_orange(rgb)).mean(axis=0))
    # 15 s -> 45 s: the payload crosses most of the 1.1 m route on the screen
    assert np.linalg.norm(centres[1] - centres[0]) > 40.0, centres


# -- the clock and the tube, without a browser --------------------------------------------


def _clock_data(html: str) -> dict:
    text = re.search(
        r'<script type="application/json" id="rattle6d-clock-data">(.*?)</script>', html, re.S
    ).group(1)
    return json.loads(text)


def test_clock_table_maps_clip_time_to_simulated_time(granite_case, tmp_path):
    scenario, robot, log = granite_case
    html = build_scene_html(log, scenario, robot, tmp_path / "s.html", playback_speed=SPEED)
    clock = _clock_data(html.read_text(encoding="utf-8"))
    sim, clip = np.array(clock["sim_s"]), np.array(clock["clip_s"])
    assert np.array_equal(sim, log.t_s) and np.all(np.diff(clip) > 0)
    assert np.allclose(clip, (log.t_s - log.t_s[0]) / SPEED, atol=0.5 / 30)  # 30 fps frames


@pytest.mark.skipif(shutil.which("node") is None, reason="needs node to run the page's script")
def test_clock_script_interpolates_the_keyframes(granite_case, tmp_path):
    scenario, robot, log = granite_case
    html = build_scene_html(log, scenario, robot, tmp_path / "s.html", playback_speed=SPEED)
    text = html.read_text(encoding="utf-8")
    clock = _clock_data(text)
    (script,) = [
        s for s in re.findall(r"<script>\n(.*?)</script>", text, re.S) if "rattle6d-clock-data" in s
    ]
    probes = [-1.0, 0.0, 0.013, 3.7, 7.31, 14.0, 99.0]
    stub = f"""
const data = {json.dumps(clock)};
const el = {{textContent: "", attrs: {{}}, setAttribute(k, v) {{ this.attrs[k] = v; }}}};
const document = {{getElementById: (id) =>
  id === "rattle6d-clock-data" ? {{textContent: JSON.stringify(data)}} : el}};
const viewer = {{animator: {{time: 0.0}}}};
let frame = null;
function requestAnimationFrame(f) {{ frame = f; }}
"""
    run = (
        f"\nconst out = [];\nfor (const c of {json.dumps(probes)}) {{"
        " viewer.animator.time = c; frame();"
        " out.push([el.textContent, Number(el.attrs['data-sim-time-s'])]); }\n"
        "console.log(JSON.stringify(out));\n"
    )
    js = tmp_path / "clock.js"
    js.write_text(stub + script + run)
    out = json.loads(
        subprocess.run(
            ["node", str(js)], capture_output=True, text=True, timeout=60, check=True
        ).stdout
    )
    clip, sim = np.array(clock["clip_s"]), np.array(clock["sim_s"])
    for c, (label, shown) in zip(probes, out, strict=True):
        expected = float(np.interp(c, clip, sim))
        assert shown == pytest.approx(expected, abs=5e-4)
        assert label == f"sim time {expected:.1f} s / {sim[-1]:.1f} s"


def test_tube_rings_sit_at_the_radius_normal_to_the_path():
    t = np.linspace(0.0, 4.0 * np.pi, 200)
    path = np.column_stack([np.cos(t), np.sin(t), 0.1 * t])  # a helix
    path = np.vstack([path, path[-1], [[0.0, 0.0, 0.0]]])  # a repeated point, a sharp turn
    radius, sides = 0.02, 8
    vertices, faces = tube_mesh(path, radius, sides)
    distinct = np.vstack([path[:-2], path[-1:]])
    assert vertices.shape == (len(distinct) * sides, 3)
    assert faces.shape == (2 * (len(distinct) - 1) * sides, 3) and faces.max() < len(vertices)
    rings = vertices.reshape(len(distinct), sides, 3) - distinct[:, None, :]
    assert np.allclose(np.linalg.norm(rings, axis=2), radius, rtol=1e-12)
    tangent = np.gradient(distinct[:200], axis=0)
    tangent /= np.linalg.norm(tangent, axis=1, keepdims=True)
    assert np.abs(np.einsum("kij,kj->ki", rings[1:199], tangent[1:199])).max() < 1e-3 * radius
    assert tube_mesh(path[:1], radius)[0].shape == (0, 3)


def test_scene_holds_the_path_tube_around_the_executed_path(granite_case, tmp_path):
    scenario, robot, log = granite_case
    html = build_scene_html(log, scenario, robot, tmp_path / "s.html").read_text("utf-8")
    block = re.search(r"var rattle6dCommands = \[(.*?)\];", html, re.S).group(1)
    cmds = [
        umsgpack.unpackb(base64.b64decode(b)) for b in re.findall(r'"([A-Za-z0-9+/=]+)"', block)
    ]
    (tube,) = [
        c for c in cmds if c["type"] == "set_object" and c["path"] == "/meshcat/trajectory/tube"
    ]
    attrs = tube["object"]["geometries"][0]["data"]["attributes"]["position"]
    xyz = np.frombuffer(attrs["array"].data, dtype=np.float32).reshape(-1, 3)
    centres = xyz.reshape(-1, 8, 3).mean(axis=1)
    assert np.allclose(centres, log.positions_true_m, atol=1e-5)
