# extremes: per-trial maxima and minima of every variable, the co-occurrence table (every channel
# at each extreme) and GEV fits with bootstrap intervals and "once in N trials" return levels
# (fowt.extremes). Re-runs when the ensemble or analysis.extremes changes.


rule extremes:
    input:
        ensemble=ENSEMBLE_INPUT,
    output:
        store=directory(result("extremes")),
        gev=report(result("gev_table"), caption=f"{REPORT}/gev_table.rst", category="Extremes"),
        cooccurrence=result("cooccurrence"),
        figures=report(
            directory(result("gev_figures")),
            patterns=["{variable}_{kind}.png"],
            caption=f"{REPORT}/gev.rst",
            category="Extremes",
            subcategory="GEV fits",
            labels={"variable": "{variable}", "extreme": "{kind}"},
        ),
    params:
        ensemble=ENSEMBLE,
        spec=json_param(STUDY.extremes_spec()),
    log:
        f"{LOGS}/extremes.log",
    benchmark:
        f"{BENCH}/extremes.tsv"
    resources:
        mem_mb=2000,
    conda:
        ENV
    shell:
        "fowt extremes --ensemble {params.ensemble} --spec-json {params.spec:q} --output {output.store}"
        " --gev {output.gev} --cooccurrence {output.cooccurrence} --figures-dir {output.figures} > {log} 2>&1"
