# reruns: for each flagged event of analysis.reruns.categories, the controlled re-runs (same wind
# with R new seas and still water; the same waves with R new winds and a constant wind; and the
# original, which must reproduce the stored trial) integrated in one batch, the shares of the
# anomaly each input reproduces with bootstrap intervals, and the label they imply: wind-dominant,
# wave-dominant or undetermined (fowt.analysis.attribution). One job per event (event_reruns), each
# one process (one numba start-up); `reruns` gathers them into results/reruns.zarr, the verdict
# table, the summary (how often and how strongly the paper's conclusion holds) and
# results/figures/reruns/.


rule event_reruns:
    input:
        ensemble=ENSEMBLE_INPUT,
        rotor=ancient(ROTOR_COPY),
        events=ancient(result("events")),
    output:
        families=[result("event_reruns", family=family) for family in FAMILIES],
        verdict=result("event_verdict"),
        figure=result("event_reruns_figure"),
    params:
        ensemble=ENSEMBLE,
        event=event_param,
        spec=json_param(STUDY.reruns_spec()),
        folder=lambda wildcards, output: os.path.dirname(output.families[0]),
    log:
        f"{LOGS}/event_reruns/{{event}}.log",
    benchmark:
        f"{BENCH}/event_reruns/{{event}}.tsv"
    threads: STUDY.threads
    conda:
        ENV
    shell:
        "fowt event-reruns --ensemble {params.ensemble} --rotor-table {input.rotor} --event-json {params.event:q}"
        " --spec-json {params.spec:q} --threads {threads} --output-dir {params.folder}"
        " --verdict {output.verdict} --figure {output.figure} > {log} 2>&1"


rule reruns:
    localrule: True
    input:
        events=result("events"),
        criteria=result("event_criteria"),
        verdicts=reruns_inputs,
        families=lambda wildcards: [
            result("event_reruns", event=event, family=family)
            for event in flagged_events(STUDY.reruns.categories)
            for family in FAMILIES
        ],
        figures=lambda wildcards: event_products("event_reruns_figure", STUDY.reruns.categories),
    output:
        store=directory(result("reruns")),
        verdicts=report(result("verdicts"), caption=f"{REPORT}/verdicts.rst", category="Re-runs"),
        summary=report(result("reruns_summary"), caption=f"{REPORT}/reruns_summary.rst", category="Re-runs"),
        figures=report(
            directory(result("reruns_figures")),
            patterns=["{event}.png"],
            caption=f"{REPORT}/reruns.rst",
            category="Re-runs",
            labels={"event": "{event}"},
        ),
    params:
        spec=json_param({**STUDY.reruns_spec(), "categories": list(STUDY.reruns.categories)}),
    log:
        f"{LOGS}/reruns.log",
    benchmark:
        f"{BENCH}/reruns.tsv"
    conda:
        ENV
    shell:
        "fowt reruns-store --events {input.events} --criteria {input.criteria} --spec-json {params.spec:q}"
        " --output {output.store} --verdict-table {output.verdicts}"
        " --summary {output.summary} --figures-dir {output.figures} {input.verdicts} > {log} 2>&1"
