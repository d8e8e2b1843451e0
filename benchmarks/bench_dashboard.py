"""Dashboard speed on a full-size store: time to first render and time to switch trial.

    .venv/bin/python benchmarks/bench_dashboard.py [--trials 10000] [--block-size 250] [--time-chunk 256] [--check]

Synthesizes (once, cached in ``benchmarks/output/dashboard-<trials>x<block>/``) a results folder
of the study's shape: ``trials`` × 3001 samples (0…1500 s every 0.5 s) of the twelve float32
channels, chunked one simulation block of trials × ``time_chunk`` samples (the study's default),
written with fowt's own writers
(:func:`fowt.store.write_block`, :func:`fowt.store.build_ensemble`), plus bands and distributions
(computed on a subset of the trials, for speed; layouts are the real ones) and the catalog
(:func:`fowt.pipeline.catalog.build_catalog`). The data are smooth random series (AR(1) noise), so the
chunks compress like real float32 trajectories do, i.e. hardly.

Then it measures

- **server side**: opening the folder (catalog, ensemble metadata, bands), building a session's
  page, and switching trial (the read of one trial: its block's chunk of every time range of every
  channel; cold = a block not
  read before);
- **in the browser** (when ``/usr/bin/chromium`` exists): ``panel serve dashboard/app.py --args
  FOLDER`` on 127.0.0.1, headless Chromium via Playwright; *first render* = from navigation to
  every trajectory panel drawn (the Bokeh document idle with the first trial's data), on a fresh
  server (cold) and again (warm); *switch* = from typing a trial number (Enter) until every
  panel holds that trial's data and the document is idle, for trials in blocks not read before.

Targets: first render ≤ 3 s, switch ≤ 1 s. ``--check`` exits 1 when a target is missed.
"""

from __future__ import annotations

import argparse
import contextlib
import json
import os
import shutil
import statistics
import time
from pathlib import Path

import numpy as np

REPO = Path(__file__).resolve().parents[1]
OUTPUT = REPO / "benchmarks" / "output"
CHROMIUM = Path("/usr/bin/chromium")
CHROMIUM_ARGS = [
    "--headless", "--no-sandbox", "--disable-gpu", "--disable-quic", "--no-first-run",
    "--disable-background-networking", "--disable-component-update", "--disable-sync",
]
FIRST_RENDER_TARGET_S = 3.0
SWITCH_TARGET_S = 1.0
N_TIME = 3001
DT = 0.5

CHANNELS = {
    # name: (units, long name, mean, spread)
    "wind_speed": ("m s-1", "hub-height horizontal wind speed", 20.0, 2.5),
    "wave_elevation": ("m", "wave surface elevation at the mean surge position", 0.0, 1.5),
    "surge": ("m", "platform surge (downwind positive)", 2.0, 1.0),
    "surge_velocity": ("m s-1", "platform surge velocity", 0.0, 0.4),
    "heave": ("m", "platform heave (upward positive, from the rest position)", -0.01, 0.05),
    "heave_velocity": ("m s-1", "platform heave velocity", 0.0, 0.05),
    "pitch": ("degree", "platform pitch", 0.1, 0.2),
    "pitch_rate": ("degree s-1", "platform pitch rate", 0.0, 0.2),
    "pitch_acceleration": ("degree s-1 per sample", "platform pitch acceleration", 0.0, 0.1),
    "rotor_speed": ("rpm", "rotor (low-speed shaft) speed", 12.1, 0.2),
    "blade_pitch": ("degree", "collective blade pitch angle", 17.0, 3.0),
    "tendon_tension": ("N", "mean axial tension per tendon", -1.0e6, 1.0e4),
}


def log(message: str) -> None:
    print(f"[{time.strftime('%H:%M:%S')}] {message}", flush=True)


# ----------------------------------------------------------------------------------------------
# The synthetic results folder
# ----------------------------------------------------------------------------------------------


