# heave_pitch: are heave and pitch anomalies collocated? Pitch binned by heave and heave binned by
# pitch (mean and percentiles per bin, Pearson r), and the PDFs of each at the other's extremes
# (fowt.heave_pitch). Re-runs when the ensemble or analysis.heave_pitch changes.


rule heave_pitch:
    input:
        ensemble=ENSEMBLE_INPUT,
    output:
        store=directory(result("heave_pitch")),
        swapped=directory(result("pitch_heave")),
        pdfs=directory(result("heave_pitch_pdfs")),
        figure=report(result("heave_pitch_figure"), caption=f"{REPORT}/heave_pitch.rst", category="Extremes"),
    params:
        ensemble=ENSEMBLE,
        spec=json_param(STUDY.heave_pitch_spec()),
    log:
        f"{LOGS}/heave_pitch.log",
    benchmark:
        f"{BENCH}/heave_pitch.tsv"
    resources:
        mem_mb=2000,
    conda:
        ENV
    shell:
        "fowt heave-pitch --ensemble {params.ensemble} --spec-json {params.spec:q} --output {output.store}"
        " --swapped {output.swapped} --pdfs {output.pdfs} --figure {output.figure} > {log} 2>&1"
