"""The analysis stages: bands, distributions, the steady and K_d-sweep validation runs, extremes, heave-pitch.

Each reads the ensemble (or, for the validation runs, simulates from its settings), calls one
analysis of :mod:`fowt.analysis`, and writes its store (with provenance) and its figure.
``reductions`` makes the bands, distributions, extremes and heave-pitch products from one pass
over the ensemble (:mod:`fowt.analysis.ensemble_pass`), the same files as the four stages.
"""

from __future__ import annotations

import time
from collections.abc import Sequence
from typing import Any

from fowt.pipeline.stages.common import (
    json_arg,
    load_rotor,
    log,
    note_figure,
    open_ensemble,
    physics_attrs,
    provenance,
    rotor_attrs,
    setting,
    with_cf,
    write_figure,
    write_product,
)


def bands(*, ensemble: str, percentiles: Sequence[float], output: str, figure: str | None = None) -> None:
    """The ``percentiles`` (%) across the ensemble's trials at every time: a store and its figure."""
    _bands(open_ensemble(ensemble), None, percentiles, output, figure)


def _bands(trials: Any, summary: Any, percentiles: Sequence[float], output: str, figure: str | None) -> None:
    from fowt.analysis.bands import compute_bands
    from fowt.figures.bands import plot_bands

    result = compute_bands(trials, list(percentiles), summary=summary)
    write_product(result, output, provenance("bands", {"percentiles": percentiles}, trials))
    if figure:
        write_figure(plot_bands, result, figure)
    log(f"bands: percentiles {percentiles} -> {output}")


def distributions(*, ensemble: str, bins: int, stride: int, output: str, figure: str | None = None) -> None:
    """Pooled-state PDFs (every ``stride``-th sample, ``bins`` bins) and per-trial extreme-value PDFs."""
    _distributions(open_ensemble(ensemble), None, bins, stride, output, figure)


def _distributions(trials: Any, summary: Any, bins: int, stride: int, output: str, figure: str | None) -> None:
    from fowt.analysis.distributions import compute_distributions
    from fowt.figures.distributions import plot_distributions

    result = compute_distributions(trials, bins, stride, summary=summary)
    settings = {"bins": bins, "stride": stride}
    write_product(result, output, provenance("distributions", settings, trials))
    if figure:
        write_figure(plot_distributions, result, figure)
    log(f"distributions: {settings} -> {output}")


def steady(*, spec_json: str, rotor_table: str, output: str, threads: int | None = None, figure: str | None = None) -> None:
    """Steady runs (constant wind, still water) of the settings ``spec_json``: the states at every wind speed."""
    from fowt import spec as spec_dicts
    from fowt.analysis.steady import run_steady
    from fowt.figures.steady import plot_steady

    spec = json_arg("--spec-json", spec_json)
    physics = spec_dicts.physics_from_dict(setting(spec, "physics"))
    run = spec_dicts.run_from_dict(setting(spec, "run"))
    rotor = load_rotor(rotor_table, spec.get("rotor_table_sha256"))
    ds = run_steady(rotor, run, physics, duration_s=run.duration_s, window_s=float(setting(spec, "window_s")),
                    threads=threads)
    write_product(ds, output, {**provenance("steady", spec), **physics_attrs(physics), **rotor_attrs(spec, rotor_table)})
    if figure:
        write_figure(plot_steady, ds, figure)
    log(f"steady -> {output}")


