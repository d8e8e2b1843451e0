# bands: percentiles across the ensemble at every time (fowt.bands). Re-runs when the ensemble or
# analysis.bands.percentiles changes.


rule bands:
    input:
        ensemble=ENSEMBLE_INPUT,
    output:
        store=directory(result("bands")),
        figure=report(result("bands_figure"), caption=f"{REPORT}/bands.rst", category="Ensemble"),
    params:
        ensemble=ENSEMBLE,
        percentiles=" ".join(f"{p:g}" for p in STUDY.bands.percentiles),
    log:
        f"{LOGS}/bands.log",
    benchmark:
        f"{BENCH}/bands.tsv"
    resources:
        mem_mb=2000,
    conda:
        ENV
    shell:
        "fowt bands --ensemble {params.ensemble} --percentiles {params.percentiles:q}"
        " --output {output.store} --figure {output.figure} > {log} 2>&1"
