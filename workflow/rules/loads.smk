# loads: damage-equivalent loads per trial by rainflow counting (fatpack), their histogram, and
# GEV fits with "once in N trials" return levels (fowt.analysis.loads). Re-runs when the ensemble
# or analysis.loads changes.


rule loads:
    input:
        ensemble=ENSEMBLE_INPUT,
    output:
        store=directory(result("loads")),
        table=result("loads_table"),
    params:
        ensemble=ENSEMBLE,
        spec=json_param(STUDY.loads_spec()),
    log:
        f"{LOGS}/loads.log",
    benchmark:
        f"{BENCH}/loads.tsv"
    resources:
        mem_mb=2000,
    conda:
        ENV
    shell:
        "fowt loads --ensemble {params.ensemble} --spec-json {params.spec:q} --output {output.store}"
        " --table {output.table} > {log} 2>&1"
