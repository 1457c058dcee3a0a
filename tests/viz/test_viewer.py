"""Live viewer server: listens on loopback only unless asked, on exactly the host asked."""

from __future__ import annotations

import ipaddress
import os
import socket
import urllib.request
from pathlib import Path
from urllib.parse import urlsplit

import pytest

from rattle6d.viz import VizError, serve_replay
from rattle6d.viz.viewer import check_host

PROC_NET = Path("/proc/net/tcp")
needs_proc = pytest.mark.skipif(not PROC_NET.exists(), reason="needs Linux /proc/net/tcp")


def _address(hex_addr: str) -> str:
    """Address of a /proc/net/tcp{,6} entry (host-order 32-bit words, little-endian here)."""
    raw = bytes.fromhex(hex_addr)
    raw = b"".join(raw[i : i + 4][::-1] for i in range(0, len(raw), 4))
    return str(ipaddress.ip_address(raw))


def listening_sockets(pid: int) -> set[tuple[str, int]]:
    """(address, port) of every TCP socket in LISTEN state that process ``pid`` holds."""
    inodes = set()
    for fd in Path(f"/proc/{pid}/fd").iterdir():
        target = os.readlink(fd)
        if target.startswith("socket:["):
            inodes.add(target[8:-1])
    out = set()
    for table in (PROC_NET, Path("/proc/net/tcp6")):
        if not table.exists():
            continue
        for line in table.read_text().splitlines()[1:]:
            fields = line.split()
            local, state, inode = fields[1], fields[3], fields[9]
            if state == "0A" and inode in inodes:  # 0A: TCP_LISTEN
                addr, port = local.split(":")
                out.add((_address(addr), int(port, 16)))
    return out


def _get(url: str) -> str:
    with urllib.request.urlopen(url, timeout=30) as reply:  # loopback only
        assert reply.status == 200
        return reply.read().decode("utf-8", "replace")


@needs_proc
def test_default_server_listens_on_loopback_only(granite_case, tmp_path):
    scenario, robot, log = granite_case
    log.save_npz(tmp_path / "log.npz")
    with serve_replay(tmp_path, scenario, robot) as server:
        url = urlsplit(server.url)
        assert url.hostname == "127.0.0.1"
        sockets = listening_sockets(server.server_process.pid)
        assert (("127.0.0.1", url.port)) in sockets  # the page
        assert len(sockets) >= 2  # and the command socket
        assert {addr for addr, _ in sockets} == {"127.0.0.1"}, sockets
        assert "meshcat" in _get(server.url).lower()


def _ipv6_loopback() -> bool:
    try:
        with socket.create_server(("::1", 0), family=socket.AF_INET6):
            return True
    except OSError:
        return False


@needs_proc
@pytest.mark.skipif(not _ipv6_loopback(), reason="no IPv6 loopback")
def test_host_parameter_binds_exactly_that_address(granite_case, tmp_path):
    scenario, robot, log = granite_case
    log.save_npz(tmp_path / "log.npz")
    with serve_replay(tmp_path, scenario, robot, host="::1") as server:
        url = urlsplit(server.url)
        assert server.url.startswith("http://[::1]:") and url.hostname == "::1"
        sockets = listening_sockets(server.server_process.pid)
        web = {addr for addr, port in sockets if port == url.port}
        assert web == {"::1"}
        assert {addr for addr, _ in sockets} == {"::1", "127.0.0.1"}  # commands stay local
        assert "meshcat" in _get(server.url).lower()


def test_hosts_that_cannot_be_served_are_refused(granite_case, tmp_path):
    scenario, robot, log = granite_case
    log.save_npz(tmp_path / "log.npz")
    for bad in ("", "192.0.2.1", "no such host.invalid"):  # 192.0.2.1: TEST-NET, not ours
        with pytest.raises(VizError, match="cannot serve on host"):
            serve_replay(tmp_path, scenario, robot, host=bad)
    assert check_host("[::1]") == "::1" or not _ipv6_loopback()
    assert check_host(" 127.0.0.1 ") == "127.0.0.1"
