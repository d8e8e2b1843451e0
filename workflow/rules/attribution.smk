# attribution: the study's question for the whole turbine rather than a handful of events. A random
# sample of analysis.reruns.population_trials trials (fixed by the root seed) is re-run with each
# trial's own wind and new waves, and with its own waves and new wind; the shares of the variance
# of per-trial anomaly measures explained by wind, waves and their interaction, with intervals
# (fowt.analysis.attribution). Re-runs when the ensemble or analysis.reruns changes.


rule attribution:
    input:
        ensemble=ENSEMBLE_INPUT,
        rotor=ancient(ROTOR_COPY),
    output:
        store=directory(result("attribution")),
        table=report(result("attribution_table"), caption=f"{REPORT}/attribution.rst", category="Re-runs"),
        figure=report(result("attribution_figure"), caption=f"{REPORT}/attribution.rst", category="Re-runs"),
    params:
        ensemble=ENSEMBLE,
        spec=json_param(STUDY.population_spec()),
    log:
        f"{LOGS}/attribution.log",
    benchmark:
        f"{BENCH}/attribution.tsv"
    threads: STUDY.threads
    conda:
        ENV
    shell:
        "fowt attribution --ensemble {params.ensemble} --rotor-table {input.rotor} --spec-json {params.spec:q}"
        " --threads {threads} --output {output.store} --table {output.table} --figure {output.figure} > {log} 2>&1"
