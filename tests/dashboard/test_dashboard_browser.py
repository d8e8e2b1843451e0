"""The dashboard in a real browser: ``panel serve dashboard/app.py`` driven by Playwright + Debian's Chromium.

- the page loads with no JavaScript error (console errors, page errors, failed requests);
- choosing a trial redraws every panel with that trial's data (read back from the Bokeh
  document in the page and compared with the store);
- choosing an event row navigates to it (its trial and window, in both tabs);
- the distributions tab draws; a missing results folder gives a page that says what is missing;
- a multi-study folder (``studies.json``): ``?study=&compare=&trial=`` opens that trial in two
  studies side by side, and choosing a study switches the panels and the URL.

Screenshots go to ``tests/artifacts/`` (gitignored). Needs ``/usr/bin/chromium`` (``.ci/run``
installs it; ``apt-get install chromium``); skipped otherwise.
"""

from __future__ import annotations

import contextlib
import sys
import time
from pathlib import Path

import numpy as np
import pytest

pytestmark = pytest.mark.browser

REPO = Path(__file__).resolve().parents[2]
ARTIFACTS = REPO / "tests" / "artifacts"
CHROMIUM = Path("/usr/bin/chromium")
CHROMIUM_ARGS = [
    "--headless", "--no-sandbox", "--disable-gpu", "--disable-quic", "--no-first-run",
    "--disable-background-networking", "--disable-component-update", "--disable-sync",
]

if not CHROMIUM.exists():
    pytest.skip(f"needs Debian's Chromium at {CHROMIUM} (apt-get install chromium; .ci/run installs it)", allow_module_level=True)
playwright_api = pytest.importorskip("playwright.sync_api", reason="needs playwright (pip install -e '.[test]')")
pytest.importorskip("panel", reason="needs panel (pip install -e '.[dashboard]')")

sys.path.insert(0, str(Path(__file__).resolve().parent))
from test_dashboard import EVENT_ROWS, display_window, make_results
from test_dashboard_studies import make_studies

from fowt import store
from fowt.dashboard import server as dashboard_server

# True once every trajectory panel in the page holds trial `trial` (any trial if null) and
# Bokeh has finished drawing.
RENDERED = """([prefix, trial]) => {
  if (!window.Bokeh || Bokeh.documents.length === 0) return false;
  const doc = Bokeh.documents[0];
  if (!doc.is_idle) return false;
  const sources = [...doc.all_models].filter(m => typeof m.name === "string" && m.name.startsWith(prefix + "trajectory-"));
  if (sources.length === 0) return false;
  return sources.every(s => s.tags.length === 1 && (trial === null ? s.tags[0] >= 0 : s.tags[0] === trial));
}"""
VALUES = """([name]) => {
  const m = Bokeh.documents[0].get_model_by_name(name);
  return m === null ? null : {tags: m.tags, value: Array.from(m.data.value, v => (Number.isNaN(v) ? null : v)), time: Array.from(m.data.time)};
}"""

# True once the URL's `key` is `value` and the page holds one model of each trajectory name: a
# new study's page replaces the old one's models, which BokehJS forgets only when it recomputes
# its model index (a timer of 30 s after a partial update), so the test makes it recompute.
REPLACED = """([key, value]) => {
  if (new URLSearchParams(window.location.search).get(key) !== value) return false;
  const doc = Bokeh.documents[0];
  doc._recompute_all_models();
  const names = [...doc.all_models].map(m => m.name).filter(n => typeof n === "string" && n.includes("trajectory-"));
  return doc.is_idle && names.length > 0 && names.length === new Set(names).size;
}"""


@contextlib.contextmanager
def serve(results: Path):
    """The dashboard on a free port; its server log is kept as an artifact, and a traceback in it
    fails the test (the page must turn every problem into words)."""
    log = ARTIFACTS / f"panel-serve-{results.name}-{time.time_ns()}.log"
    with dashboard_server.serve_dashboard(results, log) as address:
        yield address
    text = log.read_text()
    assert "Traceback" not in text, f"the dashboard server logged a traceback (see {log}):\n{text[-3000:]}"


@pytest.fixture(scope="module")
def results_dir(tmp_path_factory) -> Path:
    return make_results(tmp_path_factory.mktemp("browser") / "results")


