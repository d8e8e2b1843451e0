"""The event stages: flagged events (the checkpoint), their figures, and each event's spectra and re-runs.

An event id encodes everything the per-event products depend on besides the ensemble and the
stage settings (category, trial and window), so an event that a changed criterion leaves as it
was keeps its products, and one that changes gets new ones. The per-event files live in
``results/events/<event_id>/`` (:mod:`fowt.pipeline.products`, scope ``event``).
"""

from __future__ import annotations

import csv
import dataclasses
import inspect
import json
import os
import time
from collections.abc import Mapping, Sequence
from pathlib import Path
from typing import Any

from fowt.errors import FowtInputError
from fowt.pipeline.stages.common import (
    json_arg,
    json_text,
    load_rotor,
    log,
    note_figure,
    open_ensemble,
    provenance,
    setting,
    with_cf,
)

EVENT_ID_COLUMN = "event_id"
#: The ``status`` of a per-event spectra file whose event has no room for a calm window.
SKIPPED = "skipped"
#: What an event id looks like (a Snakemake wildcard constraint).
EVENT_ID_PATTERN = r"[a-z_]+_trial\d+_-?[0-9.]+--?[0-9.]+s"
#: CF attributes of the re-runs' coordinates (the per-event files and the store gathering them).
RERUN_COORDS_CF: dict[str, dict[str, str]] = {
    "realization": {"units": "1", "long_name": "re-run realization number within its family"},
    "wind_seed": {"units": "1", "long_name": "seed of the re-run's wind stream (0: constant wind)"},
    "wave_seed": {"units": "1", "long_name": "seed of the re-run's wave stream (0: still water)"},
}
#: The event's primary shares (fowt.analysis.attribution.flat_numbers) carried along ``run`` by
#: the store gathering the re-runs, so a reader of one event's re-runs has its attribution too.
SHARE_COORDS: dict[str, str] = {
    "wind_share": "share of the anomaly reproduced by the same wind",
    "waves_share": "share of the anomaly reproduced by the same waves",
    "difference": "wind share less waves share",
}
SHARE_CF: dict[str, dict[str, str]] = {
    **{f"{name}{end}": {"units": "1", "long_name": text + what}
       for name, text in SHARE_COORDS.items()
       for end, what in (("", ""), ("_low", " (lower bound of the interval)"), ("_high", " (upper bound)"))},
    "still_water_share": {"units": "1", "long_name": "share reproduced by the same wind over still water"},
    "constant_wind_share": {"units": "1", "long_name": "share reproduced by the same waves under constant wind"},
}


# ----------------------------------------------------------------------------------------------
# Event ids and the events table
# ----------------------------------------------------------------------------------------------


def seconds_tag(value: float) -> str:
    """``512.5`` -> ``"512.5"``, ``1000.0`` -> ``"1000"`` (seconds to the millisecond, no exponent)."""
    text = f"{float(value):.3f}".rstrip("0").rstrip(".")
    return "0" if text in ("", "-0") else text


def event_id(category: str, trial: int, start_s: float, end_s: float) -> str:
    """The name of an event's folder: ``<category>_trial<trial>_<start>-<end>s`` (window in s)."""
    return f"{category}_trial{int(trial)}_{seconds_tag(start_s)}-{seconds_tag(end_s)}s"


def read_event_rows(path: str | os.PathLike) -> list[dict[str, str]]:
    """The events table's rows as strings (stdlib csv: the Snakefile reads it without pandas)."""
    try:
        with open(path, newline="", encoding="utf-8") as handle:
            rows = list(csv.DictReader(handle))
    except OSError as exc:
        raise FowtInputError(f"events: cannot read {path} ({exc.strerror or exc})") from None
    for row in rows:
        if EVENT_ID_COLUMN not in row or "category" not in row:
            raise FowtInputError(f"events: {path} has no {EVENT_ID_COLUMN!r} / 'category' columns; run `fowt events` again")
    return rows


def event_params(rows: Sequence[Mapping[str, str]], identifier: str) -> str:
    """An event's row as the canonical JSON a per-event job runs with: what its id encodes, and the seeds."""
    from fowt.pipeline.config import canonical_json

    for row in rows:
        if row[EVENT_ID_COLUMN] == identifier:
            return canonical_json(
                {
                    EVENT_ID_COLUMN: identifier,
                    "trial": int(row["trial"]),
                    "category": row["category"],
                    "start_s": float(row["start_s"]),
                    "end_s": float(row["end_s"]),
                    "wind_seed": int(row["wind_seed"]),
                    "wave_seed": int(row["wave_seed"]),
                }
            )
    raise FowtInputError(f"events: no event {identifier!r} in the events table")


