# Several studies (config `studies`, docs/studies.md): the manifest results/studies.json, and the
# comparison of every study with the baseline in results/comparison/ (fowt.analysis.compare): each
# finding's values, the paired difference over the same trials with its interval, and whether it
# survives, changes or reverses. Included by the Snakefile, beside the studies' modules.

from fowt.pipeline import layout as _layout

# the rules' conda environment, as the studies' (common.smk; this file is outside their modules)
ENV = "../../envs/fowt.yaml"
BASELINE = _layout.baseline(STUDIES, CONFIG)
DECLARED = CONFIG.declared_studies()


rule studies:
    output:
        _layout.comparison_result("studies"),
    params:
        manifest=fowt.pipeline.config.canonical_json(
            {
                "baseline": BASELINE,
                "studies": [
                    {
                        "name": name,
                        "path": name,
                        "description": DECLARED[name].description,
                        "preset": study.physics.name,
                        "simulation_hash": study.simulation_hash,
                    }
                    for name, study in STUDIES.items()
                ],
            }
        ),
    log:
        "logs/studies.log",
    benchmark:
        "logs/benchmarks/studies.tsv"
    localrule: True
    conda:
        ENV
    shell:
        "fowt write-json --json {params.manifest:q} --output {output} > {log} 2>&1"


rule comparison:
    input:
        [_layout.comparison_inputs(name, study, CONFIG) for name, study in STUDIES.items()],
        manifest=_layout.comparison_result("studies"),
    output:
        table=report(_layout.comparison_result("comparison_table"), caption="../report/comparison.rst", category="Comparison"),
        summary=_layout.comparison_result("comparison_summary"),
        headlines=_layout.comparison_result("comparison_headlines"),
        figure=report(_layout.comparison_result("comparison_figure"), caption="../report/comparison.rst", category="Comparison"),
        bands=report(_layout.comparison_result("comparison_bands_figure"), caption="../report/comparison.rst", category="Comparison"),
    params:
        studies=" ".join(f"{name}={_layout.study_folders(name)['results']}" for name in STUDIES),
        spec=fowt.pipeline.config.canonical_json(
            {**CONFIG.comparison.model_dump(), "return_periods": list(CONFIG.extremes.return_periods),
             "stride": CONFIG.heave_pitch.stride,
             "descriptions": {name: DECLARED[name].description for name in STUDIES}}
        ),
    log:
        "logs/comparison.log",
    benchmark:
        "logs/benchmarks/comparison.tsv"
    resources:
        mem_mb=4000,
    conda:
        ENV
    shell:
        "fowt compare-studies --studies {params.studies} --baseline {BASELINE} --spec-json {params.spec:q}"
        " --table {output.table} --summary {output.summary} --headlines {output.headlines} --figure {output.figure} --bands-figure {output.bands}"
        " > {log} 2>&1"


rule studies_catalog:
    input:
        _layout.catalog_inputs(STUDIES, CONFIG),
        manifest=_layout.comparison_result("studies"),
    output:
        directory(_layout.comparison_result("studies_catalog")),
    log:
        "logs/studies_catalog.log",
    benchmark:
        "logs/benchmarks/studies_catalog.tsv"
    localrule: True
    conda:
        ENV
    shell:
        "fowt studies-catalog --results results --manifest {input.manifest} --output {output}/catalog.json > {log} 2>&1"
