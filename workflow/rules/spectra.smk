# spectra: for each flagged event of analysis.spectra.categories, the normalised |FFT| of the
# full-rate wind and waves (regenerated from the trial's seeds) in the event's window against a
# calm window of the same trial (fowt.spectra). One job per event (event_spectra); an event whose
# trial has no room for a calm window gets a product saying so. `spectra` gathers them into
# results/spectra.zarr (what the dashboard reads) and results/figures/spectra/.


rule event_spectra:
    input:
        ensemble=ENSEMBLE_INPUT,
        events=ancient(result("events")),
    output:
        spectra=result("event_spectra"),
        figure=result("event_spectra_figure"),
    params:
        ensemble=ENSEMBLE,
        event=event_param,
        spec=json_param(STUDY.spectra_spec()),
    log:
        f"{LOGS}/event_spectra/{{event}}.log",
    benchmark:
        f"{BENCH}/event_spectra/{{event}}.tsv"
    conda:
        ENV
    shell:
        "fowt event-spectra --ensemble {params.ensemble} --event-json {params.event:q} --spec-json {params.spec:q}"
        " --output {output.spectra} --figure {output.figure} > {log} 2>&1"


rule spectra:
    localrule: True
    input:
        events=result("events"),
        criteria=result("event_criteria"),
        spectra=spectra_inputs,
        figures=lambda wildcards: event_products("event_spectra_figure", STUDY.spectra.categories),
    output:
        store=directory(result("spectra")),
        figures=report(
            directory(result("spectra_figures")),
            patterns=["{event}.png"],
            caption=f"{REPORT}/spectra.rst",
            category="Spectra",
            labels={"event": "{event}"},
        ),
    params:
        spec=json_param({**STUDY.spectra_spec(), "categories": list(STUDY.spectra.categories)}),
    log:
        f"{LOGS}/spectra.log",
    benchmark:
        f"{BENCH}/spectra.tsv"
    conda:
        ENV
    shell:
        "fowt spectra-store --events {input.events} --criteria {input.criteria} --spec-json {params.spec:q}"
        " --output {output.store} --figures-dir {output.figures}"
        " {input.spectra} > {log} 2>&1"
