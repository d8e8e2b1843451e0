# catalog: a static STAC catalog (pystac) of every product with its provenance
# (results/catalog/catalog.json). Cheap; re-runs whenever any product or the study changes.


rule catalog:
    localrule: True
    input:
        CATALOGUED,
    output:
        directory(CATALOG),
    params:
        results=lambda wildcards, output: os.path.dirname(output[0]),
        study=json_param({**STUDY.study_spec(), "simulation_hash": SIM_HASH, "study_hash": STUDY.study_hash}),
    log:
        f"{LOGS}/catalog.log",
    benchmark:
        f"{BENCH}/catalog.tsv"
    conda:
        ENV
    shell:
        "fowt catalog --results {params.results} --study-json {params.study:q} --output {output}/catalog.json > {log} 2>&1"
