"""The dashboard is private by default, and no URL breaks it.

- the command ``fowt dashboard`` runs: without ``--address`` it listens on 127.0.0.1 and accepts
  only the origins ``localhost:PORT`` and ``127.0.0.1:PORT``; ``--address 0.0.0.0`` needs
  ``--allow-origin`` and accepts only the origins named; a bad value is one line naming the flag;
- a real server, started as a user starts it (``fowt dashboard RESULTS --port PORT``): it
  listens on 127.0.0.1 only (its sockets, read from /proc/net: nothing is sent beyond loopback),
  refuses a page or a websocket addressed to a foreign ``Host`` (a foreign site resolving its own
  name to 127.0.0.1, DNS rebinding) and a websocket from a foreign ``Origin``, with 403;
- the URL's query: long, malformed, unknown and repeated parameters are a message on the page
  (in Chromium), never a traceback in the server's log.
"""

from __future__ import annotations

import contextlib
import socket
import struct
import subprocess
import sys
import time
from pathlib import Path

import pytest

pytest.importorskip("panel", reason="needs panel (pip install -e '.[dashboard]')")

sys.path.insert(0, str(Path(__file__).resolve().parent))
from test_dashboard import make_results

from fowt import cli
from fowt.dashboard import server
from fowt.dashboard.state import MAX_PARAMETER_CHARS, page_parameters, read_query
from fowt.dashboard.views import PageLocation
from fowt.errors import FowtInputError

CHROMIUM = Path("/usr/bin/chromium")
CHROMIUM_ARGS = [
    "--headless", "--no-sandbox", "--disable-gpu", "--disable-quic", "--no-first-run",
    "--disable-background-networking", "--disable-component-update", "--disable-sync",
]
ARTIFACTS = Path(__file__).resolve().parents[2] / "tests" / "artifacts"
#: An origin of no server of ours (a reserved name, RFC 2606).
FOREIGN = "evil.example"


def option_values(command: list[str], flag: str) -> list[str]:
    return [command[i + 1] for i, word in enumerate(command[:-1]) if word == flag]


# ----------------------------------------------------------------------------------------------
# The command
# ----------------------------------------------------------------------------------------------


def test_by_default_the_server_listens_on_this_machine_and_accepts_only_its_local_origins():
    command = server.panel_serve_command("results", port=5123)
    assert option_values(command, "--address") == ["127.0.0.1"]
    assert sorted(option_values(command, "--allow-websocket-origin")) == ["127.0.0.1:5123", "localhost:5123"]
    assert option_values(command, "--auth-module") == [str(Path(server.__file__))]  # checks every request's Host


def test_listening_on_every_interface_accepts_only_the_origins_named():
    command = server.panel_serve_command("results", port=5123, address="0.0.0.0",
                                         origins=["Dashboard.example", "proxy.example:443", "dashboard.example:5123"])
    assert option_values(command, "--address") == ["0.0.0.0"]
    assert option_values(command, "--allow-websocket-origin") == ["dashboard.example:5123", "proxy.example:443"]
    with pytest.raises(FowtInputError, match="--allow-origin HOST"):
        server.panel_serve_command("results", port=5123, address="0.0.0.0")
    with pytest.raises(FowtInputError, match="--allow-origin HOST"):
        server.panel_serve_command("results", port=5123, address="::")


@pytest.mark.parametrize(("options", "named"), [
    (["--address", "1.2.3"], "--address: '1.2.3' is not allowed"),
    (["--address", "example.org"], "--address: 'example.org' is not allowed"),
    (["--address", "0.0.0.0"], "--address: 0.0.0.0 listens beyond this machine"),
    (["--address", "0.0.0.0", "--allow-origin", "http://dashboard.example"],
     "--allow-origin: 'http://dashboard.example' is not allowed"),
    (["--address", "0.0.0.0", "--allow-origin", "*"], "--allow-origin: '*' is not allowed"),
    (["--allow-origin", "dashboard.example:70000"], "--allow-origin: 'dashboard.example:70000' is not allowed"),
])
def test_a_bad_address_or_origin_is_one_line_naming_the_flag(capsys, tmp_path, options, named):
    assert cli.main(["dashboard", str(tmp_path), *options]) == 2
    error = capsys.readouterr().err
    assert error.startswith(f"fowt dashboard: error: {named}") and error.count("\n") == 1
    assert " use " in error or " name " in error  # and what is allowed


def test_the_help_says_where_the_server_listens(capsys):
    with pytest.raises(SystemExit):
        cli.main(["dashboard", "--help"])
    help_text = " ".join(capsys.readouterr().out.split())
    assert "It listens on 127.0.0.1 (this machine only) unless --address says otherwise" in help_text
    assert ("only requests addressed to localhost:PORT or 127.0.0.1:PORT, or to the origins --allow-origin names"
            in help_text)
    assert "--allow-origin HOST[:PORT]" in help_text


# ----------------------------------------------------------------------------------------------
# The URL's query, read by the page
# ----------------------------------------------------------------------------------------------


