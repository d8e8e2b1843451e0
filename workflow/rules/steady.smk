# steady: constant-wind, still-water validation runs (fowt.steady). Depends on the physics, the
# rotor table and analysis.steady (with the study's dt and output step), not on the environment,
# the seeds or the trial count.


rule steady:
    input:
        rotor=ancient(ROTOR_COPY),
    output:
        store=directory(result("steady")),
        figure=report(result("steady_figure"), caption=f"{REPORT}/steady.rst", category="Validation"),
    params:
        spec=json_param({**STUDY.steady_spec(), "rotor_table_label": STUDY.rotor.label, "rotor_table_license": STUDY.rotor.license}),
    log:
        f"{LOGS}/steady.log",
    benchmark:
        f"{BENCH}/steady.tsv"
    threads: STUDY.threads
    conda:
        ENV
    shell:
        "fowt steady --spec-json {params.spec:q} --rotor-table {input.rotor} --threads {threads}"
        " --output {output.store} --figure {output.figure} > {log} 2>&1"