def read_events_frame(path: str | os.PathLike) -> Any:
    """The events table as a pandas DataFrame (refused without its ``event_id`` column)."""
    import pandas as pd

    try:
        table = pd.read_csv(path)
    except (OSError, ValueError) as exc:
        raise FowtInputError(f"events: cannot read {path} ({exc})") from None
    if EVENT_ID_COLUMN not in table.columns:
        raise FowtInputError(f"events: {path} has no {EVENT_ID_COLUMN!r} column; run `fowt events` again")
    return table


def events(*, ensemble: str, spec_json: str, output: str, criteria: str, levels: str) -> None:
    """Flag and classify the ensemble's events (at most ``top_k`` per category): the events table
    (``output``), the criteria used and the pooled normal levels they are relative to (JSON)."""
    from fowt import store
    from fowt.analysis.events import EventCriteria, criteria_table, detect_events, normal_levels

    spec = json_arg("--spec-json", spec_json)
    rule = EventCriteria.from_mapping(spec.get("criteria"))
    top_k = int(setting(spec, "top_k"))
    trials = open_ensemble(ensemble)
    started = time.perf_counter()
    normal = normal_levels(trials, rule)
    table = detect_events(trials, rule, top_k=top_k, levels=normal)
    table[EVENT_ID_COLUMN] = [event_id(row.category, row.trial, row.start_s, row.end_s) for row in table.itertuples(index=False)]
    if table[EVENT_ID_COLUMN].duplicated().any():  # pragma: no cover - regions of one category are disjoint
        raise FowtInputError("events: two events share an id (category, trial and window)")
    attrs = provenance("events", spec, trials)
    store.write_text_atomic(
        criteria,
        json_text({**attrs, "top_k": top_k, "criteria": rule.to_dict(), "criteria_table": criteria_table(rule).to_dict("records")}),
    )
    store.write_text_atomic(levels, json_text({**attrs, "levels": normal.to_dict()}))
    store.write_text_atomic(output, table.to_csv(index=False))
    counts = table["category"].value_counts().to_dict() if len(table) else {}
    cut = int((table["starts_at_record_start"] | table["ends_at_record_end"]).sum())
    log(f"events: {len(table)} flagged (top {top_k} per category: {counts}; {cut} cut by the record's start or end, "
        f"their durations lower bounds) in {time.perf_counter() - started:.1f} s -> {output}")


# ----------------------------------------------------------------------------------------------
# One event: its trial, its figure
# ----------------------------------------------------------------------------------------------


def _event_from_json(text: str) -> dict[str, Any]:
    event = json_arg("--event-json", text)
    for key in ("trial", "category", "start_s", "end_s"):
        if key not in event:
            raise FowtInputError(f"--event-json: needs {key!r} (a row of the events table)")
    return event


def _trial_of(ensemble: Any, event: Mapping[str, Any]) -> Any:
    """The event's trial from the ensemble (dims trial=1, time), its seeds checked against the event's."""
    import numpy as np

    trial = int(event["trial"])
    if trial not in set(np.asarray(ensemble["trial"].values).tolist()):
        raise FowtInputError(f"event: trial {trial} is not in the ensemble; the events table is from another run")
    traj = ensemble.sel(trial=[trial]).load()
    for name in ("wind_seed", "wave_seed"):
        if name in traj.coords and name in event and int(traj[name].values[0]) != int(event[name]):
            raise FowtInputError(f"event: trial {trial}'s {name} differs from the ensemble's; the events table is from another run")
    return traj


def _with_stored_seeds(event: Mapping[str, Any], traj: Any) -> dict[str, Any]:
    """The event with the seeds its trial was simulated with."""
    return {**event, "wind_seed": int(traj["wind_seed"].values[0]), "wave_seed": int(traj["wave_seed"].values[0])}


