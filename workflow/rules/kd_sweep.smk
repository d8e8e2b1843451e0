# kd_sweep: the derivative-gain sweep (fowt.kd_sweep). Depends on the physics, the environment, the
# seed root, the rotor table and analysis.kd_sweep, not on the trial count or block size.


rule kd_sweep:
    input:
        rotor=ancient(ROTOR_COPY),
    output:
        store=directory(result("kd_sweep")),
        figure=report(result("kd_sweep_figure"), caption=f"{REPORT}/kd_sweep.rst", category="Validation"),
    params:
        spec=json_param({**STUDY.kd_sweep_spec(), "rotor_table_label": STUDY.rotor.label, "rotor_table_license": STUDY.rotor.license}),
    log:
        f"{LOGS}/kd_sweep.log",
    benchmark:
        f"{BENCH}/kd_sweep.tsv"
    threads: STUDY.threads
    conda:
        ENV
    shell:
        "fowt kd-sweep --spec-json {params.spec:q} --rotor-table {input.rotor} --threads {threads}"
        " --output {output.store} --figure {output.figure} > {log} 2>&1"
