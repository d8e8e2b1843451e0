# tails: probabilities per trial down to analysis.tails.target_probability by subset simulation,
# for each score of analysis.tails.scores (fowt.analysis.tails, docs/tails.md). Only when
# analysis.tails.enabled. The settings file is written from the study's typed TailsStage
# (STUDY.tails_stage()): a change of analysis.tails, the physics, the environment, the time grid
# or the rotor table rewrites it and re-runs the tails; nothing else does. The figure overlays the
# ensemble's brute-force CCDF and GEV return levels, so it (alone) re-runs with the ensemble.

if STUDY.analysis.tails.enabled:

    rule tails_settings:
        localrule: True
        output:
            result("tails_settings"),
        params:
            settings=json_param(STUDY.tails_stage().plain()),
        log:
            f"{LOGS}/tails_settings.log",
        benchmark:
            f"{BENCH}/tails_settings.tsv"
        conda:
            ENV
        shell:
            "fowt write-json --json {params.settings:q} --output {output} > {log} 2>&1"

    rule tails:
        input:
            settings=result("tails_settings"),
            rotor=ancient(ROTOR_COPY),
        output:
            store=directory(result("tails")),
            table=result("tails_table"),
            attribution=result("tails_attribution"),
        log:
            f"{LOGS}/tails.log",
        benchmark:
            f"{BENCH}/tails.tsv"
        # every core Snakemake was given: the chains of all runs are one kernel batch per step (--report
        # and --unlock give none, and workflow.cores would then refuse to plan)
        threads: workflow.resource_settings.cores or 1
        resources:
            # one step of every run's chains in the kernel (≈ 1.2 MB per trial of the study's grid) and
            # each run's top samples (128 × 80,400 normals)
            mem_mb=lambda wildcards: 2000 + STUDY.analysis.tails.runs * 250,
        conda:
            ENV
        shell:
            "fowt tails --settings {input.settings} --rotor-table {input.rotor} --output {output.store}"
            " --table {output.table} --attribution {output.attribution} --threads {threads} --no-progress > {log} 2>&1"

    rule tails_figure:
        input:
            tails=result("tails"),
            extremes=result("extremes"),
            bands=result("bands"),
        output:
            report(result("tails_figure"), caption=f"{REPORT}/tails.rst", category="Tails"),
        log:
            f"{LOGS}/tails_figure.log",
        benchmark:
            f"{BENCH}/tails_figure.tsv"
        conda:
            ENV
        shell:
            "fowt tails-figure --tails {input.tails} --extremes {input.extremes} --bands {input.bands}"
            " --output {output} > {log} 2>&1"