@pytest.fixture(scope="module")
def url(results_dir):
    with serve(results_dir) as address:
        yield address


@pytest.fixture(scope="module")
def browser():
    with playwright_api.sync_playwright() as p:
        chromium = p.chromium.launch(executable_path=str(CHROMIUM), args=CHROMIUM_ARGS)
        yield chromium
        chromium.close()


class Page:
    """A page with its JavaScript problems collected."""

    def __init__(self, browser, url: str):
        self.page = browser.new_page(viewport={"width": 1400, "height": 1000})
        self.errors: list[str] = []
        self.page.on("console", lambda m: self.errors.append(f"console.{m.type}: {m.text}") if m.type == "error" else None)
        self.page.on("pageerror", lambda e: self.errors.append(f"pageerror: {e}"))
        self.page.on("requestfailed", lambda r: self.errors.append(f"request failed: {r.url} {r.failure}"))
        self.page.goto(url)

    def rendered(self, trial=None, prefix: str = "", timeout: float = 30_000) -> None:
        self.page.wait_for_function(RENDERED, arg=[prefix, trial], timeout=timeout, polling=50)

    def values(self, name: str) -> dict:
        return self.page.evaluate(VALUES, [name])

    def screenshot(self, name: str) -> None:
        ARTIFACTS.mkdir(parents=True, exist_ok=True)
        self.page.screenshot(path=str(ARTIFACTS / name), full_page=True)

    def close(self) -> None:
        self.page.close()


@pytest.fixture()
def page(browser, url):
    p = Page(browser, url)
    yield p
    p.close()


def _stored(results_dir: Path, name: str, trial: int) -> np.ndarray:
    return store.open_ensemble(results_dir)[name].sel(trial=trial).values


def test_page_loads_without_javascript_errors(page, results_dir):
    page.rendered()
    page.page.wait_for_timeout(300)
    assert page.errors == []
    assert page.page.get_by_text("fowt: trajectories against the ensemble").count() == 1
    first = page.values("trajectory-surge")
    assert first["tags"] == [0]
    np.testing.assert_allclose(first["value"], _stored(results_dir, "surge", 0), rtol=1e-6)
    page.screenshot("dashboard-trajectories.png")


def test_choosing_a_trial_redraws_with_its_data(page, results_dir):
    page.rendered(0)
    box = page.page.locator("input.bk-input").first  # the trial number
    box.fill("4")
    box.press("Enter")
    page.rendered(4)
    for name in ("wind_speed", "surge", "pitch_acceleration", "blade_pitch"):
        shown = page.values(f"trajectory-{name}")
        np.testing.assert_allclose(shown["value"], _stored(results_dir, name, 4), rtol=1e-6)
    assert page.page.get_by_text("Trial 4", exact=False).count() >= 1
    page.page.get_by_role("button", name="next ▶").click()
    page.rendered(5)
    np.testing.assert_allclose(page.values("trajectory-heave")["value"], _stored(results_dir, "heave", 5), rtol=1e-6)
    assert page.errors == []
    page.screenshot("dashboard-trial-5.png")


def test_a_trial_not_in_the_ensemble_is_refused(page):
    page.rendered(0)
    box = page.page.locator("input.bk-input").first
    box.fill("3")
    box.press("Enter")
    page.rendered(3)
    # the widget's bounds clamp what can be typed; the state stays on a real trial either way
    box.fill("999")
    box.press("Enter")
    page.page.wait_for_timeout(500)
    tags = page.values("trajectory-surge")["tags"]
    assert tags[0] in range(6)
    assert page.errors == []