def _event_attrs(event: Mapping[str, Any]) -> dict[str, Any]:
    return {
        "event_id": str(event.get(EVENT_ID_COLUMN, "")),
        "event_trial": int(event["trial"]),
        "event_category": str(event["category"]),
        "window_start_s": float(event["start_s"]),
        "window_end_s": float(event["end_s"]),
    }


def event_figure_percentiles() -> tuple[float, ...]:
    """The percentiles (%) :func:`fowt.figures.events.plot_event` draws: its outer and inner bands and the median."""
    from fowt.figures.events import plot_event

    parameters = inspect.signature(plot_event).parameters
    return tuple(sorted({*parameters["outer"].default, *parameters["inner"].default, 50.0}))


def event_figures(*, ensemble: str, bands: str, events: str, output_dir: str) -> None:
    """One figure per flagged event (``<event_id>.png``): its trial against the ensemble's bands."""
    import numpy as np

    from fowt import store
    from fowt.figures.events import plot_event

    table = read_events_frame(events)
    trials = open_ensemble(ensemble)
    percentiles = store.open_store(bands).load()
    have = np.asarray(percentiles["percentile"].values, dtype=float)
    missing = [p for p in event_figure_percentiles() if not np.isclose(have, p, rtol=0, atol=1e-9).any()]
    if missing:
        log(f"event figures: warning: the bands lack the percentiles {missing}; their bands are not drawn "
            "(add them to analysis.bands.percentiles)")
    with store.atomic_path(output_dir) as tmp:
        tmp.mkdir(parents=True)
        for row in table.to_dict("records"):
            plot_event(_trial_of(trials, row), percentiles, row, str(tmp / f"{row[EVENT_ID_COLUMN]}.png"))
    log(f"event figures: {len(table)} -> {output_dir}")


# ----------------------------------------------------------------------------------------------
# One event: spectra, and controlled re-runs with their attribution and verdict
# ----------------------------------------------------------------------------------------------


def event_spectra(*, ensemble: str, event_json: str, spec_json: str, output: str, figure: str) -> None:
    """The wind and wave spectra of one event's window against a calm window of its trial (netCDF),
    and their figure; a file and a figure saying why when the trial has no room for a calm window."""
    import xarray as xr

    from fowt import store
    from fowt.analysis.events import record_edges, truncation_note
    from fowt.analysis.reruns import SimulationSetup
    from fowt.analysis.spectra import event_spectra as compute_spectra
    from fowt.analysis.spectra import find_calm_window
    from fowt.figures.events import plot_spectra

    event = _event_from_json(event_json)
    spec = json_arg("--spec-json", spec_json)
    trials = open_ensemble(ensemble)
    traj = _trial_of(trials, event)
    event = _with_stored_seeds(event, traj)
    attrs = {**provenance("spectra", spec, trials), **_event_attrs(event)}
    window = (float(event["start_s"]), float(event["end_s"]))
    title = f"Trial {event['trial']}: {event['category']} {window[0]:g}–{window[1]:g} s"
    try:
        calm = find_calm_window(traj, window)
    except FowtInputError as exc:
        reason = " ".join(str(exc).split())
        store.write_netcdf(xr.Dataset(), output, attrs={**attrs, "status": SKIPPED, "reason": reason})
        note_figure(figure, f"{title}: no spectra", f"Skipped: {reason}.")
        log(f"event spectra: {event.get(EVENT_ID_COLUMN)} skipped ({reason})")
        return
    setup = SimulationSetup.from_attrs(trials.attrs)
    ds = compute_spectra(event, setup, calm_window=calm, max_frequency_hz=float(setting(spec, "max_frequency_hz")))
    window_cf = {
        "window_start_s": {"long_name": "start of the window (output time)"},
        "window_end_s": {"long_name": "end of the window (output time)"},
    }
    store.write_netcdf(with_cf(ds, window_cf, "spectra"), output, attrs={**attrs, "status": "ok", "reason": ""})
    record = traj["time"].values
    note = truncation_note(*record_edges(window, (float(record[0]), float(record[-1]))))
    # an event cut by the record's edges has the spectrum of its part inside the record only
    plot_spectra(ds, figure, title=f"{title}: spectra of the anomalous and a calm window"
                 + (f"\nThe event is {note}" if note else ""))
    log(f"event spectra: {event.get(EVENT_ID_COLUMN)} calm {calm[0]:g}–{calm[1]:g} s, "
        f"r(wind) {float(ds['wind_spectral_correlation']):.2f}, r(waves) {float(ds['wave_spectral_correlation']):.2f}")