def _block_dataset(start: int, stop: int, rng: np.random.Generator):
    import xarray as xr
    from scipy.signal import lfilter

    n = stop - start
    data = {}
    for name, (units, long_name, mean, spread) in CHANNELS.items():
        noise = rng.standard_normal((n, N_TIME), dtype=np.float32)
        series = lfilter([np.sqrt(1 - 0.95**2)], [1.0, -0.95], noise, axis=1).astype(np.float32)
        data[name] = (("trial", "time"), mean + spread * series, {"units": units, "long_name": long_name})
    ds = xr.Dataset(
        data,
        coords={
            "trial": ("trial", np.arange(start, stop, dtype=np.int64)),
            "time": ("time", np.arange(N_TIME) * DT, {"units": "s", "long_name": "time since the end of the spin-up"}),
        },
        attrs={"physics_preset": "synthetic", "seed_root": 0},
    )
    ds["wind_seed"] = ("trial", rng.integers(0, 2**63, n, dtype=np.uint64), {"long_name": "seed of the trial's wind stream"})
    ds["wave_seed"] = ("trial", rng.integers(0, 2**63, n, dtype=np.uint64), {"long_name": "seed of the trial's wave stream"})
    return ds


def synthetic_events(ensemble, n_per_category: int = 20, seed: int = 7):
    """An events table of the study's size (fowt.analysis.events' columns, top 20 per category), random rows."""
    import pandas as pd

    from fowt.analysis.events import CATEGORIES, EVENT_COLUMNS

    rng = np.random.default_rng(seed)
    n_trials = int(ensemble.sizes["trial"])
    t_end = float(ensemble["time"].values[-1])
    rows = []
    for category in CATEGORIES:
        for rank in range(1, n_per_category + 1):
            trial = int(rng.integers(0, n_trials))
            start = float(np.round(rng.uniform(0, t_end - 300), 1))
            duration = float(np.round(rng.uniform(20, 300), 1))
            row = {name: float(rng.normal()) for name in EVENT_COLUMNS}
            row.update(trial=trial, category=category, rank=rank, start_s=start, end_s=start + duration, duration_s=duration,
                       score=float(n_per_category + 1 - rank), wind_seed=int(ensemble["wind_seed"].values[trial]),
                       wave_seed=int(ensemble["wave_seed"].values[trial]))
            rows.append(row)
    return pd.DataFrame(rows, columns=list(EVENT_COLUMNS))


def synthesize(folder: Path, n_trials: int, block_size: int, time_chunk: int, subset: int = 500) -> Path:
    """Write (once) a results folder of ``n_trials`` synthetic trials; returns the folder.

    The events table and the catalog are rewritten every time (cheap); the stores only when
    missing.
    """
    from fowt import store
    from fowt.analysis.bands import compute_bands
    from fowt.analysis.distributions import compute_distributions
    from fowt.pipeline import catalog as fcatalog

    results = folder
    marker = folder / ".complete"
    simulation_hash = "synthetic000000"
    started = time.perf_counter()
    if not marker.exists():
        if folder.exists():
            shutil.rmtree(folder)
        rng = np.random.default_rng(20240)
        blocks = []
        for start in range(0, n_trials, block_size):
            stop = min(n_trials, start + block_size)
            path = store.block_path(results, simulation_hash, start, stop)
            store.write_block(_block_dataset(start, stop, rng), path, attrs={"config_hash": simulation_hash},
                              chunk_times=time_chunk)
            blocks.append(path)
        log(f"synthetic: {len(blocks)} blocks of {block_size} trials in {time.perf_counter() - started:.1f} s")
        store.build_ensemble(blocks, results / store.ENSEMBLE_STORE)
        ensemble = store.open_ensemble(results)
        sample = ensemble.isel(trial=slice(0, min(subset, n_trials))).load()
        bands = compute_bands(sample)
        bands.attrs["n_trials"] = n_trials  # (computed on a subset: timing only)
        store.write_dataset(bands, results / "bands.zarr", attrs={"product": "bands"})
        dist = compute_distributions(sample)
        dist.attrs["n_trials"] = n_trials
        store.write_dataset(dist, results / "distributions.zarr", attrs={"product": "distributions"})
        marker.write_text(json.dumps({"n_trials": n_trials, "block_size": block_size, "time_chunk": time_chunk}))
        size = sum(f.stat().st_size for f in (results / store.ENSEMBLE_STORE).rglob("*") if f.is_file())
        log(f"synthetic: stores ready ({size / 2**30:.2f} GiB ensemble) in {time.perf_counter() - started:.1f} s")
    synthetic_events(store.open_ensemble(results)).to_csv(results / "events.csv", index=False)
    products = tuple(p for p in fcatalog.PRODUCTS if p[0] != "events") + (
        ("events", "events.csv", None, "Flagged events (synthetic)", "ensemble"),
    )
    saved, fcatalog.PRODUCTS = fcatalog.PRODUCTS, products  # until fowt.pipeline.catalog lists the events itself
    try:
        fcatalog.build_catalog(
            results, results / "catalog" / "catalog.json",
            study={"n_trials": n_trials, "preset": "synthetic", "simulation_hash": simulation_hash},
        )
    finally:
        fcatalog.PRODUCTS = saved
    return folder