def test_choosing_an_event_row_navigates_to_it(page, results_dir):
    page.rendered(0)
    page.page.locator(".bk-tab", has_text="Events").click()
    rows = page.page.locator(".tabulator-row")
    rows.first.wait_for(timeout=15_000)
    assert rows.count() == len(EVENT_ROWS)
    trial, category, *_ = EVENT_ROWS[1]
    window = display_window(1)
    rows.nth(1).click()
    page.rendered(trial, prefix="event-")
    shown = page.values("event-trajectory-surge")
    stored = _stored(results_dir, "surge", trial)
    time_axis = store.open_ensemble(results_dir)["time"].values
    keep = (time_axis >= shown["time"][0] - 1e-6) & (time_axis <= shown["time"][-1] + 1e-6)
    np.testing.assert_allclose(shown["value"], stored[keep], rtol=1e-6)
    assert shown["time"][0] <= window[0] and shown["time"][-1] >= window[1]
    assert page.page.get_by_text(f"Trial {trial}: {category}", exact=False).count() == 1
    page.page.wait_for_function(
        "() => ['spectrum-wind_amplitude', 'rerun-envelope-same-wind', 'event-shares'].every(n => Bokeh.documents[0].get_model_by_name(n) !== null)"
        " && Bokeh.documents[0].is_idle",
        timeout=30_000,
    )
    assert page.page.get_by_text("Verdict:", exact=False).count() == 1
    page.screenshot("dashboard-event.png")
    # the trajectory browser followed: that trial, that window
    page.page.locator(".bk-tab", has_text="Trajectories").click()
    page.rendered(trial)
    x_range = page.page.evaluate("() => { const r = Bokeh.documents[0].get_model_by_name('time-range'); return [r.start, r.end]; }")
    assert x_range == [window[0], window[1]]
    assert page.page.locator("input.bk-input").first.input_value() == str(trial)
    assert page.errors == []
    page.screenshot("dashboard-event-trajectories.png")


def test_distributions_tab(page):
    page.rendered(0)
    page.page.locator(".bk-tab", has_text="Distributions").click()
    page.page.wait_for_function(
        "() => Bokeh.documents[0].get_model_by_name('heave-pitch') !== null && Bokeh.documents[0].is_idle",
        timeout=30_000,
    )
    assert page.page.get_by_text("Heave–pitch binned scatter").count() == 1
    assert page.errors == []
    page.screenshot("dashboard-distributions.png")


def test_trial_from_the_url(browser, url, results_dir):
    p = Page(browser, url + "?trial=2")
    try:
        p.rendered(2)
        np.testing.assert_allclose(p.values("trajectory-pitch")["value"], _stored(results_dir, "pitch", 2), rtol=1e-6)
        assert p.errors == []
    finally:
        p.close()


def test_missing_results_folder_says_what_to_run(browser, tmp_path):
    with serve(tmp_path / "no-results-here") as address:
        p = Page(browser, address)
        try:
            p.page.get_by_text("No results folder", exact=False).wait_for(timeout=30_000)
            assert p.page.get_by_text("snakemake -c2", exact=False).count() >= 1
            assert p.page.get_by_text("Traceback").count() == 0
            assert p.errors == []
            p.screenshot("dashboard-missing-results.png")
        finally:
            p.close()


def test_two_studies_side_by_side(browser, tmp_path_factory):
    root = make_studies(tmp_path_factory.mktemp("browser-studies") / "results")
    with serve(root) as address:
        p = Page(browser, address + "?study=paper&compare=corrected&trial=3")
        try:
            p.rendered(3)
            p.rendered(3, prefix="compare-")
            for prefix, study in (("", "paper"), ("compare-", "corrected")):
                shown = p.values(f"{prefix}trajectory-pitch")["value"]
                np.testing.assert_allclose(shown, _stored(root / study, "pitch", 3), rtol=1e-6)
            assert p.page.get_by_text("Trials are paired: trial 3", exact=False).count() == 1
            p.screenshot("dashboard-two-studies.png")
            p.page.locator("select").first.select_option("corrected")  # the compared study: the two swap
            p.page.wait_for_function(REPLACED, arg=["study", "corrected"], timeout=30_000, polling=100)
            p.rendered(3)
            np.testing.assert_allclose(p.values("trajectory-pitch")["value"], _stored(root / "corrected", "pitch", 3), rtol=1e-6)
            np.testing.assert_allclose(p.values("compare-trajectory-pitch")["value"], _stored(root / "paper", "pitch", 3),
                                       rtol=1e-6)
            query = p.page.evaluate("() => Object.fromEntries(new URLSearchParams(window.location.search))")
            assert query == {"study": "corrected", "compare": "paper", "trial": "3"}
            assert p.errors == []
            p.screenshot("dashboard-two-studies-swapped.png")
        finally:
            p.close()
