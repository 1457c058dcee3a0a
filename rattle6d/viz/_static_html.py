"""A server-less meshcat window: records scene commands and writes a standalone HTML page.

``meshcat.Visualizer().static_html()`` asks a running ``meshcat-server``
subprocess (ports 7000 / 6000) for the scene. This module gives the same
page without any server or socket: :class:`RecordingWindow` stands in for
meshcat's ``ViewerWindow`` and keeps the msgpack blob of each command, the
page inlines meshcat's bundled ``main.min.js`` and replays the blobs in
order, synchronously (base64 -> ``viewer.handle_command_bytearray``), so it
works from ``file://`` with no network.
"""

from __future__ import annotations

import base64
import html
import json
from pathlib import Path

import meshcat
import umsgpack

#: meshcat's bundled viewer (three.js and the meshcat client, ~0.9 MB).
VIEWER_JS = Path(meshcat.__file__).resolve().parent / "viewer" / "dist" / "main.min.js"


class RecordingWindow:
    """Drop-in for ``meshcat.visualizer.ViewerWindow`` that records instead of sending.

    The last command per (kind, path) wins and keeps its first position, like the
    server's scene tree; ``delete`` drops the path and its children.
    """

    def __init__(self) -> None:
        self.commands: dict[tuple[str, str], bytes] = {}
        self.web_url = ""

    def send(self, command) -> None:
        """Record one meshcat command (``SetObject``, ``SetTransform``, ...)."""
        data = command.lower()
        kind, path = data["type"], data["path"]
        if kind == "delete":
            prefix = path.rstrip("/") + "/"
            self.commands = {
                k: v
                for k, v in self.commands.items()
                if not (k[1] == path or k[1].startswith(prefix))
            }
            return
        key = (kind, f"{path}#{data['property']}" if kind == "set_property" else path)
        self.commands[key] = umsgpack.packb(data)

    @property
    def paths(self) -> list[str]:
        """Paths of the recorded ``set_object`` commands, in order."""
        return [p for kind, p in self.commands if kind == "set_object"]

    def html(
        self,
        title: str = "rattle6d replay",
        manifest: dict | None = None,
        clock: dict | None = None,
    ) -> str:
        """The standalone page: inline viewer JS, then every command replayed in order.

        Args:
            title: Page title.
            manifest: JSON-serialisable description embedded as
                ``<script type="application/json" id="rattle6d-scene">``.
            clock: Simulated-time overlay: ``{"clip_s": [...], "sim_s": [...]}``, the
                animation-clip time of each keyframe and the simulated time it shows
                [s] (increasing); the overlay ``#rattle6d-clock`` shows the simulated
                time interpolated from meshcat's animation clock. ``None``: no overlay.

        Returns:
            The HTML text.
        """
        js = VIEWER_JS.read_text(encoding="utf-8").replace("</script", "<\\/script")
        blobs = ",\n".join(
            f'"{base64.b64encode(b).decode("ascii")}"' for b in self.commands.values()
        )
        info = json.dumps(manifest or {}, indent=1).replace("</", "<\\/")
        overlay = _clock_overlay(clock) if clock is not None else ""
        return f"""<!DOCTYPE html>
<html>
<head><meta charset="utf-8"><title>{html.escape(title)}</title>
<style>body {{ margin: 0; }} #meshcat-pane {{ width: 100vw; height: 100vh; overflow: hidden; }}
#rattle6d-clock {{ position: absolute; left: 10px; top: 10px; padding: 4px 8px;
  font: 15px/1.3 monospace; color: #fff; background: rgba(0, 0, 0, 0.6);
  border-radius: 3px; pointer-events: none; white-space: pre; }}
</style></head>
<body>
<div id="meshcat-pane"></div>
<script type="application/json" id="rattle6d-scene">{info}</script>
<script>
{js}
</script>
<script>
var viewer = new MeshCat.Viewer(document.getElementById("meshcat-pane"));
var rattle6dCommands = [
{blobs}
];
for (const b64 of rattle6dCommands) {{
  const bin = atob(b64);
  const bytes = new Uint8Array(bin.length);
  for (let i = 0; i < bin.length; i++) bytes[i] = bin.charCodeAt(i);
  viewer.handle_command_bytearray(bytes);
}}
</script>
{overlay}</body>
</html>
"""


_CLOCK_JS = """\
(function () {
  var clock = JSON.parse(document.getElementById("rattle6d-clock-data").textContent);
  var el = document.getElementById("rattle6d-clock");
  var clip = clock.clip_s, sim = clock.sim_s, n = clip.length;
  function simTime(c) {  // piecewise linear between the keyframes
    if (n === 0) return 0.0;
    if (n === 1 || c <= clip[0]) return sim[0];
    if (c >= clip[n - 1]) return sim[n - 1];
    var lo = 0, hi = n - 1;
    while (hi - lo > 1) {
      var mid = (lo + hi) >> 1;
      if (clip[mid] <= c) lo = mid; else hi = mid;
    }
    return sim[lo] + (sim[hi] - sim[lo]) * (c - clip[lo]) / (clip[hi] - clip[lo]);
  }
  function show() {
    var a = viewer.animator;
    var t = simTime(a ? a.time : 0.0);
    var text = "sim time " + t.toFixed(1) + " s / " + sim[n - 1].toFixed(1) + " s";
    if (el.textContent !== text) el.textContent = text;
    el.setAttribute("data-sim-time-s", t.toFixed(3));
    requestAnimationFrame(show);
  }
  show();
})();
"""


def _clock_overlay(clock: dict) -> str:
    """The overlay element, its keyframe table and the script updating it every frame."""
    data = json.dumps(
        {"clip_s": [float(c) for c in clock["clip_s"]], "sim_s": [float(t) for t in clock["sim_s"]]}
    )
    return (
        f'<div id="rattle6d-clock">sim time</div>\n'
        f'<script type="application/json" id="rattle6d-clock-data">{data}</script>\n'
        f"<script>\n{_CLOCK_JS}</script>\n"
    )
