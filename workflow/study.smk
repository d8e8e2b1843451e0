# One study: every stage from seeds to catalog, its products under config["results"] and its logs
# under config["logs"]. The Snakefile instantiates it as a module once per study (config["study"]:
# the validated fowt.pipeline.study.StudyConfig), so each study has its own rules, paths and hash.


include: "rules/common.smk"
include: "rules/seeds.smk"
include: "rules/simulate.smk"
include: "rules/ensemble.smk"
include: "rules/reductions.smk"
include: "rules/steady.smk"
include: "rules/kd_sweep.smk"
include: "rules/loads.smk"
include: "rules/events.smk"
include: "rules/spectra.smk"
include: "rules/reruns.smk"
include: "rules/attribution.smk"
include: "rules/tails.smk"
include: "rules/catalog.smk"