# ----------------------------------------------------------------------------------------------
# Server-side timings
# ----------------------------------------------------------------------------------------------


def drop_page_cache_hint() -> None:
    with contextlib.suppress(OSError):
        with open("/proc/sys/vm/drop_caches", "w") as handle:  # root only; harmless otherwise
            handle.write("1\n")


def server_side(folder: Path, block_size: int, n_trials: int) -> dict[str, float]:
    from fowt.dashboard.data import open_results
    from fowt.dashboard.views import Dashboard

    out: dict[str, float] = {}
    t = time.perf_counter()
    results = open_results(folder)
    out["open_results_s"] = time.perf_counter() - t
    t = time.perf_counter()
    app = Dashboard(results)
    out["build_page_s"] = time.perf_counter() - t
    cold, warm = [], []
    for k in range(1, 6):
        trial = (k * 7 * block_size + 3) % n_trials
        t = time.perf_counter()
        app.state.set_trial(trial)
        cold.append(time.perf_counter() - t)
        t = time.perf_counter()
        app.state.set_trial(trial + 1 if trial + 1 < n_trials else trial - 1)
        warm.append(time.perf_counter() - t)
    out["switch_cold_block_median_s"] = statistics.median(cold)
    out["switch_cold_block_max_s"] = max(cold)
    out["switch_same_block_median_s"] = statistics.median(warm)
    t = time.perf_counter()
    results.heave_pitch()
    out["heave_pitch_first_s"] = time.perf_counter() - t
    return out


# ----------------------------------------------------------------------------------------------
# Browser timings
# ----------------------------------------------------------------------------------------------


RENDERED_JS = """(trial) => {
  if (!window.Bokeh || Bokeh.documents.length === 0) return false;
  const doc = Bokeh.documents[0];
  if (!doc.is_idle) return false;
  const sources = [...doc.all_models].filter(m => typeof m.name === "string" && m.name.startsWith("trajectory-"));
  if (sources.length === 0) return false;
  return sources.every(s => s.tags.length === 1 && (trial === null ? s.tags[0] >= 0 : s.tags[0] === trial));
}"""


