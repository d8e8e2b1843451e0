# reductions: one job, one pass over the ensemble (fowt.analysis.ensemble_pass, every trial of one
# time chunk at a time), for four products:
# - bands: percentiles across the ensemble at every time (fowt.analysis.bands);
# - distributions: pooled-state and per-trial extreme PDFs (fowt.analysis.distributions);
# - extremes: per-trial maxima and minima of every variable, the co-occurrence table (every
#   channel at each extreme) and GEV fits with bootstrap intervals and "once in N trials" return
#   levels (fowt.analysis.extremes);
# - heave_pitch: pitch binned by heave and heave binned by pitch (mean and percentiles per bin,
#   Pearson r), and the PDFs of each at the other's extremes (fowt.analysis.heave_pitch).
# Re-runs when the ensemble or any of analysis.bands, .distributions, .extremes, .heave_pitch
# changes (all four: one read of the store costs less than four). `fowt bands`, `fowt
# distributions`, `fowt extremes` and `fowt heave-pitch` make each alone.


rule reductions:
    input:
        ensemble=ENSEMBLE_INPUT,
    output:
        bands=directory(result("bands")),
        bands_figure=report(result("bands_figure"), caption=f"{REPORT}/bands.rst", category="Ensemble"),
        distributions=directory(result("distributions")),
        distributions_figure=report(result("distributions_figure"), caption=f"{REPORT}/distributions.rst", category="Ensemble"),
        extremes=directory(result("extremes")),
        gev=report(result("gev_table"), caption=f"{REPORT}/gev_table.rst", category="Extremes"),
        cooccurrence=result("cooccurrence"),
        gev_figures=report(
            directory(result("gev_figures")),
            patterns=["{variable}_{kind}.png"],
            caption=f"{REPORT}/gev.rst",
            category="Extremes",
            subcategory="GEV fits",
            labels={"variable": "{variable}", "extreme": "{kind}"},
        ),
        heave_pitch=directory(result("heave_pitch")),
        pitch_heave=directory(result("pitch_heave")),
        heave_pitch_pdfs=directory(result("heave_pitch_pdfs")),
        heave_pitch_figure=report(result("heave_pitch_figure"), caption=f"{REPORT}/heave_pitch.rst", category="Extremes"),
    params:
        ensemble=ENSEMBLE,
        spec=json_param(
            {
                "bands": {"percentiles": list(STUDY.bands.percentiles)},
                "distributions": {"bins": STUDY.distributions.bins, "stride": STUDY.distributions.stride},
                "extremes": STUDY.extremes_spec(),
                "heave_pitch": STUDY.heave_pitch_spec(),
            }
        ),
    log:
        f"{LOGS}/reductions.log",
    benchmark:
        f"{BENCH}/reductions.tsv"
    resources:
        mem_mb=2000,
    conda:
        ENV
    shell:
        "fowt reductions --ensemble {params.ensemble} --spec-json {params.spec:q}"
        " --bands {output.bands} --bands-figure {output.bands_figure}"
        " --distributions {output.distributions} --distributions-figure {output.distributions_figure}"
        " --extremes {output.extremes} --gev {output.gev} --cooccurrence {output.cooccurrence}"
        " --gev-figures {output.gev_figures} --heave-pitch {output.heave_pitch} --pitch-heave {output.pitch_heave}"
        " --heave-pitch-pdfs {output.heave_pitch_pdfs} --heave-pitch-figure {output.heave_pitch_figure} > {log} 2>&1"
