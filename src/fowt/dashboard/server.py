"""Serving the dashboard: the ``panel serve`` command of ``fowt dashboard``, tests and benchmarks.

Light on purpose (no Panel import): ``fowt dashboard`` builds its command here and reports a
missing Panel, or a bad ``--address`` or ``--allow-origin``, in one line instead of a traceback.

Private by default: the server listens on 127.0.0.1 and serves only what is addressed to one of
its allowed origins, ``localhost:PORT`` and ``127.0.0.1:PORT`` unless ``--allow-origin`` names
others (a server listening beyond this machine must name them). Bokeh checks a websocket's
``Origin`` against that list (``panel serve --allow-websocket-origin``), unless the ``Origin`` is
the ``Host`` (Tornado skips the check then), and serves a page to any ``Host``. So this file is
also the server's ``--auth-module``, whose :func:`get_user_async` refuses (403) every request
whose ``Host`` is not in the list: a foreign site whose name resolves to 127.0.0.1 (DNS
rebinding) gets nothing.
"""

from __future__ import annotations

import contextlib
import importlib.util
import ipaddress
import logging
import os
import re
import socket
import subprocess
import sys
import time
from collections.abc import Iterator, Sequence
from importlib import resources
from pathlib import Path
from typing import Any

from fowt.errors import FowtInputError

#: The page script that ``panel serve`` runs once per browser session (part of the package).
APP_FILE = Path(str(resources.files("fowt").joinpath("dashboard", "app.py")))
DEFAULT_PORT = 5006
#: This machine only.
DEFAULT_ADDRESS = "127.0.0.1"
#: The names a browser on this machine reaches the default address by.
LOCAL_HOSTS = ("localhost", "127.0.0.1")
#: ``HOST`` or ``HOST:PORT`` as ``--allow-origin`` takes it: a DNS name or an IPv4 address (Bokeh's
#: origin list splits at ":", so it cannot hold an IPv6 address), no scheme, path or wildcard.
ORIGIN = re.compile(r"(?P<host>[a-z0-9](?:[a-z0-9-]{0,61}[a-z0-9])?(?:\.[a-z0-9](?:[a-z0-9-]{0,61}[a-z0-9])?)*)"
                    r"(?::(?P<port>[0-9]{1,5}))?")
#: The one user Bokeh's authentication hooks record: the dashboard has no accounts, it only checks
#: that a request is addressed to an allowed origin.
VISITOR = "visitor"

log = logging.getLogger(__name__)


def _is_loopback(address: str) -> bool:
    """Whether ``--address`` listens on this machine only (FowtInputError if it is no address)."""
    if address == "localhost":
        return True
    try:
        return ipaddress.ip_address(address).is_loopback
    except ValueError:
        raise FowtInputError(f"--address: {address!r} is not allowed; use an IP address of this machine "
                             f"(default {DEFAULT_ADDRESS}; 0.0.0.0 listens on every interface) or localhost") from None


def allowed_origins(address: str, port: int, named: Sequence[str] = ()) -> list[str]:
    """The ``HOST:PORT`` origins the server accepts: the ``named`` ones (``--allow-origin``; a HOST
    without port gets ``port``), else ``localhost:PORT`` and ``127.0.0.1:PORT`` (and the address
    itself, another IPv4 loopback one), which only a loopback ``address`` can serve: any other
    needs ``named`` (FowtInputError)."""
    loopback = _is_loopback(address)
    if not named:
        if not loopback:
            raise FowtInputError(f"--address: {address} listens beyond this machine; name the host its visitors "
                                 "type with --allow-origin HOST[:PORT] (e.g. --allow-origin dashboard.example)")
        hosts = LOCAL_HOSTS if ":" in address else (*LOCAL_HOSTS, address)  # no IPv6 host in Bokeh's list
        return [f"{host}:{port}" for host in dict.fromkeys(hosts)]
    origins = []
    for value in named:
        match = ORIGIN.fullmatch(value.lower())
        if match is None or not 0 < int(match["port"] or port) < 65536:
            raise FowtInputError(f"--allow-origin: {value!r} is not allowed; use HOST or HOST:PORT, the name and "
                                 "port visitors type (e.g. dashboard.example:5006), without scheme, path or wildcard")
        origins.append(f"{match['host']}:{int(match['port'] or port)}")
    return list(dict.fromkeys(origins))


