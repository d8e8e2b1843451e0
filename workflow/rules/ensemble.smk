# ensemble: one store over all blocks (results/ensemble.zarr), one chunk per block. Full blocks'
# chunk files are hard-linked into it (no re-encoding, no extra disk); a short last block is
# re-encoded. Open it with fowt.open_ensemble("results") or xarray.open_zarr.


rule ensemble:
    input:
        blocks=BLOCKS,
        seeds=SEEDS,
    output:
        directory(ENSEMBLE),
    log:
        f"{LOGS}/ensemble.log",
    benchmark:
        f"{BENCH}/ensemble.tsv"
    conda:
        ENV
    shell:
        "fowt ensemble {input.blocks} --seeds {input.seeds} --output {output} > {log} 2>&1"