def kd_sweep(*, spec_json: str, rotor_table: str, output: str, threads: int | None = None, figure: str | None = None) -> None:
    """The rotor-speed spread against the controller's derivative gain K_d (the settings ``spec_json``)."""
    import numpy as np

    from fowt import spec as spec_dicts
    from fowt.analysis.kd_sweep import run_kd_sweep
    from fowt.figures.kd_sweep import plot_kd_sweep

    spec = json_arg("--spec-json", spec_json)
    physics = spec_dicts.physics_from_dict(setting(spec, "physics"))
    environment = spec_dicts.environment_from_dict(setting(spec, "environment"))
    sweep = setting(spec, "kd_sweep")
    kd_values = np.linspace(float(sweep["kd_min"]), float(sweep["kd_max"]), int(sweep["kd_count"]))
    seed_root = int(setting(spec, "seed_root"))
    rotor = load_rotor(rotor_table, spec.get("rotor_table_sha256"))
    ds = run_kd_sweep(rotor, physics, environment, kd_values, float(sweep["duration_s"]), seed_root, threads=threads)
    attrs = {**provenance("kd_sweep", spec), **physics_attrs(physics), "seed_root": seed_root,
             **rotor_attrs(spec, rotor_table)}
    write_product(ds, output, attrs)
    if figure:
        write_figure(plot_kd_sweep, ds, figure)
    log(f"kd sweep: {kd_values.size} gains, best K_d {ds.attrs.get('best_kd')} -> {output}")


def extremes(*, ensemble: str, spec_json: str, output: str, gev: str, cooccurrence: str, figures_dir: str) -> None:
    """Per-trial extremes (a store), the co-occurrence table, GEV fits with bootstrap intervals (a
    table) and one figure per fit (``<variable>_<max|min>.png``; a note where no fit is possible)."""
    _extremes(open_ensemble(ensemble), None, json_arg("--spec-json", spec_json), output, gev, cooccurrence, figures_dir)


def _extremes(trials: Any, summary: Any, spec: dict[str, Any], output: str, gev: str, cooccurrence: str,
              figures_dir: str) -> None:
    from fowt import store
    from fowt.analysis.extremes import summarize_extremes

    started = time.perf_counter()
    fitted = summarize_extremes(
        trials,
        list(setting(spec, "variables")),
        n_boot=int(setting(spec, "n_boot")),
        seed=int(setting(spec, "seed")),
        return_periods=[float(p) for p in setting(spec, "return_periods")],
        confidence=float(setting(spec, "confidence")),
        summary=summary,
    )
    write_product(with_cf(fitted.extremes, {}, "extremes"), output, provenance("extremes", spec, trials))
    store.write_text_atomic(gev, fitted.gev.to_csv(index=False))
    store.write_text_atomic(cooccurrence, fitted.cooccurrence.to_csv(index=False))
    _write_gev_figures(fitted, trials, figures_dir)
    log(f"extremes: {len(fitted.gev)} GEV rows ({len(fitted.fits)} fitted), {len(fitted.cooccurrence)} "
        f"co-occurrence rows in {time.perf_counter() - started:.1f} s -> {output}")


def _write_gev_figures(summary: Any, trials: Any, figures_dir: str) -> None:
    """The folder of GEV figures, one per row of the GEV table, written whole (atomically)."""
    from fowt import store
    from fowt.figures.events import plot_gev

    with store.atomic_path(figures_dir) as tmp:
        tmp.mkdir(parents=True)
        for row in summary.gev.to_dict("records"):
            variable, kind = row["variable"], row["kind"]
            path = tmp / f"{variable}_{kind}.png"
            fit = summary.fits.get((variable, kind))
            if fit is None:
                note_figure(path, f"Generalized extreme value fit: {variable} per-trial {kind}ima",
                            f"No fit: {row.get('note') or 'the sample cannot be fitted'}")
            else:
                plot_gev(summary.extremes[f"{variable}_{kind}"].values, fit, str(path), variable=variable,
                         units=str(trials[variable].attrs.get("units", "")))


#: CF attributes the binned scatters and the conditional PDFs lack from the analysis.
BINNED_CF = {"bin": {"units": "1", "long_name": "bin index"}, "percentile": {"long_name": "percentile within the bin"}}
PDF_CF = {"percentile": {"long_name": "percentile of the response"}}


def heave_pitch(*, ensemble: str, spec_json: str, output: str, swapped: str, pdfs: str, figure: str | None = None) -> None:
    """Pitch binned by heave (``output``), heave binned by pitch (``swapped``), and the PDFs of each
    at the other's extremes (``pdfs``), with their figure."""
    _heave_pitch(open_ensemble(ensemble), None, json_arg("--spec-json", spec_json), output, swapped, pdfs, figure)


