"""Live replay of a saved run in a local meshcat server (``rattle6d view``).

:func:`serve_replay` starts meshcat's server (as
:mod:`rattle6d.viz._meshcat_server`, which binds the web port on ``host`` only:
127.0.0.1 unless the caller asks otherwise; free ports from 7000 for the page,
from 6000 on 127.0.0.1 for the command socket), pushes the same scene and
animation as :func:`rattle6d.viz.scene.build_scene_html` and returns a
:class:`ReplayServer`; the caller keeps it alive (:func:`serve_forever`
sleeps until Ctrl-C) and closes it, which ends the server subprocess.
"""

from __future__ import annotations

import atexit
import contextlib
import io
import os
import select
import socket
import subprocess
import sys
import tempfile
import time
import webbrowser
from pathlib import Path
from typing import BinaryIO

import meshcat

from rattle6d.viz._atomic import VizError
from rattle6d.viz.run_log import RunLog
from rattle6d.viz.scene import SceneSummary, build_scene

#: File name of the run log in a run folder.
LOG_NAME = "log.npz"
#: Address the viewer's web server binds by default (this machine only).
DEFAULT_HOST = "127.0.0.1"
#: Longest wait for the server subprocess to report its URLs [s].
SERVER_START_TIMEOUT_S = 60.0


def check_host(host: str) -> str:
    """Refuse an address this machine cannot listen on, before starting the server.

    Args:
        host: Address or host name (an IPv6 address may be in brackets).

    Returns:
        The address without brackets.

    Raises:
        VizError: ``host`` is empty, unknown or not an address of this machine.
    """
    bare = host.strip().removeprefix("[").removesuffix("]")
    try:
        if not bare:
            raise ValueError("empty")
        with socket.create_server((bare, 0), family=_family(bare)):
            pass
    except (OSError, ValueError, UnicodeError) as err:
        raise VizError(
            f"cannot serve on host {host!r} ({err}); give an address of this "
            f"machine: {DEFAULT_HOST} (default), ::1, or 0.0.0.0 for every "
            f"interface"
        ) from None
    return bare


def _family(host: str) -> socket.AddressFamily:
    return socket.AF_INET6 if ":" in host else socket.AF_INET


def _start_server(host: str) -> tuple[subprocess.Popen, str, BinaryIO]:
    """Start :mod:`rattle6d.viz._meshcat_server`; return it, its ZeroMQ URL and its stderr."""
    host = check_host(host)
    package_root = str(Path(__file__).resolve().parents[2])
    meshcat_root = str(Path(meshcat.__file__).resolve().parents[1])
    env = dict(os.environ)
    env["PYTHONPATH"] = os.pathsep.join(
        p for p in (package_root, meshcat_root, env.get("PYTHONPATH", "")) if p
    )
    log = tempfile.TemporaryFile()
    proc = subprocess.Popen(
        [sys.executable, "-u", "-m", "rattle6d.viz._meshcat_server", "--host", host],
        stdout=subprocess.PIPE,
        stderr=log,
        env=env,
        start_new_session=True,
    )
    atexit.register(_kill, proc)
    deadline = time.monotonic() + SERVER_START_TIMEOUT_S
    line = ""
    while not line.startswith("zmq_url="):
        ready, _, _ = select.select([proc.stdout], [], [], max(deadline - time.monotonic(), 0))
        line = proc.stdout.readline().decode("utf-8").strip() if ready else ""
        if not ready or (not line and proc.poll() is not None):
            _kill(proc)
            log.seek(0)
            tail = log.read().decode("utf-8", "replace").strip().splitlines()[-1:]
            log.close()
            raise VizError(
                f"the meshcat server did not start on {host} ({tail[0] if tail else 'no output'})"
            )
    return proc, line.removeprefix("zmq_url="), log


def _kill(proc: subprocess.Popen) -> None:
    if proc.poll() is None:
        proc.kill()
        proc.wait()


class ReplayServer:
    """A running meshcat server holding a replay; close it to stop the server.

    Attributes:
        vis: The meshcat visualizer connected to the server.
        url: Web address of the viewer (on the host the server listens on).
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
            for stream in (proc.stdout, proc.stderr, getattr(window, "server_log", None)):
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
    run_dir: Path | str,
    scenario,
    robot,
    open_browser: bool = False,
    playback_speed: float = 1.0,
    host: str = DEFAULT_HOST,
) -> ReplayServer:
    """Load ``log.npz`` of a run folder and show it in a new local meshcat server.

    Args:
        run_dir: Run folder holding ``log.npz``.
        scenario: The scenario that was run.
        robot: The robot that was run.
        open_browser: Also open the URL in the default browser.
        playback_speed: Replay speed relative to real time.
        host: Address the viewer's web server listens on: ``127.0.0.1`` (default, this
            machine only), ``::1``, ``0.0.0.0`` (every interface) or one address of
            this machine. The command socket always stays on 127.0.0.1.

    Returns:
        The running server (print or open ``.url``; call ``.close()`` when done).

    Raises:
        VizError: The run folder has no readable log, the log does not match
            the scenario's mode, or the server cannot listen on ``host``.
    """
    log = RunLog.load_npz(Path(run_dir) / LOG_NAME)
    if log.mode != scenario.mode.name:
        raise VizError(
            f"{run_dir}: log mode {log.mode!r} does not match the scenario's mode "
            f"{scenario.mode.name!r}"
        )
    proc, zmq_url, server_log = _start_server(host)
    try:
        with contextlib.redirect_stdout(io.StringIO()):  # meshcat prints its URL; we print ours
            vis = meshcat.Visualizer(zmq_url=zmq_url)
    except BaseException:
        _kill(proc)
        server_log.close()
        raise
    vis.window.server_proc, vis.window.server_log = proc, server_log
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
