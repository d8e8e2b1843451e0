"""Where each study of a run keeps its products and logs, and what ``rule all`` asks for.

A config without ``studies`` is one study: its products in ``results/``, its logs in ``logs/``.
A config with ``studies`` gives each study ``results/<name>/`` and ``logs/studies/<name>/`` (a complete
results folder each, as a one-study run would have made), and puts the manifest
(``results/studies.json``) and the comparison (``results/comparison/``) beside them. Paths inside
a study's folder come from the products registry (:mod:`fowt.pipeline.products`).
"""

from __future__ import annotations

from collections.abc import Mapping

from fowt.pipeline import products
from fowt.pipeline.study import StudyConfig

RESULTS = "results"
LOGS = "logs"


def study_folders(name: str) -> dict[str, str]:
    """``{"results": ..., "logs": ...}`` of study ``name`` (``""``: the config's own one study)."""
    if not name:
        return {"results": RESULTS, "logs": LOGS}
    return {"results": f"{RESULTS}/{name}", "logs": f"{LOGS}/studies/{name}"}


def study_result(name: str, study: StudyConfig, product: str, **fields: object) -> str:
    """Product ``product`` of study ``name`` (fields not given stay ``{wildcards}``)."""
    relative = products.pattern(product, simulation_hash=study.simulation_hash, ensemble_key=study.ensemble_key,
                                **fields)
    return f"{study_folders(name)['results']}/{relative}"


def made_products(study: StudyConfig) -> list[products.Product]:
    """The study-wide products this study makes: every one, but those of a stage it leaves off (``enabled_by``)."""
    return [product for product in products.of_scope(products.STUDY)
            if product.enabled_by is None or getattr(study.analysis, product.enabled_by).enabled]


def study_products(name: str, study: StudyConfig, config: StudyConfig) -> list[str]:
    """What ``rule all`` asks of one study: all the products it makes, unless the config's comparison
    asks only for what it reads (``comparison.study_products: false``)."""
    if name and not config.comparison.study_products:
        return []
    return [study_result(name, study, product.name) for product in made_products(study)]


def comparison_result(product: str) -> str:
    return f"{RESULTS}/{products.path(product)}"


def baseline(studies: Mapping[str, StudyConfig], config: StudyConfig) -> str:
    """The study the others are compared with: ``comparison.baseline``, or the first study."""
    return config.comparison.baseline or next(iter(studies))


def comparison_products(studies: Mapping[str, StudyConfig], config: StudyConfig) -> list[str]:
    """The products beside the studies of a multi-study run: the manifest, the catalog and, with
    two studies or more, the comparison (none for a one-study config)."""
    if not config.declared_studies():
        return []
    names = [p.name for p in products.of_scope(products.COMPARISON)]
    if len(studies) < 2:
        names = ["studies", "studies_catalog"]
    return [comparison_result(name) for name in names]


def catalog_inputs(studies: Mapping[str, StudyConfig], config: StudyConfig) -> list[str]:
    """What the multi-study catalog lists: each study's catalog (when made) and the comparison."""
    own = [comparison_result(name) for name in ("studies", "studies_catalog")]
    listed = [path for path in comparison_products(studies, config) if path not in own]
    if config.comparison.study_products:
        listed += [study_result(name, study, "catalog") for name, study in studies.items()]
    return listed


#: The products each group of findings reads from every study (fowt.analysis.compare).
COMPARISON_INPUTS: dict[str, tuple[str, ...]] = {
    "bands": ("ensemble", "bands"),
    "extremes": ("extremes",),
    "heave_pitch": ("ensemble",),
    "events": ("events", "event_criteria"),
    "attribution": ("verdicts", "attribution"),
    "loads": ("loads",),
}


def comparison_inputs(name: str, study: StudyConfig, config: StudyConfig) -> list[str]:
    """The products of study ``name`` that the comparison reads, for the groups it compares."""
    wanted = dict.fromkeys(product for group in config.comparison.findings for product in COMPARISON_INPUTS[group])
    return [study_result(name, study, product) for product in wanted]
