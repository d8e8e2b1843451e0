"""Serving the dashboard: the ``panel serve`` command of ``fowt dashboard``, tests and benchmarks.

Light on purpose (no Panel import): ``fowt dashboard`` builds its command here and reports a
missing Panel in one line instead of an ImportError.
"""

from __future__ import annotations

import contextlib
import importlib.util
import os
import socket
import subprocess
import sys
import time
from collections.abc import Iterator
from importlib import resources
from pathlib import Path

from fowt.errors import FowtInputError

#: The page script that ``panel serve`` runs once per browser session (part of the package).
APP_FILE = Path(str(resources.files("fowt").joinpath("dashboard", "app.py")))
DEFAULT_PORT = 5006


def panel_serve_command(
    results: str | os.PathLike, *, port: int = DEFAULT_PORT, address: str | None = None, show: bool = False
) -> list[str]:
    """``python -m panel serve APP_FILE --port PORT [...] --args RESULTS`` with this interpreter."""
    if importlib.util.find_spec("panel") is None:
        raise FowtInputError("the dashboard needs Panel; install it with `pip install 'fowt[dashboard]'`")
    command = [sys.executable, "-m", "panel", "serve", str(APP_FILE), "--port", str(port)]
    if address is not None:
        command += ["--address", address, "--allow-websocket-origin", f"{address}:{port}"]
    if show:
        command.append("--show")
    return command + ["--args", str(results)]


def _free_port() -> int:
    with socket.socket() as sock:
        sock.bind(("127.0.0.1", 0))
        return int(sock.getsockname()[1])


@contextlib.contextmanager
def serve_dashboard(results: str | os.PathLike, log_path: str | os.PathLike) -> Iterator[str]:
    """The dashboard of ``results`` on a free 127.0.0.1 port, for tests and benchmarks.

    The server's output goes to ``log_path``; yields the page URL once the port accepts
    connections (RuntimeError if the server exits or has not started within 60 s).
    """
    port = _free_port()
    command = panel_serve_command(results, port=port, address="127.0.0.1")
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
        proc.terminate()
        try:
            proc.wait(timeout=10)
        except subprocess.TimeoutExpired:
            proc.kill()
            proc.wait()
