"""``fowt catalog``: the static STAC catalog of a results folder (:mod:`fowt.pipeline.catalog`)."""

from __future__ import annotations

from fowt.pipeline.stages.common import json_arg, log


def catalog(*, results: str, output: str, study_json: str | None = None) -> None:
    """Write the catalog of the folder ``results`` to ``output`` (``…/catalog.json``), with the
    resolved study ``study_json`` (JSON) at its root."""
    from fowt.pipeline.catalog import build_catalog

    study = json_arg("--study-json", study_json) if study_json else {}
    log(f"catalog -> {build_catalog(results, output, study=study)}")


def studies_catalog(*, results: str, manifest: str, output: str) -> None:
    """Write the catalog of a multi-study folder: each study's catalog as a child, the comparison as an item."""
    import json

    from fowt.pipeline.catalog import build_studies_catalog

    with open(manifest, encoding="utf-8") as handle:
        studies = json.load(handle)
    log(f"studies catalog -> {build_studies_catalog(results, output, studies)}")
