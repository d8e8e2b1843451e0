# events: flagged events (fowt.events), a checkpoint. Its table (results/events.csv, one row per
# event, at most analysis.events.top_k per category) decides which per-event jobs exist: the
# spectra (spectra.smk) and the controlled re-runs (reruns.smk) of each event are jobs of their
# own, found by input functions reading the table once it is written.
#
# Rerun policy: an event's folder is named by its event_id (category, trial and window), and its
# jobs take the table as an `ancient` input and the event's row (what the id encodes, and the
# seeds) as a param. So a changed criterion re-runs the detection and the stores over all events,
# but an event it leaves as it was keeps its spectra and re-runs; a changed or new event gets new
# ones. Old event folders are never deleted (going back to earlier criteria reuses them). The
# input functions reading the table (event_rows, flagged_events, event_param, event_products,
# spectra_inputs, reruns_inputs) are in common.smk.


checkpoint events:
    input:
        ensemble=ENSEMBLE_INPUT,
    output:
        table=report(result("events"), caption=f"{REPORT}/events_table.rst", category="Events"),
        criteria=result("event_criteria"),
        levels=result("event_levels"),
    params:
        ensemble=ENSEMBLE,
        spec=json_param(STUDY.events_spec()),
    log:
        f"{LOGS}/events.log",
    benchmark:
        f"{BENCH}/events.tsv"
    resources:
        mem_mb=2000,
    conda:
        ENV
    shell:
        "fowt events --ensemble {params.ensemble} --spec-json {params.spec:q} --output {output.table}"
        " --criteria {output.criteria} --levels {output.levels} > {log} 2>&1"


# event_figures: one figure per flagged event, its trial's nine channels against the ensemble's
# bands and envelope (one job for all events: they are cheap).
rule event_figures:
    input:
        ensemble=ENSEMBLE_INPUT,
        bands=result("bands"),
        events=result("events"),
    output:
        report(
            directory(result("event_figures")),
            patterns=["{event}.png"],
            caption=f"{REPORT}/event.rst",
            category="Events",
            subcategory="Event trajectories",
            labels={"event": "{event}"},
        ),
    params:
        ensemble=ENSEMBLE,
    log:
        f"{LOGS}/event_figures.log",
    benchmark:
        f"{BENCH}/event_figures.tsv"
    conda:
        ENV
    shell:
        "fowt event-figures --ensemble {params.ensemble} --bands {input.bands} --events {input.events}"
        " --output-dir {output} > {log} 2>&1"
