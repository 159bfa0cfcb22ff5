"""Serve the explorer: bind the port first (a port in use is a one-line error), then serve the
Dash app with Werkzeug's threaded server until interrupted. Binds 127.0.0.1 unless told
otherwise; any other host gets a warning that the page can be reached from elsewhere."""

from __future__ import annotations

import errno
import logging
import socket
import sys
import webbrowser

from werkzeug.serving import make_server

from bugjax._src.errors import BugjaxError

LOCAL = "127.0.0.1"


def bind(app, host: str = LOCAL, port: int = 8050):
    """A Werkzeug server for ``app`` bound to ``host:port`` (not serving yet)."""
    try:
        with socket.socket(socket.AF_INET6 if ":" in host else socket.AF_INET) as probe:
            probe.setsockopt(socket.SOL_SOCKET, socket.SO_REUSEADDR, 1)  # as Werkzeug binds
            probe.bind((host, port))  # Werkzeug prints its own lines and exits on a taken port
        return make_server(host, port, app, threaded=True)
    except OSError as exc:
        why = "in use" if exc.errno == errno.EADDRINUSE else (exc.strerror or str(exc))
        raise BugjaxError(f"cannot listen on {host}:{port} ({why}); pass --port with a free port") from None
    except SystemExit:  # Werkzeug exits when the port is taken on some platforms
        raise BugjaxError(f"cannot listen on {host}:{port} (in use); pass --port with a free port") from None


def serve(server, host: str, open_browser: bool = True) -> None:
    """Print the address (and the warning for a non-local host), open the browser, serve."""
    url = f"http://{host if host not in ('0.0.0.0', '::') else LOCAL}:{server.server_port}/"
    if host != LOCAL:
        print(f"warning: serving on {host}: the page (and the sweep files it serves) can be reached from other "
              "machines", file=sys.stderr)
    print(f"bugjax explore: serving on {url} (Ctrl-C to stop)", file=sys.stderr, flush=True)
    logging.getLogger("werkzeug").setLevel(logging.WARNING)  # no line per request; errors still show
    if open_browser:
        webbrowser.open(url)
    try:
        server.serve_forever()
    finally:
        server.server_close()