def test_the_query_is_read_within_bounds():
    assert read_query({"trial": [b"3"], "study": [b"paper"], "compare": [b" corrected "]}) == read_query(
        {"trial": ["3"], "study": ["paper"], "compare": ["corrected"]})
    for raw, trial in ((b"-1", -1), (b"abc", "abc"), (b"1e400", "1e400"), ("²".encode(), "²"), (b"--5", "--5")):
        assert read_query({"trial": [raw]}).trial == trial  # not a number: text, for the page to refuse
    oversized = read_query({"trial": [b"9" * 100_000]})
    assert oversized.trial is None and oversized.notes == (
        f"The URL's trial is 100,000 characters long; the page reads values of at most {MAX_PARAMETER_CHARS}. "
        "It is ignored.",)
    assert read_query({"trial": [b"1", b"2"]}).notes == ("The URL gives trial 2 times; give it once. It is ignored.",)
    assert read_query({"study": [b"\xff"]}).notes == ("The URL's study is not UTF-8 text. It is ignored.",)
    unknown = read_query({f"p{i}": [b"1"] for i in range(1000)} | {"x" * 10_000: [b"1"]})
    assert unknown.notes[0].startswith("The URL's 'p0', 'p1', 'p2' and 998 more are not read by this page")
    assert len(unknown.notes[0]) < 200


def test_the_pages_location_reads_any_url():
    # Panel's own Location converts "9" * 5000 to an int (ValueError) and "²" too: a traceback
    for search in ("?x=" + "9" * 5000, "?trial=%C2%B2", "?trial=1?x=2", "?=&&=", "?trial=3&trial=" + "9" * 100_000):
        location = PageLocation(search=search)
        assert location.query_params == page_parameters(search)
        location.search = "?trial=4&study=paper&colour=red"
        assert location.query_params == {"trial": "4", "study": "paper"}


# ----------------------------------------------------------------------------------------------
# A real server, started as the user starts it
# ----------------------------------------------------------------------------------------------


@contextlib.contextmanager
def fowt_dashboard(results: Path, log: Path):
    """``fowt dashboard RESULTS --port PORT`` (default arguments otherwise) on a free port; yields the port."""
    with socket.socket() as probe:
        probe.bind(("127.0.0.1", 0))
        port = probe.getsockname()[1]
    log.parent.mkdir(parents=True, exist_ok=True)
    with open(log, "w") as out:
        proc = subprocess.Popen([sys.executable, "-m", "fowt", "dashboard", str(results), "--port", str(port)],
                                stdout=out, stderr=subprocess.STDOUT)
    try:
        deadline = time.monotonic() + 60
        while not listening_addresses(port):
            started = proc.poll() is None and time.monotonic() < deadline
            assert started, f"fowt dashboard did not start:\n{log.read_text()}"
            time.sleep(0.2)
        yield port
    finally:
        server.stop(proc)


def listening_addresses(port: int) -> set[str]:
    """The local addresses of the TCP sockets listening on ``port``, from the kernel's tables."""
    found = set()
    for table, family, words in (("/proc/net/tcp", socket.AF_INET, 1), ("/proc/net/tcp6", socket.AF_INET6, 4)):
        with contextlib.suppress(FileNotFoundError):  # no IPv6
            for line in Path(table).read_text().splitlines()[1:]:
                local, _remote, state = line.split()[1:4]
                address, hex_port = local.split(":")
                if state == "0A" and int(hex_port, 16) == port:  # 0A: LISTEN
                    # the address is printed as 32-bit words in the machine's byte order
                    packed = b"".join(struct.pack("=I", int(address[8 * i:8 * i + 8], 16)) for i in range(words))
                    found.add(socket.inet_ntop(family, packed))
    return found


@pytest.fixture(scope="module")
def results_dir(tmp_path_factory) -> Path:
    return make_results(tmp_path_factory.mktemp("security") / "results")


@pytest.fixture(scope="module")
def dashboard(results_dir):
    """The port of ``fowt dashboard`` serving the fixture, and its log."""
    if not Path("/proc/net/tcp").exists():
        pytest.skip("reads the listening sockets from /proc/net/tcp (Linux)")
    log = ARTIFACTS / f"fowt-dashboard-security-{time.time_ns()}.log"
    with fowt_dashboard(results_dir, log) as port:
        yield port, log


@pytest.fixture()
def port(dashboard):
    """The dashboard's port; a traceback the server logs meanwhile fails the test."""
    port, log = dashboard
    start = log.stat().st_size
    yield port
    time.sleep(0.5)  # what the server does after the last answer (a session's end) is logged too
    with open(log) as text:
        text.seek(start)
        logged = text.read()
    assert "Traceback" not in logged, f"the dashboard server logged a traceback (see {log}):\n{logged[-3000:]}"


def status_line(port: int, head: str) -> str:
    """The status line the server answers the request ``head`` with ("" if it closes without one)."""
    with socket.create_connection(("127.0.0.1", port), timeout=30) as sock:
        try:
            sock.sendall(head.encode("latin-1") + b"\r\n\r\n")
            return sock.makefile("rb").readline().decode("latin-1").strip()
        except (BrokenPipeError, ConnectionResetError):  # closed before it read the whole request
            return ""


