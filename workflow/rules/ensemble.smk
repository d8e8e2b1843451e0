# ensemble: one store over all blocks (results/ensemble.zarr), chunked as the blocks are
# (chunk_size trials). Their full chunk files are hard-linked into it (no re-encoding, no extra
# disk); a short last chunk is re-encoded. Open it with fowt.open_ensemble("results") or xarray.open_zarr. Its manifest
# (results/ensemble-<key>.json) is what the analyses take as input (common.smk).


rule ensemble:
    input:
        blocks=BLOCKS,
        seeds=SEEDS,
    output:
        store=directory(ENSEMBLE),
        manifest=ENSEMBLE_MANIFEST,
    log:
        f"{LOGS}/ensemble.log",
    benchmark:
        f"{BENCH}/ensemble.tsv"
    conda:
        ENV
    shell:
        "fowt ensemble {input.blocks} --seeds {input.seeds} --output {output.store} --manifest {output.manifest}"
        " > {log} 2>&1"