def attribution_rule(spec: Mapping[str, Any]) -> Any:
    """The re-runs' attribution rule of the settings ``spec`` (:class:`fowt.analysis.criteria.AttributionRule`)."""
    from fowt.analysis.criteria import AttributionRule

    return AttributionRule(**spec.get("attribution", {}))


def baseline_trials(ensemble: Any, count: int, exclude: int, variables: Sequence[str]) -> Any:
    """The first ``count`` trials of the ensemble other than ``exclude`` (trials are independent
    draws, so these are a random sample, and they lie in the first chunks): ``variables`` loaded."""
    import numpy as np

    numbers = np.asarray(ensemble["trial"].values)
    chosen = numbers[numbers != int(exclude)][: max(0, int(count))]
    return ensemble[list(variables)].sel(trial=chosen).load()


def event_reruns(
    *,
    ensemble: str,
    rotor_table: str,
    event_json: str,
    spec_json: str,
    output_dir: str,
    verdict: str,
    figure: str,
    threads: int | None = None,
) -> None:
    """Controlled re-runs of one event (every family, one batch: ``<family>.nc`` in ``output_dir``),
    their attribution and verdict (JSON) and figure, with the ensemble's rotor table (its SHA-256 checked)."""
    from fowt import store
    from fowt.analysis.attribution import CATEGORY_MEASURES, MEASURES
    from fowt.analysis.reruns import FAMILIES, SimulationSetup, event_verdict, run_reruns
    from fowt.figures.events import plot_reruns

    event = _event_from_json(event_json)
    spec = json_arg("--spec-json", spec_json)
    rule = attribution_rule(spec)
    realizations = int(setting(spec, "realizations"))
    trials = open_ensemble(ensemble)
    stored = _trial_of(trials, event)
    event = _with_stored_seeds(event, stored)
    setup = SimulationSetup.from_attrs(trials.attrs, load_rotor(rotor_table, trials.attrs.get("rotor_table_sha256")))
    setup = dataclasses.replace(setup, diverged=spec.get("diverged_trials", "stop"))
    started = time.perf_counter()
    families = run_reruns(event, setup, realizations, original=stored, threads=threads)
    elapsed = time.perf_counter() - started
    variables = sorted({MEASURES[m].variable for m in CATEGORY_MEASURES[str(event["category"])]})
    baseline = baseline_trials(trials, int(spec.get("baseline_trials", 0)), int(event["trial"]), variables)
    label, numbers = event_verdict(families, original=stored, category=str(event["category"]), baseline=baseline,
                                   rule=rule)
    attrs = {**provenance("reruns", spec, trials), **_event_attrs(event), "verdict": label,
             "reason": numbers["reason"]}
    for family in FAMILIES:
        store.write_netcdf(with_cf(families[family], RERUN_COORDS_CF, "reruns"), Path(output_dir) / f"{family}.nc", attrs=attrs)
    n_runs = sum(ds.sizes["realization"] for ds in families.values())
    document = {
        **attrs,
        "label": label,
        "event": {k: event[k] for k in (EVENT_ID_COLUMN, "trial", "category", "start_s", "end_s", "wind_seed", "wave_seed")
                  if k in event},
        "realizations": realizations,
        "rerun_trajectories": n_runs,
        "baseline_trials": int(baseline.sizes["trial"]),
        "reproduction_max_abs_diff": json.loads(families["original"].attrs.get("reproduction_max_abs_diff", "{}")),
        "numbers": numbers,
    }
    store.write_text_atomic(verdict, json_text(document))
    plot_reruns(stored, families, (float(event["start_s"]), float(event["end_s"])), figure, attribution=numbers)
    primary = numbers["measures"][numbers["primary"]]
    log(f"event re-runs: {event.get(EVENT_ID_COLUMN)}: {n_runs} trajectories in {elapsed:.1f} s "
        f"({elapsed / n_runs:.3f} s each); S_wind {primary['wind']['estimate']:.2f} "
        f"[{primary['wind']['low']:.2f}, {primary['wind']['high']:.2f}], S_waves {primary['waves']['estimate']:.2f} "
        f"[{primary['waves']['low']:.2f}, {primary['waves']['high']:.2f}] ({numbers['primary']}): {label}")
