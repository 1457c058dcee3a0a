"""Live replay of a saved run in a local meshcat server (``rattle6d view``).

:func:`serve_replay` starts ``meshcat-server`` on localhost (meshcat picks
free ports from 7000 / 6000), pushes the same scene and animation as
:func:`rattle6d.viz.scene.build_scene_html` and returns a
:class:`ReplayServer`; the caller keeps it alive (:func:`serve_forever`
sleeps until Ctrl-C) and closes it, which ends the server subprocess.
"""

from __future__ import annotations

import contextlib
import subprocess
import time
import webbrowser
from pathlib import Path

import meshcat

from rattle6d.viz._atomic import VizError
from rattle6d.viz.run_log import RunLog
from rattle6d.viz.scene import SceneSummary, build_scene

#: File name of the run log in a run folder.
LOG_NAME = "log.npz"


class ReplayServer:
    """A running meshcat server holding a replay; close it to stop the server.

    Attributes:
        vis: The meshcat visualizer connected to the server.
        url: Web address of the viewer (localhost).
        summary: What was drawn.
    """

    def __init__(self, vis: meshcat.Visualizer, summary: SceneSummary) -> None:
        self.vis = vis
        self.url: str = vis.url()
        self.summary = summary

    @property
    def server_process(self) -> subprocess.Popen | None:
        """The ``meshcat-server`` subprocess (``None`` once closed)."""
        return getattr(self.vis.window, "server_proc", None)

    def close(self) -> None:
        """Stop the server subprocess and close the socket (idempotent)."""
        window = self.vis.window
        proc = getattr(window, "server_proc", None)
        if proc is not None:
            proc.terminate()
            try:
                proc.wait(timeout=5.0)
            except subprocess.TimeoutExpired:
                proc.kill()
                proc.wait()
            for stream in (proc.stdout, proc.stderr):
                if stream is not None:
                    stream.close()
            window.server_proc = None
        sock = getattr(window, "zmq_socket", None)
        if sock is not None:
            with contextlib.suppress(Exception):
                sock.close(linger=0)

    def __enter__(self) -> ReplayServer:
        return self

    def __exit__(self, *exc) -> None:
        self.close()


def serve_replay(
    run_dir: Path | str, scenario, robot, open_browser: bool = False, playback_speed: float = 1.0
) -> ReplayServer:
    """Load ``log.npz`` of a run folder and show it in a new local meshcat server.

    Args:
        run_dir: Run folder holding ``log.npz``.
        scenario: The scenario that was run.
        robot: The robot that was run.
        open_browser: Also open the URL in the default browser.
        playback_speed: Replay speed relative to real time.

    Returns:
        The running server (print or open ``.url``; call ``.close()`` when done).

    Raises:
        VizError: The run folder has no readable log, or the log does not match
            the scenario's mode.
    """
    log = RunLog.load_npz(Path(run_dir) / LOG_NAME)
    if log.mode != scenario.mode.name:
        raise VizError(
            f"{run_dir}: log mode {log.mode!r} does not match the scenario's mode "
            f"{scenario.mode.name!r}"
        )
    vis = meshcat.Visualizer()
    try:
        summary = build_scene(vis, log, scenario, robot, playback_speed=playback_speed)
        server = ReplayServer(vis, summary)
    except BaseException:
        ReplayServer(vis, SceneSummary((), 0, 0.0)).close()
        raise
    print(f"rattle6d view: replay of {log.scenario_name} at {server.url} (Ctrl-C to stop)")
    if open_browser:
        webbrowser.open(server.url, new=2)
    return server


def serve_forever(server: ReplayServer, poll_s: float = 1.0) -> None:
    """Sleep until Ctrl-C (or the server subprocess dies), then close the server."""
    try:
        while server.server_process is not None and server.server_process.poll() is None:
            time.sleep(poll_s)
    except KeyboardInterrupt:
        pass
    finally:
        server.close()
