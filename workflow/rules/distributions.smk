# distributions: pooled-state and per-trial extreme PDFs (fowt.distributions). Re-runs when the
# ensemble or analysis.distributions (bins, stride) changes.


rule distributions:
    input:
        ensemble=ENSEMBLE_INPUT,
    output:
        store=directory(result("distributions")),
        figure=report(result("distributions_figure"), caption=f"{REPORT}/distributions.rst", category="Ensemble"),
    params:
        ensemble=ENSEMBLE,
        bins=STUDY.distributions.bins,
        stride=STUDY.distributions.stride,
    log:
        f"{LOGS}/distributions.log",
    benchmark:
        f"{BENCH}/distributions.tsv"
    resources:
        mem_mb=2000,
    conda:
        ENV
    shell:
        "fowt distributions --ensemble {params.ensemble} --bins {params.bins} --stride {params.stride}"
        " --output {output.store} --figure {output.figure} > {log} 2>&1"
