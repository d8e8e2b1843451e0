# seeds: the per-trial seed table (trial, wind_seed, wave_seed) from one root SeedSequence.
# Trial i's seeds depend on (seed_root, i) alone; the table is stored with the results and its
# columns are stored again with every trial of the ensemble (and checked against each block).


rule seeds:
    localrule: True
    output:
        SEEDS,
    params:
        seed_root=STUDY.seed_root,
        n_trials=STUDY.n_trials,
    log:
        f"{LOGS}/seeds.log",
    benchmark:
        f"{BENCH}/seeds.tsv"
    conda:
        ENV
    shell:
        "fowt seeds --seed-root {params.seed_root} --n-trials {params.n_trials} --output {output} > {log} 2>&1"