def _heave_pitch(trials: Any, summary: Any, spec: dict[str, Any], output: str, swapped: str, pdfs: str,
                 figure: str | None) -> None:
    from fowt.analysis.ensemble_pass import summarize_ensemble
    from fowt.analysis.heave_pitch import binned_scatter, conditional_pdfs, heave_pitch_needs, pdfs_by_response
    from fowt.figures.events import plot_heave_pitch

    bins, stride, mode = int(setting(spec, "bins")), int(setting(spec, "stride")), str(setting(spec, "pdf_mode"))
    if summary is None:
        summary = summarize_ensemble(trials, heave_pitch_needs(trials, stride=stride, mode=mode))
    pitch_by_heave = binned_scatter(trials, "heave", "pitch", bins=bins, stride=stride, summary=summary)
    heave_by_pitch = binned_scatter(trials, "pitch", "heave", bins=bins, stride=stride, summary=summary)
    conditional = conditional_pdfs(
        trials, "heave", "pitch", mode=mode, tail=float(setting(spec, "tail")),
        bins=int(setting(spec, "pdf_bins")), stride=stride, summary=summary,
    )
    attrs = provenance("heave_pitch", spec, trials)
    write_product(with_cf(pitch_by_heave, BINNED_CF, "heave_pitch"), output, attrs)
    write_product(with_cf(heave_by_pitch, BINNED_CF, "pitch_heave"), swapped, {**attrs, "product": "pitch_heave"})
    write_product(with_cf(pdfs_by_response(conditional), PDF_CF, "heave_pitch_pdfs"), pdfs, {**attrs, "product": "heave_pitch_pdfs"})
    if figure:
        plot_heave_pitch([pitch_by_heave, heave_by_pitch], conditional, figure)
    log(f"heave-pitch: r = {pitch_by_heave.attrs['pearson_r']:.3f} ({pitch_by_heave.attrs['n_samples']} pairs) "
        f"-> {output}")


def reductions(
    *, ensemble: str, spec_json: str, bands: str, bands_figure: str, distributions: str, distributions_figure: str,
    extremes: str, gev: str, cooccurrence: str, gev_figures: str, heave_pitch: str, pitch_heave: str,
    heave_pitch_pdfs: str, heave_pitch_figure: str,
) -> None:
    """The products of ``bands``, ``distributions``, ``extremes`` and ``heave-pitch`` from one pass over
    the ensemble; ``spec_json`` holds each one's settings under its name."""
    from fowt.analysis.bands import bands_needs
    from fowt.analysis.distributions import distributions_needs
    from fowt.analysis.ensemble_pass import summarize_ensemble
    from fowt.analysis.extremes import extremes_needs
    from fowt.analysis.heave_pitch import heave_pitch_needs

    spec = json_arg("--spec-json", spec_json)
    settings = {name: setting(spec, name) for name in ("bands", "distributions", "extremes", "heave_pitch")}
    percentiles = [float(p) for p in setting(settings["bands"], "percentiles")]
    bins, stride = int(setting(settings["distributions"], "bins")), int(setting(settings["distributions"], "stride"))
    pair = settings["heave_pitch"]
    trials = open_ensemble(ensemble)
    started = time.perf_counter()
    summary = summarize_ensemble(
        trials,
        bands_needs(trials, percentiles) | distributions_needs(trials, stride) | extremes_needs(trials)
        | heave_pitch_needs(trials, stride=int(setting(pair, "stride")), mode=str(setting(pair, "pdf_mode"))),
    )
    log(f"reductions: one pass over {trials.sizes['trial']} trials in {time.perf_counter() - started:.1f} s")
    _bands(trials, summary, percentiles, bands, bands_figure)
    _distributions(trials, summary, bins, stride, distributions, distributions_figure)
    _extremes(trials, summary, settings["extremes"], extremes, gev, cooccurrence, gev_figures)
    _heave_pitch(trials, summary, pair, heave_pitch, pitch_heave, heave_pitch_pdfs, heave_pitch_figure)
