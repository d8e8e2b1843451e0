"""The tails stage: tail probabilities by subset simulation (``tails.zarr``, ``tails.csv``), and its figure.

``fowt tails`` runs it on the settings file the study writes (:class:`~fowt.pipeline.tails_settings.TailsStage`)
or on the flags of ``fowt tails`` (cli). Nothing is written until every score is done: an
interrupted run leaves no partial CCDF behind and starts again from its first level.
"""

from __future__ import annotations

import os
import time
from typing import Any

from fowt.errors import FowtInputError
from fowt.pipeline.stages.common import log, provenance, read_json, with_cf, write_figure, write_product

def read_stage(path: str | os.PathLike) -> Any:
    """The stage's settings file parsed into its model (one line naming the field when it is not one)."""
    from pydantic import ValidationError

    from fowt.pipeline.config import format_validation_error
    from fowt.pipeline.tails_settings import TailsStage

    document = read_json("--settings", path)
    try:
        return TailsStage.model_validate(document)
    except ValidationError as exc:
        raise FowtInputError(format_validation_error(exc).replace("config:", f"--settings {path}:", 1)) from None


def run_stage(stage: Any, rotor: Any, *, threads: int | None = None,
              progress: bool = True) -> tuple[Any, Any, Any, dict[str, dict[str, float]]]:
    """Every score of ``stage`` on the rotor table ``rotor``: the tails Dataset, the table, the attribution
    and each score's cost (trials, wall and CPU seconds: logged, never in the products, which stay the
    same bit for bit from run to run)."""
    import pandas as pd

    from fowt.analysis.scores import Score
    from fowt.analysis.tail_attribution import attribute_tail, typical_extreme
    from fowt.analysis.tail_dataset import score_dataset, tails_dataset
    from fowt.analysis.tails import TailModel, tail_probabilities

    physics, environment, run = stage.model_parts()
    model = TailModel(physics, environment, run, rotor, threads)
    settings = stage.tails
    per_score, tables, attributions, costs = [], [], [], {}
    for name in settings.scores:
        score = Score.parse(name)
        started, cpu = time.perf_counter(), time.process_time()
        log(f"tails: {score.describe()}: {settings.runs} runs of N = {settings.n_per_level}, p0 = {settings.p0:g} "
            f"to P = {settings.target_probability:g} ({settings.cost()} trials of dimension {model.space.dimension})")
        result = tail_probabilities(model, score, settings.subset(score), settings.runs, budget=settings.budget,
                                    progress=progress)
        attribution = attribute_tail(model, result, settings.attribution_probabilities,
                                     samples=settings.attribution_samples,
                                     realizations=settings.attribution_realizations, seed=settings.seed)
        typical = typical_extreme(model, result)
        one = score_dataset(result, attribution, typical)
        costs[name] = {"trials": result.evaluations + int(attribution["samples"].sum() * 2 * settings.attribution_realizations),
                       "wall_s": time.perf_counter() - started, "cpu_s": time.process_time() - cpu}
        per_score.append(one)
        tables.append(result.table)
        attributions.append(attribution)
        last = result.table.iloc[-1]
        log(f"tails: {score.name}: P({score.name} beyond {last['level']:.4g} {score.units}) = {last['probability']:.3g} "
            f"[{last['lower']:.3g}, {last['upper']:.3g}], CoV {last['cov']:.2f} (spread {last['cov_spread']:.2f}); "
            f"{costs[name]['trials']} trials in {costs[name]['wall_s']:.0f} s wall, {costs[name]['cpu_s']:.0f} s CPU; tail: "
            + ", ".join(f"P≈{row.probability:.0e} {row.verdict}" for row in attribution.itertuples()))
        diverged = result.diverged()
        if diverged["probability"] > 0:
            log(f"tails: {score.name}: trials diverge (leave the model's envelope) with P = {diverged['probability']:.3g} "
                f"[{diverged['lower']:.3g}, {diverged['upper']:.3g}] ({diverged['runs_with']} of {settings.runs} runs "
                "found divergences at their last level)")
    plain = {**settings.model_dump(mode="json"), "dimension": model.space.dimension}
    ds = tails_dataset(per_score, plain, stage.simulation)
    return ds, pd.concat(tables, ignore_index=True), pd.concat(attributions, ignore_index=True), costs


def write_outputs(ds: Any, table: Any, attribution: Any, stage: Any, *, output: str | os.PathLike,
                  table_path: str | os.PathLike, attribution_path: str | os.PathLike) -> None:
    """The store, then the tables, each atomically; the store carries the stage's provenance."""
    from fowt import store

    write_product(with_cf(ds, {}, "tails"), output,
                  {**provenance("tails", stage.plain()), "rotor_table": stage.rotor_table,
                   "rotor_table_sha256": stage.rotor_table_sha256})
    store.write_text_atomic(table_path, table.to_csv(index=False))
    store.write_text_atomic(attribution_path, attribution.to_csv(index=False))


def tails(*, settings: str, rotor_table: str, output: str, table: str, attribution: str,
          threads: int | None = None, no_progress: bool = False) -> None:
    """Tail probabilities of the settings file's scores (``tails/settings.json``) on the rotor table
    ``rotor_table``: the store ``output`` (tails.zarr) and the tables ``table`` and ``attribution``."""
    from fowt.pipeline.stages.common import load_rotor

    stage = read_stage(settings)
    rotor = load_rotor(rotor_table, stage.rotor_table_sha256)
    ds, levels, tail, _ = run_stage(stage, rotor, threads=threads, progress=not no_progress)
    write_outputs(ds, levels, tail, stage, output=output, table_path=table, attribution_path=attribution)
    log(f"tails: {', '.join(stage.tails.scores)} -> {output}")


def tails_figure(*, tails: str, output: str, extremes: str | None = None, bands: str | None = None) -> None:
    """The figure of ``tails`` (tails.zarr), with the ensemble's brute-force CCDF and GEV return levels
    from ``extremes`` (extremes.zarr) and the typical extreme against ``bands`` (bands.zarr) when given."""
    from fowt import store
    from fowt.figures.tails import plot_tails

    data = {"tails": store.open_store(tails)}
    if extremes:
        data["extremes"] = store.open_store(extremes)
    if bands:
        data["bands"] = store.open_store(bands)
    write_figure(lambda d, path: plot_tails(d["tails"], path, extremes=d.get("extremes"), bands=d.get("bands")),
                 data, output)
    log(f"tails figure -> {output}")
