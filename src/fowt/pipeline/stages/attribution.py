"""The ensemble's attribution stage: wind, waves and their interaction for a sample of trials.

A random sample of the ensemble's trials (fixed by its root seed: :func:`population_sample`)
is re-run twice each, once with its own wind and new waves and once with its own waves and new
wind; their per-trial anomaly measures and the shares they imply are the ``attribution``
product (:func:`fowt.analysis.attribution.population_shares`).
"""

from __future__ import annotations

import dataclasses
import time
from typing import Any

from fowt.pipeline.stages.common import (
    json_arg,
    load_rotor,
    log,
    open_ensemble,
    provenance,
    setting,
    with_cf,
    write_product,
)

SAMPLES: tuple[str, ...] = ("original", "same_wind", "same_waves")
ATTRIBUTION_CF: dict[str, dict[str, str]] = {
    "trial": {"units": "1", "long_name": "sampled trial number"},
    "measure": {"long_name": "per-trial anomaly measure"},
    "quantity": {"long_name": "first-order share (wind, waves), interaction, or total share (wind_total, waves_total)"},
    "sample": {"long_name": "original trial, its re-run with the same wind (new waves), with the same waves (new wind)"},
    "max_pitch_rate_envelope": {"units": "degree s-1", "long_name": "largest moving-RMS envelope of the pitch rate"},
    "max_abs_pitch": {"units": "degree", "long_name": "largest |pitch|"},
    "max_surge": {"units": "m", "long_name": "largest surge"},
    "min_heave": {"units": "m", "long_name": "lowest heave"},
    "estimate": {"units": "1", "long_name": "share of the measure's ensemble variance"},
    "low": {"units": "1", "long_name": "lower bound of the bootstrap interval"},
    "high": {"units": "1", "long_name": "upper bound of the bootstrap interval"},
}


def _dataset(measures: dict[str, Any], table: Any, confidence: float) -> Any:
    import numpy as np
    import xarray as xr

    trials = measures["original"].index.to_numpy()
    data = {
        name: (("trial", "sample"), np.stack([measures[s].loc[trials, name].to_numpy() for s in SAMPLES], axis=1))
        for name in measures["original"].columns
    }
    shares = table.set_index(["measure", "quantity"])[["estimate", "low", "high"]].to_xarray()
    ds = xr.Dataset(data, coords={"trial": trials, "sample": list(SAMPLES)})
    ds = xr.merge([ds, shares])
    ds.attrs.update(confidence=confidence)
    return ds


def attribution(*, ensemble: str, rotor_table: str, spec_json: str, output: str, table: str, figure: str,
                threads: int | None = None) -> None:
    """The ensemble's attribution (``output`` store, ``table`` CSV, ``figure``) from re-runs of a
    sample of ``population_trials`` trials (module docstring)."""
    from fowt import store
    from fowt.analysis.attribution import population_sample, population_shares, trial_measures
    from fowt.analysis.reruns import SimulationSetup, population_reruns
    from fowt.figures.attribution import plot_population
    from fowt.pipeline.stages.events import attribution_rule

    spec = json_arg("--spec-json", spec_json)
    rule = attribution_rule(spec)
    count = int(setting(spec, "population_trials"))
    trials = open_ensemble(ensemble)
    setup = SimulationSetup.from_attrs(trials.attrs, load_rotor(rotor_table, trials.attrs.get("rotor_table_sha256")))
    setup = dataclasses.replace(setup, diverged=spec.get("diverged_trials", "stop"))
    sample = population_sample(trials["trial"].values, count, setup.root_seed)
    stored = trials.sel(trial=sample)
    seeds = stored[["wind_seed", "wave_seed"]].to_dataframe().reset_index()[["trial", "wind_seed", "wave_seed"]]
    variables = sorted({"pitch_rate", "pitch", "surge", "heave"})
    started = time.perf_counter()
    original = trial_measures(stored[variables].load(), rule.envelope_window_s)

    def progress(done: int, total: int) -> None:
        log(f"attribution: {done}/{total} trials re-run ({time.perf_counter() - started:.0f} s)")

    same_wind, same_waves = population_reruns(seeds, setup, threads=threads, envelope_window_s=rule.envelope_window_s,
                                              progress=progress)
    elapsed = time.perf_counter() - started
    if len(same_wind) < len(original):  # diverged_trials: exclude left out the trials of a diverged re-run
        log(f"attribution: {len(original) - len(same_wind)} sampled trials left out: one of their re-runs diverged")
        original = original.loc[same_wind.index]
    shares = population_shares(original, same_wind, same_waves, rule)
    measures = {"original": original, "same_wind": same_wind, "same_waves": same_waves}
    ds = with_cf(_dataset(measures, shares, rule.confidence), ATTRIBUTION_CF, "attribution")
    # the cost goes to the log only: the products stay bitwise reproducible
    attrs = {**provenance("attribution", spec, trials), "rerun_trajectories": 2 * len(sample)}
    write_product(ds, output, attrs)
    store.write_text_atomic(table, shares.to_csv(index=False))
    plot_population(shares, figure, confidence=rule.confidence, n_trials=len(sample))
    primary = shares[(shares.measure == "max_pitch_rate_envelope")].set_index("quantity")
    log(f"attribution: {len(sample)} trials, {2 * len(sample)} re-runs in {elapsed:.1f} s; max pitch-rate envelope: "
        + ", ".join(f"{q} {primary.loc[q, 'estimate']:.2f} [{primary.loc[q, 'low']:.2f}, {primary.loc[q, 'high']:.2f}]"
                    for q in ("wind", "waves", "interaction")) + f" -> {output}")
