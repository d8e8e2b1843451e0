"""The products registry (fowt.pipeline.products) is the one list of the results folder's products.

- the registry is consistent (unique names, references to products that exist) and its paths,
  patterns and :func:`identify` agree for every product;
- the rules spell no results path themselves: every one comes from the registry (``result()`` in
  common.smk);
- on the ci run, every output of every job is a registry product written by the rule the
  registry names, and every registry product is made; every catalog item is a registry item
  and every asset of it a registry product (or a file of a registry folder) of that item;
- docs/pipeline.md lists exactly the registry's products.
"""

from __future__ import annotations

import json
import re
from pathlib import Path

import pytest
from test_pipeline import REPO, base_run, snakemake

from fowt.pipeline import products

RULES = REPO / "workflow" / "rules"
#: A value for each kind of path field, to fill every template.
SAMPLE_FIELDS = {
    "simulation_hash": "0123456789abcdef",
    "ensemble_key": "fedcba9876543210",
    "sha256": "33c6c91eefbf09418eed0ef61ee5bbd975baed1e4d5f399259e457bfeb107c1a",
    "suffix": ".nc",
    "start": 250,
    "stop": 500,
    "event": "quiet_pitch_trial42_512.5-1000s",
    "family": "original",
}


@pytest.fixture(scope="session")
def base(tmp_path_factory) -> Path:
    return base_run(tmp_path_factory)


# ----------------------------------------------------------------------------------------------
# The registry itself
# ----------------------------------------------------------------------------------------------


def test_names_are_unique_and_references_name_products():
    names = [product.name for product in products.PRODUCTS]
    assert len(names) == len(set(names))
    for product in products.PRODUCTS:
        for reference in (product.figure, product.derived_from, product.provenance, product.item):
            assert reference is None or products.get(reference), (product.name, reference)
        assert product.scope in (products.STUDY, products.INPUT, products.BLOCK, products.EVENT, products.COMPARISON), product.name
        assert product.media_type, product.name
        assert (product.kind == products.FOLDER) == (product.files is not None), product.name
    assert all(products.get(item.figure).kind == products.PNG for item in products.items() if item.figure)
    assert [p.name for p in products.of_scope(products.STUDY) if p.fields] == ["simulation_spec", "ensemble_manifest"]
    with pytest.raises(KeyError, match="no product 'nothing'"):
        products.get("nothing")


@pytest.mark.parametrize("product", products.PRODUCTS, ids=lambda p: p.name)
def test_path_pattern_and_identify_agree(product):
    fields = {name: SAMPLE_FIELDS[name] for name in product.fields}
    relative = products.path(product.name, **fields)
    assert "{" not in relative
    if product.scope == products.COMPARISON:  # beside the studies' folders, not a product of one
        assert products.identify(relative) is None or products.identify(relative)[0].scope == products.STUDY
        return
    found, values = products.identify(relative)
    assert found is product
    assert products.path(product.name, **{k: int(v) if k in ("start", "stop") else v for k, v in values.items()}) == relative
    if product.fields:
        assert products.pattern(product.name) == re.sub(r"\{(\w+)(:[^}]*)?\}", r"{\1}", product.path)
        with pytest.raises(KeyError, match="needs"):
            products.path(product.name)
    assert products.location("http://host/results/", product.name, **fields) == f"http://host/results/{relative}"


@pytest.mark.parametrize(
    "relative",
    ["bands2.zarr", "figures/bands.svg", "events/x/other.nc", "figures/gev/surge_max.png", "results/bands.zarr",
     "blocks/abc/trials-a-b.zarr", "inputs/rotor-33c6.nc", "catalog/catalog.json"],
)
def test_identify_refuses_what_is_not_a_product(relative):
    assert products.identify(relative) is None


def test_the_dashboards_questions():
    """Which file holds a product, what it is and which rule writes it (the dashboard's problem messages)."""
    spectra = products.get("spectra")
    assert (spectra.path, spectra.kind, spectra.rule) == ("spectra.zarr", products.ZARR, "spectra")
    assert products.location("results", "events") == str(Path("results") / "events.csv")
    assert products.get("events").media_type == "text/csv"


