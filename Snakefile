# fowt: the reproducible pipeline. `snakemake -c2` runs the whole study (config/config.yaml);
# `snakemake -c2 --configfile config/quick.yaml` is a one-minute demo. See docs/pipeline.md.
#
# This file only loads and validates the config and instantiates the stages: one module per study
# (workflow/study.smk, which includes workflow/rules/*.smk), and for a config with several studies
# the comparison beside them (workflow/rules/comparison.smk, docs/studies.md). The rules shell out
# to `fowt <stage>` (src/fowt/pipeline/stages/); their paths come from the products registry
# (src/fowt/pipeline/products.py) and the studies' folders (src/fowt/pipeline/layout.py).

import sys
from pathlib import Path

from snakemake.utils import min_version

min_version("9.0")

try:
    import fowt.pipeline.config
except ImportError:  # a checkout without `pip install -e .`
    sys.path.insert(0, str(Path(workflow.basedir) / "src"))
    import fowt.pipeline.config
import yaml
from fowt.errors import FowtInputError

# The config file: config/config.yaml, the full study, is the default; --configfile variants and
# --config values are merged on top of it (later wins, mappings merge key by key, as Snakemake
# merges config files). Loaded here rather than with `configfile:` so that a bad config gives
# exactly one line of output.
DEFAULT_CONFIG = Path(workflow.basedir) / "config" / "config.yaml"  # = fowt.pipeline.config.default_config_path()
# Nested --config values reach Snakemake's config with every scalar a string (its YAML base
# loader): they are resolved as a config file's would be.
from fowt.pipeline.stages.check_config import command_line_values, load_yaml

for _key in workflow.config_settings.config:
    config[_key] = command_line_values(config[_key])
# (read strictly: a key given twice or an alias inside its own anchor is refused, naming the line)
try:
    config.update(fowt.pipeline.config.merge_config(load_yaml(DEFAULT_CONFIG), config))
except FowtInputError as exc:
    print(f"fowt: error: {' '.join(str(exc).split())}", file=sys.stderr)
    sys.exit(2)

# Validate every field (the study model fowt.pipeline.study: keys, types, ranges and the rules
# relating them; config.schema.yaml is generated from it), and every declared study's, before any
# job is planned: one line naming the field and what is allowed, exit status 2, nothing in
# results/ touched.
SCHEMA = fowt.pipeline.config.default_schema_path()
try:
    CONFIG, STUDIES = fowt.pipeline.config.study_configs(config, yaml.safe_load(SCHEMA.read_text(encoding="utf-8")))
except FowtInputError as exc:
    print(f"fowt: error: {' '.join(str(exc).split())}", file=sys.stderr)
    sys.exit(2)
for _name, _study in STUDIES.items():
    for warning in _study.warnings():
        print(f"fowt: warning: {f'studies.{_name}: ' if _name else ''}{warning}", file=sys.stderr)

# A study starts only in a results/ holding nothing but fowt's own files (its products, markers,
# temporaries, the report; each study's folder of several): anything else there is named, and the
# run refused, unless allow_foreign_results (checked once, by the process planning the jobs).
from fowt.pipeline.stages.check_config import check_results_folder

if workflow.is_main_process:
    try:
        check_results_folder(allow=CONFIG.allow_foreign_results)
    except FowtInputError as exc:
        print(f"fowt: error: {' '.join(str(exc).split())}", file=sys.stderr)
        sys.exit(2)

from fowt.pipeline import layout

# One module per study (workflow/study.smk): the config's own study alone in results/ (rules
# named as in the stage files), or each declared study in results/<name>/ (rules <name>_*).
for study_name, study in STUDIES.items():
    study_module = study_name or "study"
    study_rules = f"{study_name}_" if study_name else ""
    module:
        name: study_module
        snakefile: "workflow/study.smk"
        # the plain config too: the report's captions read snakemake.config
        config: {**config, "study": study, **layout.study_folders(study_name)}
    use rule * from study_module as study_rules*

if CONFIG.declared_studies():
    include: "workflow/rules/comparison.smk"


# `snakemake --report results/report.html` (after a run): one HTML file with every figure and
# table marked report(...) in the rules, captions in workflow/report/.
report: "workflow/report/workflow.rst"


rule all:
    input:
        [layout.study_products(name, study, CONFIG) for name, study in STUDIES.items()],
        layout.comparison_products(STUDIES, CONFIG),
    default_target: True
    localrule: True


# `snakemake ensembles`: every study simulated and assembled, no analysis (./dev cluster's first pass).
rule ensembles:
    input:
        [layout.study_result(name, study, "ensemble") for name, study in STUDIES.items()],
    localrule: True