def panel_serve_command(
    results: str | os.PathLike,
    *,
    port: int = DEFAULT_PORT,
    address: str = DEFAULT_ADDRESS,
    origins: Sequence[str] = (),
    show: bool = False,
) -> list[str]:
    """``python -m panel serve APP_FILE --port PORT --address ADDRESS [...] --args RESULTS`` with this interpreter.

    Accepts only :func:`allowed_origins` (``origins``: the ``--allow-origin`` values), as the
    websocket's ``Origin`` and as every request's ``Host``.
    """
    accepted = allowed_origins(address, port, origins)
    if importlib.util.find_spec("panel") is None:
        raise FowtInputError("the dashboard needs Panel; install it with `pip install 'fowt[dashboard]'`")
    command = [sys.executable, "-m", "panel", "serve", str(APP_FILE), "--port", str(port), "--address", address]
    for origin in accepted:
        command += ["--allow-websocket-origin", origin]
    command += ["--auth-module", str(Path(__file__))]
    if show:
        command.append("--show")
    return command + ["--args", str(results)]


# -- Bokeh's authentication hooks (this file is the server's --auth-module) ---------------------

#: Bokeh wants a login page beside an authentication hook. The dashboard has none and sends no one
#: to it: :func:`get_user_async` has answered every request it refuses.
login_url = "/"


async def get_user_async(request_handler: Any) -> str | None:
    """:data:`VISITOR` if the request's ``Host`` is an allowed origin; else None, the request refused (403).

    Bokeh awaits it before every page, session and websocket request, so nothing is run for a
    refused one. The list is the one Bokeh checks a websocket's ``Origin`` against
    (``--allow-websocket-origin``, or ``BOKEH_ALLOW_WS_ORIGIN`` when set, as Bokeh reads it). A
    refused page is answered here; a refused websocket by Panel, which answers 403 to any
    websocket without a user (answering it here too would finish its response twice).
    """
    from bokeh.server.util import check_allowlist
    from bokeh.server.views.ws import WSHandler
    from bokeh.settings import settings

    allowed = settings.allowed_ws_origin() or request_handler.application.websocket_origins
    host = request_handler.request.host.lower()
    if check_allowlist(host, allowed):
        return VISITOR
    log.warning("refused %s: Host %r is not one of the origins served (%s)", request_handler.request.path, host,
                ", ".join(sorted(allowed)))
    if not isinstance(request_handler, WSHandler):
        request_handler.send_error(403, reason="Host not allowed")
    return None


def _free_port() -> int:
    with socket.socket() as sock:
        sock.bind(("127.0.0.1", 0))
        return int(sock.getsockname()[1])


@contextlib.contextmanager
def serve_dashboard(results: str | os.PathLike, log_path: str | os.PathLike) -> Iterator[str]:
    """The dashboard of ``results`` on a free port, served as ``fowt dashboard`` serves it by default
    (127.0.0.1), for tests and benchmarks.

    The server's output goes to ``log_path``; yields the page URL once the port accepts
    connections (RuntimeError if the server exits or has not started within 60 s).
    """
    port = _free_port()
    command = panel_serve_command(results, port=port)
    log = Path(log_path)
    log.parent.mkdir(parents=True, exist_ok=True)
    with open(log, "w") as out:
        proc = subprocess.Popen(command, stdout=out, stderr=subprocess.STDOUT,
                                env={**os.environ, "BOKEH_LOG_LEVEL": "info"})
    try:
        deadline = time.monotonic() + 60
        while True:
            with contextlib.suppress(OSError), socket.create_connection(("127.0.0.1", port), timeout=0.5):
                break
            if proc.poll() is not None or time.monotonic() > deadline:
                raise RuntimeError(f"panel serve did not start: {log.read_text()[-2000:]}")
            time.sleep(0.2)
        yield f"http://127.0.0.1:{port}/{APP_FILE.stem}"
    finally:
        stop(proc)


def stop(proc: subprocess.Popen) -> None:
    """End a server process: asked to stop, killed if it has not within 10 s."""
    proc.terminate()
    try:
        proc.wait(timeout=10)
    except subprocess.TimeoutExpired:
        proc.kill()
        proc.wait()