def browser_side(folder: Path, block_size: int, n_trials: int) -> dict[str, float]:
    from playwright.sync_api import sync_playwright

    out: dict[str, float] = {}
    from fowt.dashboard.server import serve_dashboard

    with serve_dashboard(folder, OUTPUT / "panel-serve.log") as url, sync_playwright() as p:
        browser = p.chromium.launch(executable_path=str(CHROMIUM), args=CHROMIUM_ARGS)
        try:
            for label in ("cold", "warm"):
                page = browser.new_page(viewport={"width": 1400, "height": 1000})
                t = time.perf_counter()
                page.goto(url)
                page.wait_for_function(RENDERED_JS, arg=None, timeout=60_000, polling=20)
                out[f"first_render_{label}_s"] = time.perf_counter() - t
                if label == "cold":
                    page.close()
            switches = []
            box = page.locator("input.bk-input").first
            for k in range(1, 6):
                trial = (k * 11 * block_size + 5) % n_trials
                box.fill(str(trial))
                t = time.perf_counter()
                box.press("Enter")
                page.wait_for_function(RENDERED_JS, arg=trial, timeout=30_000, polling=10)
                switches.append(time.perf_counter() - t)
            out["switch_trial_median_s"] = statistics.median(switches)
            out["switch_trial_max_s"] = max(switches)
            page.locator(".bk-tab", has_text="Events").click()
            rows = page.locator(".tabulator-row")
            rows.first.wait_for(timeout=30_000)
            t = time.perf_counter()
            rows.nth(2).click()
            page.wait_for_function(
                "() => Bokeh.documents[0].get_model_by_name('event-trajectory-surge') !== null && Bokeh.documents[0].is_idle",
                timeout=30_000, polling=10,
            )
            out["select_event_row_s"] = time.perf_counter() - t
            OUTPUT.mkdir(parents=True, exist_ok=True)
            page.screenshot(path=str(OUTPUT / "bench_dashboard.png"))
        finally:
            browser.close()
    return out


def main(argv: list[str] | None = None) -> int:
    from fowt.pipeline.study import StudyConfig

    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--trials", type=int, default=10_000)
    parser.add_argument("--block-size", type=int, default=250)
    parser.add_argument("--time-chunk", type=int, default=StudyConfig.model_fields["time_chunk"].default,
                        help="samples per chunk along time (default: the study's)")
    parser.add_argument("--folder", type=Path, default=None, help="synthetic results folder (default benchmarks/output/...)")
    parser.add_argument("--no-browser", action="store_true")
    parser.add_argument("--check", action="store_true", help="exit 1 if a target is missed")
    args = parser.parse_args(argv)
    os.environ.setdefault("NUMBA_NUM_THREADS", "2")
    folder = args.folder or OUTPUT / f"dashboard-{args.trials}x{args.block_size}x{args.time_chunk}"
    synthesize(folder, args.trials, args.block_size, args.time_chunk)
    timings = server_side(folder, args.block_size, args.trials)
    if not args.no_browser:
        if CHROMIUM.exists():
            timings.update(browser_side(folder, args.block_size, args.trials))
        else:
            log(f"browser timings skipped: {CHROMIUM} is missing (apt-get install chromium)")
    print(f"\ndashboard on {args.trials} trials x {N_TIME} samples, chunks of {args.block_size} trials x {args.time_chunk} samples")
    for key, value in timings.items():
        print(f"  {key:32s} {value:8.3f}")
    missed = []
    first = timings.get("first_render_cold_s")
    switch = timings.get("switch_trial_max_s")
    if first is not None:
        ok = first <= FIRST_RENDER_TARGET_S
        print(f"time to first render   {first:6.2f} s  (target <= {FIRST_RENDER_TARGET_S:g} s) {'ok' if ok else 'MISSED'}")
        missed += [] if ok else ["first render"]
    if switch is not None:
        ok = switch <= SWITCH_TARGET_S
        print(f"time to switch trial   {switch:6.2f} s  (worst of 5; target <= {SWITCH_TARGET_S:g} s) {'ok' if ok else 'MISSED'}")
        missed += [] if ok else ["switch trial"]
    return 1 if (args.check and missed) else 0


if __name__ == "__main__":
    raise SystemExit(main())