# ----------------------------------------------------------------------------------------------
# The rules take every path from the registry
# ----------------------------------------------------------------------------------------------


#: A string that starts a path under results/ (a literal one, or one built on RESULTS).
RESULTS_PATH = re.compile(r"""f?["'](?:results/|\{RESULTS\})""")


def test_rules_spell_no_results_path_themselves():
    for smk in sorted(RULES.glob("*.smk")):
        found = RESULTS_PATH.findall(smk.read_text())
        # common.smk's result() is the one place: the registry's pattern under results/
        assert found == (['f"{RESULTS}'] if smk.name == "common.smk" else []), smk.name
    assert 'return f"{RESULTS}/{products.pattern(' in (RULES / "common.smk").read_text()
    assert not RESULTS_PATH.findall((REPO / "Snakefile").read_text())


def summary(workdir: Path) -> list[tuple[str, str]]:
    """(output file, rule) of every job of the DAG (``snakemake --summary``)."""
    text = snakemake(workdir, "--summary", "--cores", "1").stdout
    rows = [line.split("\t") for line in text.splitlines()[1:] if "\t" in line]
    return [(row[0], row[2]) for row in rows]


def test_every_rule_output_is_a_registry_product_of_that_rule(base):
    made: set[str] = set()
    for output, rule in summary(base):
        assert output.startswith("results/"), output
        found = products.identify(output.removeprefix("results/"))
        assert found is not None, f"{output} (rule {rule}) is not in fowt.pipeline.products"
        product, _ = found
        assert product.rule == rule, (output, rule, product.rule)
        made.add(product.name)
    # and every product of a study is made by the ci run (it flags events of the spectra and
    # re-run categories); the comparison's are made by several studies (tests/pipeline/test_studies.py)
    assert made == {product.name for product in products.PRODUCTS if product.scope != products.COMPARISON}


# ----------------------------------------------------------------------------------------------
# The catalog lists the registry's items and assets
# ----------------------------------------------------------------------------------------------


def _product_of_asset(relative: str) -> products.Product:
    """The registry product a catalog asset is: itself, or the folder product holding it."""
    found = products.identify(relative)
    if found is None:
        found = products.identify(relative.rsplit("/", 1)[0])
        assert found is not None and found[0].kind == products.FOLDER, f"asset {relative} is not in fowt.pipeline.products"
        assert Path(relative).match(found[0].files), relative
    return found[0]


def test_every_catalog_item_and_asset_comes_from_the_registry(base):
    results = (base / "results").resolve()
    catalog = json.loads((results / "catalog" / "catalog.json").read_text())
    listed = set()
    for link in catalog["links"]:
        if link["rel"] != "item":
            continue
        path = (results / "catalog" / link["href"]).resolve()
        item = json.loads(path.read_text())
        listed.add(item["id"])
        owner = products.get(item["id"])
        assert owner.is_item, item["id"]
        figure = products.get(owner.figure) if owner.figure else None
        for key, asset in item["assets"].items():
            relative = (path.parent / asset["href"]).resolve().relative_to(results).as_posix()
            product = _product_of_asset(relative)
            assert asset["type"] == product.media_type or product.name == "rotor_table", (key, relative)
            # the item itself, its figure, one of its assets, or a per-event file its store gathered
            gathered = product.scope == products.EVENT or (
                product.kind == products.FOLDER and product.item is None and product.rule == owner.rule
            )
            assert product in (owner, figure) or product.item == owner.name or gathered, (item["id"], key, relative)
    assert listed == {product.name for product in products.items()}


# ----------------------------------------------------------------------------------------------
# The documentation
# ----------------------------------------------------------------------------------------------


def test_docs_list_exactly_the_registry():
    text = (REPO / "docs" / "pipeline.md").read_text()
    header = "| product | path under `results/` | kind | rule | what it is |"
    assert header in text
    table = text.split(header, 1)[1].split("\n\n", 1)[0].strip().splitlines()[1:]
    expected = [
        f"| `{p.name}` | `{p.path}` | {p.kind} | `{p.rule}` | {p.description} |" for p in products.PRODUCTS
    ]
    assert table == expected
