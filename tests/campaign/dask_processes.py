"""A real Dask cluster on 127.0.0.1 for the tests: ``dask scheduler``, ``dask worker`` processes."""

from __future__ import annotations

import json
import os
import signal
import subprocess
import sys
import time
from pathlib import Path

HERE = Path(__file__).resolve().parent
ROOT = HERE.parents[1]
DASK = Path(sys.executable).with_name("dask")
SCHEDULER_ARGS = ("scheduler", "--host", "127.0.0.1", "--port", "0", "--no-dashboard")
WORKER_ARGS = ("--nthreads", "1", "--no-nanny", "--no-dashboard", "--host", "127.0.0.1")
WORKER_ARGS += ("--preload", "rattle6d.campaign.worker")  # Ctrl-C is the driver's


class DaskProcesses:
    """A scheduler and ``workers`` single-threaded worker processes (no nanny: killed is gone).

    Args:
        folder: Where the scheduler file and the logs go.
        workers: Worker processes.
        env: Extra environment of every process.
    """

    def __init__(self, folder: Path, workers: int = 2, env: dict | None = None) -> None:
        self.folder = folder
        self.env = {
            **os.environ,
            # the package, and this folder (the tests' runners)
            "PYTHONPATH": os.pathsep.join([str(ROOT), str(HERE), os.environ.get("PYTHONPATH", "")]),
            "OPENBLAS_NUM_THREADS": "1",
            "DASK_DISTRIBUTED__WORKER__PROFILE__ENABLED": "False",
            **(env or {}),
        }
        self.file = folder / "scheduler.json"
        self.procs: list[subprocess.Popen] = []
        self._logs: list = []
        self.scheduler = self._start(
            [*SCHEDULER_ARGS, "--scheduler-file", str(self.file)],
            "scheduler",
        )
        self.address = self._wait_for_address()
        self.workers = [
            self._start(
                ["worker", self.address, *WORKER_ARGS, "--name", f"w{i}"],
                f"worker{i}",
            )
            for i in range(workers)
        ]

    def _start(self, args: list[str], log: str) -> subprocess.Popen:
        out = open(self.folder / f"{log}.log", "wb")
        self._logs.append(out)
        proc = subprocess.Popen(
            [str(DASK), *args], env=self.env, stdout=out, stderr=subprocess.STDOUT, cwd=self.folder
        )
        self.procs.append(proc)
        return proc

    def _wait_for_address(self, timeout_s: float = 60.0) -> str:
        t0 = time.monotonic()
        while time.monotonic() - t0 < timeout_s:
            if self.file.exists():
                try:
                    return json.loads(self.file.read_text())["address"]
                except (ValueError, KeyError):
                    pass
            if self.scheduler.poll() is not None:
                raise RuntimeError((self.folder / "scheduler.log").read_text())
            time.sleep(0.1)
        raise TimeoutError("dask scheduler did not start")

    def wait_for_workers(self, n: int, timeout_s: float = 120.0) -> None:
        from distributed import Client

        with Client(self.address, timeout="30s") as client:
            client.wait_for_workers(n, timeout=timeout_s)

    def close(self) -> None:
        for proc in reversed(self.procs):
            if proc.poll() is None:
                proc.send_signal(signal.SIGTERM)
        for proc in self.procs:
            try:
                proc.wait(timeout=20)
            except subprocess.TimeoutExpired:
                proc.kill()
                proc.wait()
        for out in self._logs:
            out.close()
