# simulate: blocks of trials, each written atomically, chunk by chunk (fowt.store.block_writer).
#
# Rerun policy: a block job has no params and reads its settings from two `ancient` inputs whose
# paths are fixed by the simulation hash (simulation.json) and by the rotor table's content hash.
# So Snakemake's own triggers cannot re-simulate a block whose simulation is unchanged: renaming
# the rotor-table file re-copies it and rewrites simulation.json's label, but the blocks stay.
# A block re-runs only when its output is missing (new hash, new trial range, or an interrupted
# job: the block's path exists only once it is complete) or when this rule's command changes.

from fowt.pipeline.stages.simulation import integration_batch


rule rotor_table:
    localrule: True
    output:
        ROTOR_COPY,
    params:
        source=STUDY.rotor.name or str(STUDY.rotor.path),
        sha256=STUDY.rotor.sha256,
    log:
        f"{LOGS}/rotor_table.log",
    benchmark:
        f"{BENCH}/rotor_table.tsv"
    conda:
        ENV
    shell:
        "fowt rotor-table --source {params.source:q} --sha256 {params.sha256} --output {output} > {log} 2>&1"


rule simulation_spec:
    localrule: True
    output:
        SIM_SPEC,
    params:
        spec=json_param(
            {
                "simulation": STUDY.simulation_spec(),
                "simulation_hash": SIM_HASH,
                "rotor_table": STUDY.rotor.label,
                "rotor_table_license": STUDY.rotor.license,
                # what a diverged trial does (not hashed: a block is the same either way unless one diverged)
                "diverged_trials": STUDY.diverged_trials,
                # trials per Zarr chunk and per batch of a block job, as configured: a block takes at
                # most its own size (not hashed: values do not depend on it; not resolved against
                # block_size, so that a block_size change does not rewrite this file)
                "chunk_size": STUDY.chunk_size,
                "time_chunk": STUDY.time_chunk,
                # settings the rotor table overrules, as requested (beside the integrated ones in "simulation")
                **({"physics_requested": STUDY.physics_adjustments()} if STUDY.physics_adjustments() else {}),
            }
        ),
    log:
        f"{LOGS}/simulation_spec/{SIM_HASH}.log",
    benchmark:
        f"{BENCH}/simulation_spec/{SIM_HASH}.tsv"
    conda:
        ENV
    shell:
        "fowt write-json --json {params.spec:q} --output {output} > {log} 2>&1"


rule simulate_block:
    input:
        spec=ancient(SIM_SPEC),
        rotor=ancient(ROTOR_COPY),
    output:
        directory(result("block")),
    log:
        f"{LOGS}/simulate_block/{SIM_HASH}/trials-{{start}}-{{stop}}.log",
    benchmark:
        f"{BENCH}/simulate_block/{SIM_HASH}/trials-{{start}}-{{stop}}.tsv"
    threads: STUDY.threads
    resources:
        # one batch in the kernel at a time (its wind, raw and derived outputs in float64), and up to a
        # chunk and a batch of float32 outputs waiting to be written, twice while they are joined
        mem_mb=lambda wildcards: 500
        + (
            (batch := min(int(wildcards.stop) - int(wildcards.start), integration_batch(STUDY.trials_per_chunk)))
            * (STUDY.run.n_steps * 24 + STUDY.run.n_outputs * 12 * 8 * 3)
            + (STUDY.trials_per_chunk + batch) * STUDY.run.n_outputs * 12 * 4 * 2
        )
        // 1_000_000,
        runtime=lambda wildcards: 10 + (int(wildcards.stop) - int(wildcards.start)) * STUDY.run.n_steps // 20_000 // 60,
    conda:
        ENV
    shell:
        "fowt simulate-block --spec {input.spec} --rotor-table {input.rotor}"
        " --start {wildcards.start} --stop {wildcards.stop} --threads {threads}"
        " --output {output} > {log} 2>&1"
