"""The loads stage: damage-equivalent loads per trial, their distribution and return levels."""

from __future__ import annotations

from fowt.pipeline.stages.common import json_arg, log, open_ensemble, provenance, setting, with_cf, write_product


def loads(*, ensemble: str, spec_json: str, output: str, table: str) -> None:
    """Per-trial DELs of the load channels by rainflow counting (a store, with their histogram)
    and the GEV fits of the DELs with "once in N trials" return levels (a CSV table)."""
    from fowt import store
    from fowt.analysis.loads import summarize_loads

    spec = json_arg("--spec-json", spec_json)
    trials = open_ensemble(ensemble)
    result, fits = summarize_loads(
        trials,
        list(setting(spec, "channels")),
        wohler_exponent=float(setting(spec, "wohler_exponent")),
        reference_cycles=float(setting(spec, "reference_cycles")),
        bins=int(setting(spec, "bins")),
        n_boot=int(setting(spec, "n_boot")),
        return_periods=[float(p) for p in setting(spec, "return_periods")],
    )
    write_product(with_cf(result, {}, "loads"), output, provenance("loads", spec, trials))
    store.write_text_atomic(table, fits.to_csv(index=False))
    log(f"loads: DELs of {', '.join(spec['channels'])} (m = {spec['wohler_exponent']:g}) -> {output}")