def page_request(host: str, path: str = "/app") -> str:
    return f"GET {path} HTTP/1.1\r\nHost: {host}\r\nConnection: close"


def websocket_upgrade(host: str, origin: str) -> str:
    return (f"GET /app/ws HTTP/1.1\r\nHost: {host}\r\nOrigin: {origin}\r\nUpgrade: websocket\r\nConnection: Upgrade\r\n"
            "Sec-WebSocket-Key: dGhlIHNhbXBsZSBub25jZQ==\r\nSec-WebSocket-Version: 13")


def test_fowt_dashboard_listens_on_127_0_0_1_only(port):
    assert listening_addresses(port) == {"127.0.0.1"}


def test_the_page_is_served_to_the_local_origins_only(port):
    assert status_line(port, page_request(f"127.0.0.1:{port}")) == "HTTP/1.1 200 OK"
    assert status_line(port, page_request(f"localhost:{port}")) == "HTTP/1.1 200 OK"
    # a foreign site whose name resolves to 127.0.0.1: its page would be the dashboard's
    assert status_line(port, page_request(f"{FOREIGN}:{port}")).startswith("HTTP/1.1 403")
    assert status_line(port, page_request(FOREIGN, "/")).startswith("HTTP/1.1 403")


def test_a_websocket_from_a_foreign_origin_is_refused(port):
    assert status_line(port, websocket_upgrade(f"127.0.0.1:{port}", f"http://{FOREIGN}")).startswith("HTTP/1.1 403")
    # the rebinding site's own page: Origin and Host agree, so Tornado skips its origin check
    rebinding = websocket_upgrade(f"{FOREIGN}:{port}", f"http://{FOREIGN}:{port}")
    assert status_line(port, rebinding).startswith("HTTP/1.1 403")


def test_a_url_beyond_the_servers_request_limit_is_closed_unanswered(port):
    # Tornado reads at most 64 KB of a request's head, then closes the connection: nothing of
    # Panel or the page has run, and the server serves the next request as before
    assert status_line(port, page_request(f"127.0.0.1:{port}", "/app?trial=" + "9" * 100_000)) == ""
    assert status_line(port, page_request(f"127.0.0.1:{port}")) == "HTTP/1.1 200 OK"


# ----------------------------------------------------------------------------------------------
# The URL's query, in the browser
# ----------------------------------------------------------------------------------------------

#: True once the page shows a trial in every trajectory panel and Bokeh has finished drawing.
RENDERED = """() => {
  if (!window.Bokeh || Bokeh.documents.length === 0 || !Bokeh.documents[0].is_idle) return false;
  const sources = [...Bokeh.documents[0].all_models]
    .filter(m => typeof m.name === "string" && m.name.startsWith("trajectory-"));
  return sources.length > 0 && sources.every(s => s.tags.length === 1 && s.tags[0] >= 0);
}"""


@pytest.fixture(scope="module")
def browser():
    if not CHROMIUM.exists():
        pytest.skip(f"needs Debian's Chromium at {CHROMIUM} (apt-get install chromium; .ci/run installs it)")
    playwright_api = pytest.importorskip("playwright.sync_api", reason="needs playwright (pip install -e '.[test]')")
    with playwright_api.sync_playwright() as p:
        chromium = p.chromium.launch(executable_path=str(CHROMIUM), args=CHROMIUM_ARGS)
        yield chromium
        chromium.close()


@pytest.mark.browser
@pytest.mark.parametrize(("query", "message"), [
    ("trial=" + "9" * 60_000, "The URL's trial is 60,000 characters long; the page reads values of at most 64."),
    ("trial=abc", "Trial 'abc' is not in the ensemble; choose a trial number from 0 to 5."),
    ("trial=-1", "Trial -1 is not in the ensemble"),
    ("trial=1e400", "Trial '1e400' is not in the ensemble"),
    ("trial=%C2%B2", "Trial '²' is not in the ensemble"),
    ("trial=--5", "Trial '--5' is not in the ensemble"),
    ("trial=1&trial=2", "The URL gives trial 2 times; give it once."),
    ("trial=%FF", "The URL's trial is not UTF-8 text."),
    ("x=" + "9" * 5000, "The URL's 'x' is not read by this page (its parameters are trial, study, compare)."),
    ("study=" + "s" * 5000, "The URL's study is 5,000 characters long"),
    ("compare=paper", "This results folder holds one study (no studies.json): the URL's study and compare are"),
])
def test_a_bad_query_is_a_message_on_the_page(browser, port, query, message):
    page = browser.new_page(viewport={"width": 1400, "height": 1000})
    errors: list[str] = []
    page.on("console", lambda m: errors.append(m.text) if m.type == "error" else None)
    page.on("pageerror", lambda e: errors.append(str(e)))
    try:
        page.goto(f"http://127.0.0.1:{port}/app?{query}")
        page.wait_for_function(RENDERED, timeout=30_000, polling=100)
        page.get_by_text(message, exact=False).wait_for(timeout=10_000)
        assert errors == []
    finally:
        page.close()
