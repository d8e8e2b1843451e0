"""``fowt compare`` and ``fowt export-openfast`` follow ``fowt simulate``'s rule for the paths they are
given: an existing output is replaced only if fowt wrote it and ``--overwrite`` is given, anything
else never; each refusal is one line naming the flag, the path and what to do, before any work."""

from __future__ import annotations

import pytest

from fowt.cli import main

#: An OpenFAST output a user keeps (its own first lines), named as the export names trial 3's.
OPENFAST_OUT = "Predictions were generated on 01-Jan-2024 at 12:00:00 using OpenFAST (v3.5.0)\n\nTime\tPtfmSurge\n"


def one_error_line(err: str, command: str) -> str:
    lines = err.strip().splitlines()
    assert len(lines) == 1 and lines[0].startswith(f"fowt {command}: error: "), err
    return lines[0]


def compare(results_dir, *args: str) -> int:
    return main(["compare", str(results_dir), str(results_dir), "--n-boot", "2", "--stride", "50", *args])


def test_compare_never_replaces_a_table_it_did_not_write(results_dir, tmp_path, capsys):
    table = tmp_path / "mine.csv"
    table.write_text("site,wind\nA,12\n")
    for extra in ([], ["--overwrite"]):
        assert compare(results_dir, "--output", str(table), *extra) == 2
        line = one_error_line(capsys.readouterr().err, "compare")
        assert f"--output: {table}: a file fowt did not write" in line and "choose another name" in line
    assert table.read_text() == "site,wind\nA,12\n"
    assert sorted(p.name for p in tmp_path.iterdir()) == ["mine.csv"]


def test_compare_replaces_its_own_table_only_with_overwrite(results_dir, tmp_path, capsys):
    table = tmp_path / "comparison.csv"
    assert compare(results_dir, "--output", str(table)) == 0
    first = table.read_text()
    assert first.startswith("channel,units,statistic,")
    capsys.readouterr()
    assert compare(results_dir, "--output", str(table)) == 2
    line = one_error_line(capsys.readouterr().err, "compare")
    assert f"--output: {table}: exists" in line and "--overwrite" in line
    assert compare(results_dir, "--output", str(table), "--overwrite") == 0
    assert table.read_text() == first and sorted(p.name for p in tmp_path.iterdir()) == ["comparison.csv"]


def test_compare_never_replaces_a_figure_it_did_not_write_and_checks_before_any_work(results_dir, tmp_path, capsys):
    figure = tmp_path / "photo.png"
    figure.write_bytes(b"\x89PNG\r\n\x1a\n a holiday photo")
    table = tmp_path / "comparison.csv"
    assert compare(results_dir, "--output", str(table), "--figure", str(figure), "--overwrite") == 2
    line = one_error_line(capsys.readouterr().err, "compare")
    assert f"--figure: {figure}: a file fowt did not write" in line
    assert figure.read_bytes() == b"\x89PNG\r\n\x1a\n a holiday photo" and not table.exists()


def export(results_dir, output, *args: str) -> int:
    return main(["export-openfast", str(results_dir), "--trials", "3", "17", "--output", str(output), *args])


def test_export_never_replaces_an_openfast_output_it_did_not_write(results_dir, tmp_path, capsys):
    mine = tmp_path / "trial0000003.out"
    mine.write_text(OPENFAST_OUT)
    (tmp_path / "notes.txt").write_text("keep")
    for extra in ([], ["--overwrite"]):
        assert export(results_dir, tmp_path, *extra) == 2
        line = one_error_line(capsys.readouterr().err, "export-openfast")
        assert f"--output: {mine}: a file fowt did not write" in line
    assert mine.read_text() == OPENFAST_OUT and (tmp_path / "notes.txt").read_text() == "keep"
    assert sorted(p.name for p in tmp_path.iterdir()) == ["notes.txt", "trial0000003.out"]  # nothing written


def test_export_replaces_its_own_files_only_with_overwrite_and_leaves_the_rest(results_dir, tmp_path, capsys):
    (tmp_path / "notes.txt").write_text("keep")
    assert export(results_dir, tmp_path) == 0
    written = (tmp_path / "trial0000017.out").read_text()
    assert written.startswith("fowt ")
    capsys.readouterr()
    assert export(results_dir, tmp_path) == 2
    line = one_error_line(capsys.readouterr().err, "export-openfast")
    assert f"--output: {tmp_path / 'trial0000003.out'}: exists" in line and "--overwrite" in line
    assert export(results_dir, tmp_path, "--overwrite") == 0
    assert (tmp_path / "trial0000017.out").read_text() == written and (tmp_path / "notes.txt").read_text() == "keep"
    assert sorted(p.name for p in tmp_path.iterdir()) == ["notes.txt", "trial0000003.out", "trial0000017.out"]


def test_export_into_a_file_is_one_line(results_dir, tmp_path, capsys):
    target = tmp_path / "exports"
    target.write_text("a file, not a folder")
    assert export(results_dir, target) == 2
    line = one_error_line(capsys.readouterr().err, "export-openfast")
    assert "--output: " in line and f"{target} is a file, not a folder" in line
    assert target.read_text() == "a file, not a folder"


@pytest.mark.parametrize("command", ["compare", "export-openfast"])
def test_the_help_names_overwrite(command, capsys):
    with pytest.raises(SystemExit):
        main([command, "--help"])
    assert "--overwrite" in capsys.readouterr().out
