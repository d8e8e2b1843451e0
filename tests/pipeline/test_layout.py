"""Where studies keep their products: no study name can collide with a one-study results folder."""

from fowt.pipeline import layout, products
from fowt.pipeline.study import RESERVED_STUDY_NAMES


def test_reserved_names_cover_every_folder_of_a_results_folder():
    folders = {product.path.split("/")[0] for product in products.PRODUCTS if "/" in product.path}
    assert folders <= set(RESERVED_STUDY_NAMES)


def test_study_folders():
    assert layout.study_folders("") == {"results": "results", "logs": "logs"}
    assert layout.study_folders("paper") == {"results": "results/paper", "logs": "logs/studies/paper"}
