"""meshcat's server, listening on one address (``python -m rattle6d.viz._meshcat_server``).

meshcat's own ``meshcat-server`` binds its web port on every interface (0.0.0.0
and [::]). This one serves the same viewer page and WebSocket bridge on the
given ``--host`` only (default 127.0.0.1); its ZeroMQ command socket always
stays on 127.0.0.1. It prints ``zmq_url=...`` and ``web_url=...`` like
``meshcat-server``, then serves until terminated.
"""

from __future__ import annotations

import argparse

from meshcat.servers.zmqserver import ZMQWebSocketBridge

#: Address of the command socket (only the local Python process talks to it).
ZMQ_HOST = "127.0.0.1"


def url_host(host: str) -> str:
    """``host`` as written in a URL (IPv6 addresses in brackets)."""
    return f"[{host}]" if ":" in host and not host.startswith("[") else host


class HostBridge(ZMQWebSocketBridge):
    """meshcat's WebSocket bridge with the web server bound to ``host`` only."""

    def __init__(self, host: str) -> None:
        self.listen_host = host  # read by make_app, which the base __init__ calls
        super().__init__(host=ZMQ_HOST)
        self.web_url = f"http://{url_host(host)}:{self.fileserver_port}/static/"

    def make_app(self):
        """The tornado app of meshcat, whose ``listen`` binds ``listen_host`` only."""
        app = super().make_app()
        listen_all = app.listen
        app.listen = lambda port, **kw: listen_all(port, address=self.listen_host, **kw)
        return app


def main(argv: list[str] | None = None) -> None:
    """Start the bridge, print its URLs, serve until terminated."""
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--host", default="127.0.0.1", help="address of the web server")
    args = parser.parse_args(argv)
    bridge = HostBridge(args.host)
    print(f"zmq_url={bridge.zmq_url}", flush=True)
    print(f"web_url={bridge.web_url}", flush=True)
    try:
        bridge.run()
    except KeyboardInterrupt:
        pass


if __name__ == "__main__":
    main()
