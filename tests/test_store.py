"""fowt.store: atomic Zarr v3 block writes, the ensemble over blocks, opening results."""

from __future__ import annotations

import json
import os
import subprocess
import sys

import numpy as np
import pytest
import xarray as xr
import zarr

from fowt import store
from fowt.errors import FowtInputError
from fowt.inputs.seeds import seed_table
from fowt.variables import VARIABLES

N_TIME = 11


def fake_block(start: int, stop: int, root: int = 3, n_time: int = N_TIME) -> xr.Dataset:
    """A block shaped like fowt.simulate.simulate_trials' output (values from the trial ids)."""
    trials = np.arange(start, stop, dtype=np.int64)
    table = seed_table(root, trials)
    time = np.arange(n_time) * 0.5
    data = {}
    for j, (name, (units, long_name)) in enumerate(VARIABLES.items()):
        values = np.sin(trials[:, None] * 0.37 + time[None, :] * (j + 1)) * (j + 1) + 1e-9 * trials[:, None]
        data[name] = (("trial", "time"), values, {"units": units, "long_name": long_name})
    ds = xr.Dataset(
        data,
        coords={
            "trial": ("trial", trials, {"long_name": "trial number"}),
            "time": ("time", time, {"units": "s", "long_name": "time since the end of the spin-up"}),
        },
        attrs={"fowt_version": "0.1.0", "physics_preset": "paper", "seed_root": root, "rotor_table": "bundled"},
    )
    ds["wind_seed"] = ("trial", table["wind_seed"], {"long_name": "seed of the trial's wind stream"})
    ds["wave_seed"] = ("trial", table["wave_seed"], {"long_name": "seed of the trial's wave stream"})
    return ds


def write_blocks(results, ranges, simhash="h" * 16, chunk_trials=None, chunk_times=None, **kwargs):
    paths = []
    for start, stop in ranges:
        path = store.block_path(results, simhash, start, stop)
        store.write_block(fake_block(start, stop, **kwargs), path, attrs={"config_hash": simhash},
                          chunk_trials=chunk_trials, chunk_times=chunk_times)
        paths.append(path)
    return paths


# ----------------------------------------------------------------------------------------------
# Blocks
# ----------------------------------------------------------------------------------------------


def test_block_paths_name_the_trial_range(tmp_path):
    path = store.block_path(tmp_path, "abc", 250, 500)
    assert path == tmp_path / "blocks" / "abc" / "trials-0000250-0000500.zarr"
    assert store.block_path(tmp_path, "abc", 4, 5) != store.block_path(tmp_path, "abc", 4, 6)


def test_block_is_zarr3_float32_one_chunk_consolidated_with_cf_attrs(tmp_path):
    (path,) = write_blocks(tmp_path, [(0, 3)])
    root = json.loads((path / "zarr.json").read_text())
    assert root["zarr_format"] == 3
    assert "consolidated_metadata" in root
    ds = xr.open_zarr(path)
    for name in VARIABLES:
        assert ds[name].dtype == np.float32
        assert ds[name].encoding["chunks"] == (3, N_TIME)
        assert ds[name].attrs["units"] and ds[name].attrs["long_name"]
    for name, var in ds.variables.items():
        assert "long_name" in var.attrs and "units" in var.attrs, name
    assert {"wind_seed", "wave_seed"} <= set(ds.coords)
    assert ds.attrs["config_hash"] == "h" * 16
    expected = fake_block(0, 3)
    np.testing.assert_array_equal(ds.surge.values, expected.surge.values.astype(np.float32))


def test_write_leaves_no_temporary_and_replaces_an_old_store(tmp_path):
    (path,) = write_blocks(tmp_path, [(0, 2)])
    assert sorted(p.name for p in path.parent.iterdir()) == [path.name]
    store.write_block(fake_block(0, 2, root=9), path, attrs={"config_hash": "x"})
    assert xr.open_zarr(path).attrs["seed_root"] == 9
    assert sorted(p.name for p in path.parent.iterdir()) == [path.name]


def test_interrupted_write_leaves_no_store(tmp_path, monkeypatch):
    path = store.block_path(tmp_path, "h", 0, 2)
    real = xr.Dataset.to_zarr

    def crash(self, target, *args, **kwargs):
        real(self.isel(trial=slice(0, 1)), target, *args, **kwargs)  # some files are on disk ...
        raise KeyboardInterrupt("killed")  # ... when the writer dies

    monkeypatch.setattr(xr.Dataset, "to_zarr", crash)
    with pytest.raises(KeyboardInterrupt):
        store.write_block(fake_block(0, 2), path)
    assert not path.exists()
    assert list(path.parent.iterdir()) == []


def test_stale_temporaries_of_dead_writers_are_removed(tmp_path):
    path = store.block_path(tmp_path, "h", 0, 2)
    path.parent.mkdir(parents=True)
    dead = subprocess.Popen([sys.executable, "-c", "pass"])
    dead.wait()
    stale = path.with_name(f"{path.name}.tmp-{dead.pid}")
    (stale / "surge").mkdir(parents=True)
    (stale / "zarr.json").write_text("{}")
    alive = path.with_name(f"{path.name}.tmp-{os.getppid()}")
    alive.mkdir()
    store.write_block(fake_block(0, 2), path)
    assert not stale.exists()
    assert alive.exists()  # another live process's write is left alone


def test_block_without_cf_attributes_is_refused(tmp_path):
    ds = fake_block(0, 2)
    del ds.surge.attrs["long_name"]
    with pytest.raises(FowtInputError, match="surge.*long_name"):
        store.write_block(ds, tmp_path / "b.zarr")


# ----------------------------------------------------------------------------------------------
# The ensemble
# ----------------------------------------------------------------------------------------------


def test_ensemble_links_full_blocks_and_reencodes_the_short_last_one(tmp_path):
    paths = write_blocks(tmp_path, [(0, 2), (2, 4), (4, 5)])
    out = store.build_ensemble(paths[::-1], tmp_path / "ensemble.zarr", seeds=seed_table(3, range(5)))
    ens = store.open_ensemble(tmp_path)
    assert ens.sizes == {"trial": 5, "time": N_TIME}
    np.testing.assert_array_equal(ens.trial.values, np.arange(5))
    expected = xr.concat([fake_block(0, 2), fake_block(2, 4), fake_block(4, 5)], dim="trial")
    for name in VARIABLES:
        np.testing.assert_array_equal(ens[name].values, expected[name].values.astype(np.float32))
        assert ens[name].encoding["chunks"] == (2, N_TIME)
        assert ens[name].attrs == {k: v for k, v in xr.open_zarr(paths[0])[name].attrs.items()}
    np.testing.assert_array_equal(ens.wind_seed.values, seed_table(3, range(5))["wind_seed"])
    # full blocks' chunk files are the ensemble's chunks (same inode)
    block_chunk = paths[1] / "surge" / "c" / "0" / "0"
    assert os.path.samefile(block_chunk, out / "surge" / "c" / "1" / "0")
    assert not os.path.samefile(paths[2] / "surge" / "c" / "0" / "0", out / "surge" / "c" / "2" / "0")
    assert ens.attrs["n_trials"] == 5 and ens.attrs["block_size"] == 2
    assert ens.attrs["blocks"] == [p.name for p in paths]
    assert "consolidated_metadata" in json.loads((out / "zarr.json").read_text())
    # plain xarray and plain zarr read it too
    plain = xr.open_zarr(out)
    np.testing.assert_array_equal(plain.pitch.values, ens.pitch.values)
    assert zarr.open_group(out, mode="r")["surge"].shape == (5, N_TIME)


def test_blocks_of_several_chunks_are_linked_chunk_by_chunk(tmp_path):
    # blocks of 6 trials in chunks of 2; the short last block ends in a short chunk
    paths = write_blocks(tmp_path, [(0, 6), (6, 12), (12, 15)], chunk_trials=2)
    assert xr.open_zarr(paths[0])["surge"].encoding["chunks"] == (2, N_TIME)
    out = store.build_ensemble(paths, tmp_path / "ensemble.zarr", seeds=seed_table(3, range(15)))
    ens = store.open_ensemble(tmp_path)
    expected = xr.concat([fake_block(0, 6), fake_block(6, 12), fake_block(12, 15)], dim="trial")
    for name in VARIABLES:
        np.testing.assert_array_equal(ens[name].values, expected[name].values.astype(np.float32))
        assert ens[name].encoding["chunks"] == (2, N_TIME)
    # block 1's chunk 2 (trials 10, 11) is the ensemble's chunk 5; block 2's chunk 0 its chunk 6
    assert os.path.samefile(paths[1] / "surge" / "c" / "2" / "0", out / "surge" / "c" / "5" / "0")
    assert os.path.samefile(paths[2] / "surge" / "c" / "0" / "0", out / "surge" / "c" / "6" / "0")
    assert not os.path.samefile(paths[2] / "surge" / "c" / "1" / "0", out / "surge" / "c" / "7" / "0")
    assert ens.attrs["block_size"] == 6 and ens.attrs["chunk_size"] == 2
    assert store.verify_store(out) == []


def test_a_block_with_other_chunks_is_re_encoded(tmp_path):
    first = write_blocks(tmp_path, [(0, 4)], chunk_trials=2)
    second = write_blocks(tmp_path, [(4, 8)])  # one chunk of 4
    out = store.build_ensemble(first + second, tmp_path / "ensemble.zarr")
    ens = store.open_ensemble(tmp_path)
    expected = xr.concat([fake_block(0, 4), fake_block(4, 8)], dim="trial")
    np.testing.assert_array_equal(ens["pitch"].values, expected["pitch"].values.astype(np.float32))
    assert not os.path.samefile(second[0] / "pitch" / "c" / "0" / "0", out / "pitch" / "c" / "2" / "0")


@pytest.mark.parametrize("batches", [[(0, 5)], [(0, 2), (2, 5)], [(0, 3), (3, 4), (4, 5)]])
def test_batches_written_chunk_by_chunk_are_one_block_with_their_diverged_trials(tmp_path, batches):
    path = tmp_path / "b.zarr"
    with store.block_writer(path, {"config_hash": "h" * 16}, chunk_trials=2) as append:
        for number, (start, stop) in enumerate(batches):
            part = fake_block(start, stop)
            if number == len(batches) - 1:
                part.attrs["diverged_trials"] = [{"trial": stop - 1, "reason": "r"}]
            append(part)
            assert not path.exists()
    block = xr.open_zarr(path)
    assert block["surge"].dtype == np.float32 and block["wind_seed"].dtype == np.uint64
    assert block["surge"].encoding["chunks"] == (2, N_TIME)
    np.testing.assert_array_equal(block["surge"].values, fake_block(0, 5)["surge"].values.astype(np.float32))
    np.testing.assert_array_equal(block["wave_seed"].values, fake_block(0, 5)["wave_seed"].values)
    assert block.attrs["diverged_trials"] == [{"trial": 4, "reason": "r"}]
    assert block.attrs["config_hash"] == "h" * 16 and store.verify_store(path) == []
    assert store.build_ensemble([path], tmp_path / "ensemble.zarr").exists()


def test_a_failed_block_writer_leaves_nothing_under_the_block_name(tmp_path):
    path = tmp_path / "b.zarr"
    with pytest.raises(RuntimeError), store.block_writer(path, chunk_trials=2) as append:
        append(fake_block(0, 4))
        raise RuntimeError("killed")
    assert list(tmp_path.iterdir()) == []


def test_ensemble_removes_leftovers_of_killed_block_writers(tmp_path):
    paths = write_blocks(tmp_path, [(0, 2)])
    dead = subprocess.Popen([sys.executable, "-c", "pass"])
    dead.wait()
    stale = paths[0].with_name(f"{paths[0].name}.tmp-{dead.pid}")
    stale.mkdir()
    store.build_ensemble(paths, tmp_path / "ensemble.zarr")
    assert not stale.exists()


def test_ensemble_refuses_mismatched_blocks(tmp_path):
    a = write_blocks(tmp_path / "a", [(0, 2)])
    b = write_blocks(tmp_path / "b", [(2, 4)], simhash="g" * 16)
    with pytest.raises(FowtInputError, match="config_hash"):
        store.build_ensemble(a + b, tmp_path / "e1.zarr")
    short_first = write_blocks(tmp_path / "c", [(0, 1), (1, 3)])
    with pytest.raises(FowtInputError, match="every block but the last"):
        store.build_ensemble(short_first, tmp_path / "e2.zarr")
    overlap = write_blocks(tmp_path / "d", [(0, 2), (1, 3)])
    with pytest.raises(FowtInputError, match="overlap"):
        store.build_ensemble(overlap, tmp_path / "e3.zarr")
    other_time = [store.block_path(tmp_path / "e", "h" * 16, 2, 4)]
    store.write_block(fake_block(2, 4, n_time=N_TIME + 1), other_time[0], attrs={"config_hash": "h" * 16})
    with pytest.raises(FowtInputError, match="time axis"):
        store.build_ensemble(a + other_time, tmp_path / "e4.zarr")
    with pytest.raises(FowtInputError, match="seeds table"):
        store.build_ensemble(a, tmp_path / "e5.zarr", seeds=seed_table(4, range(2)))
    assert not any(p.name.startswith("e") and p.suffix == ".zarr" for p in tmp_path.iterdir())


# ----------------------------------------------------------------------------------------------
# Opening results
# ----------------------------------------------------------------------------------------------


def test_open_ensemble_accepts_folder_store_and_pathlike(tmp_path):
    paths = write_blocks(tmp_path, [(0, 2)])
    store.build_ensemble(paths, tmp_path / "ensemble.zarr")
    for where in (tmp_path, str(tmp_path), tmp_path / "ensemble.zarr", f"{tmp_path}/ensemble.zarr/"):
        assert store.open_ensemble(where).sizes["trial"] == 2
    assert store.product_location("http://h:1/results/", "ensemble.zarr") == "http://h:1/results/ensemble.zarr"
    with pytest.raises(FowtInputError, match="does not exist"):
        store.open_ensemble(tmp_path / "nothing")


def test_write_dataset_products(tmp_path):
    ds = xr.Dataset(
        {"surge": (("percentile", "time"), np.ones((2, 3)), {"units": "m", "long_name": "surge"})},
        coords={"percentile": [5.0, 95.0], "time": ("time", [0.0, 0.5, 1.0], {"units": "s", "long_name": "time"})},
        attrs={"percentiles": [5.0, 95.0]},
    )
    store.write_dataset(ds, tmp_path / "bands.zarr", attrs={"product": "bands", "settings": {"a": 1}})
    back = store.open_product(tmp_path, "bands")
    assert back.attrs["product"] == "bands" and json.loads(back.attrs["settings"]) == {"a": 1}
    assert back.surge.dtype == np.float64
    xr.testing.assert_identical(back.surge.load().drop_attrs(), ds.surge.drop_attrs())


# ----------------------------------------------------------------------------------------------
# The one atomic writer (.zarr and .nc) and the per-event netCDF files
# ----------------------------------------------------------------------------------------------


def small_dataset() -> xr.Dataset:
    return xr.Dataset(
        {"surge": (("time",), np.arange(4.0), {"units": "m", "long_name": "surge"})},
        coords={"time": ("time", np.arange(4) * 0.5, {"units": "s", "long_name": "time"})},
        attrs={"note": "x"},
    )


@pytest.mark.parametrize("name", ["out.zarr", "out.nc"])
def test_write_atomically_writes_zarr3_or_netcdf4_and_replaces_the_old_output(tmp_path, name):
    path = tmp_path / name
    store.write_atomically(small_dataset(), path)
    store.write_atomically(small_dataset().assign(surge=lambda ds: ds.surge * 2), path)
    back = xr.open_zarr(path) if name.endswith(".zarr") else xr.open_dataset(path)
    np.testing.assert_array_equal(back.surge.values, np.arange(4.0) * 2)
    if name.endswith(".zarr"):
        root = json.loads((path / "zarr.json").read_text())
        assert root["zarr_format"] == 3 and "consolidated_metadata" in root
    else:
        assert path.read_bytes()[:8] == b"\x89HDF\r\n\x1a\n"  # netCDF-4 is HDF5
    assert sorted(p.name for p in tmp_path.iterdir()) == [name]


@pytest.mark.parametrize("name, method", [("out.zarr", "to_zarr"), ("out.nc", "to_netcdf")])
def test_a_crash_while_writing_leaves_nothing_under_the_final_name(tmp_path, monkeypatch, name, method):
    real = getattr(xr.Dataset, method)

    def crash(self, target, *args, **kwargs):
        real(self, target, *args, **kwargs)  # the whole output is on disk ...
        raise KeyboardInterrupt("killed")  # ... but the writer dies before the rename

    monkeypatch.setattr(xr.Dataset, method, crash)
    with pytest.raises(KeyboardInterrupt):
        store.write_atomically(small_dataset(), tmp_path / name)
    assert list(tmp_path.iterdir()) == []


def test_write_atomically_refuses_other_suffixes(tmp_path):
    with pytest.raises(FowtInputError, match=r"\.zarr.*\.nc"):
        store.write_atomically(small_dataset(), tmp_path / "out.csv")
    assert list(tmp_path.iterdir()) == []


def test_write_netcdf_makes_attributes_netcdf_safe_and_compresses(tmp_path):
    path = store.write_netcdf(small_dataset(), tmp_path / "event.nc",
                              attrs={"ok": True, "none": None, "settings": {"a": 1}, "names": ["a", "b"], "numbers": [1, 2]})
    back = xr.open_dataset(path)
    assert back.attrs["ok"] == 1 and back.attrs["none"] == "" and back.attrs["note"] == "x"
    assert json.loads(back.attrs["settings"]) == {"a": 1} and json.loads(back.attrs["names"]) == ["a", "b"]
    np.testing.assert_array_equal(back.attrs["numbers"], [1, 2])
    assert back.surge.encoding["zlib"] and back.surge.encoding["complevel"] == 4


def test_join_location_inside_a_folder_or_url(tmp_path):
    assert store.join_location(tmp_path, "events/x/verdict.json") == str(tmp_path / "events" / "x" / "verdict.json")
    assert store.join_location("http://h:1/results/", "bands.zarr") == "http://h:1/results/bands.zarr"


# -- opening refuses what it does not understand ---------------------------------------------------


def _not_ensembles(tmp_path):
    other = tmp_path / "other.zarr"
    xr.Dataset({"a": ("x", np.arange(3.0))}).to_zarr(other, zarr_format=3, consolidated=True)
    bare = tmp_path / "bare.zarr"
    xr.Dataset({"a": ("x", np.arange(3.0))}).to_zarr(bare, zarr_format=3, consolidated=False)
    v2 = tmp_path / "v2.zarr"
    xr.Dataset({"a": ("x", np.arange(3.0))}).to_zarr(v2, zarr_format=2, consolidated=True)
    plain = tmp_path / "folder"
    plain.mkdir()
    return {
        other: "is not a fowt ensemble",
        bare: "has no consolidated metadata",
        v2: "is not a Zarr v3 store",
        plain / "ensemble.zarr": "does not exist",
        "http://127.0.0.1:9/results": "cannot open http://127.0.0.1:9/results/ensemble.zarr",
    }


def test_open_ensemble_names_the_location_and_what_was_expected(tmp_path):
    for location, reason in _not_ensembles(tmp_path).items():
        with pytest.raises(FowtInputError) as info:
            store.open_ensemble(location)
        message = str(info.value)
        assert reason in message and str(location) in message and "\n" not in message, message


# -- checksums: every store verified --------------------------------------------------------------


def _flip_a_byte(path):
    data = bytearray(path.read_bytes())
    data[len(data) // 2] ^= 0xFF
    path.write_bytes(bytes(data))


def test_a_corrupted_chunk_of_a_block_of_several_chunks_names_its_block(tmp_path):
    paths = write_blocks(tmp_path, [(0, 4), (4, 8)], chunk_trials=2, chunk_times=3)
    ensemble = store.build_ensemble(paths, tmp_path / "ensemble.zarr")
    linked = sorted(p.relative_to(ensemble) for p in (ensemble / "surge" / "c").rglob("*") if p.is_file())
    assert len(linked) == 4 * -(-xr.open_zarr(paths[0]).sizes["time"] // 3)  # every chunk of every block, hard-linked
    assert all(os.path.samefile(ensemble / p, paths[int(p.parts[2]) // 2] / "surge" / "c" / str(int(p.parts[2]) % 2) / p.parts[3])
               for p in linked)
    _flip_a_byte(paths[1] / "surge" / "c" / "1" / "0")  # the ensemble's trial chunk 3
    with pytest.raises(FowtInputError, match=r"surge/c/3/0 is corrupted.*simulation block trials-0000004-0000008\.zarr"):
        store.open_ensemble(tmp_path)


def _results_with_ensemble(tmp_path):
    paths = write_blocks(tmp_path, [(0, 2), (2, 4), (4, 5)])
    store.build_ensemble(paths, tmp_path / "ensemble.zarr", seeds=seed_table(3, range(5)))
    store.write_dataset(xr.Dataset({"m": ("x", np.arange(3.0), {"units": "1", "long_name": "m"})}), tmp_path / "bands.zarr")
    return paths


def run_verify(results):
    return subprocess.run([sys.executable, "-m", "fowt.cli", "verify", str(results)], capture_output=True, text=True, timeout=120)


def test_every_store_records_checksums_and_verify_finds_it_intact(tmp_path):
    paths = _results_with_ensemble(tmp_path)
    for path in [*paths, tmp_path / "ensemble.zarr", tmp_path / "bands.zarr"]:
        assert store.has_checksums(path) and store.verify_store(path) == []
    done = run_verify(tmp_path)
    assert done.returncode == 0 and "5 of 5 stores intact" in done.stderr


def test_a_flipped_byte_in_a_block_is_named_everywhere_it_is_linked(tmp_path):
    paths = _results_with_ensemble(tmp_path)
    _flip_a_byte(paths[1] / "surge" / "c" / "0" / "0")
    done = run_verify(tmp_path)
    assert done.returncode == 1
    assert f"{paths[1]}: chunk surge/c/0/0 is corrupted" in done.stdout
    assert "ensemble.zarr: chunk surge/c/1/0 is corrupted" in done.stdout  # the hard link shares the damage
    with pytest.raises(FowtInputError, match=r"surge/c/1/0 is corrupted.*simulation block trials-0000002-0000004\.zarr"):
        store.open_ensemble(tmp_path)
    # the stages leave the check to the workflow's planning, which removes both stores (below)
    assert store.open_ensemble(tmp_path, verify=False).sizes["trial"] == 5
    with pytest.raises(FowtInputError, match=r"ensemble: block .*trials-0000002-0000004\.zarr: chunk surge/c/0/0 is corrupted"):
        store.build_ensemble(paths, tmp_path / "again.zarr")
    removed = store.discard_corrupted([*paths, tmp_path / "ensemble.zarr"])
    assert len(removed) == 2 and not paths[1].exists() and not (tmp_path / "ensemble.zarr").exists()
    assert paths[0].exists() and paths[2].exists()


def test_a_deleted_chunk_is_named_not_read_as_nan(tmp_path):
    _results_with_ensemble(tmp_path)
    (tmp_path / "ensemble.zarr" / "pitch" / "c" / "2" / "0").unlink()
    with pytest.raises(FowtInputError, match=r"chunk pitch/c/2/0 is missing.*trials-0000004-0000005\.zarr"):
        store.open_ensemble(tmp_path)
    done = run_verify(tmp_path)
    assert done.returncode == 1 and "pitch/c/2/0 is missing" in done.stdout


# -- destinations fowt did not write ------------------------------------------------------------


def test_overwrite_onto_a_file_named_zarr_is_one_line_and_leaves_no_temporary(tmp_path):
    """A store is a folder: a user's file named ``x.zarr`` is not an output of fowt's, even with overwrite."""
    mine = tmp_path / "x.zarr"
    mine.write_text("my notes")
    with pytest.raises(FowtInputError, match="a file fowt did not write is there") as error:
        store.write_atomically(small_dataset(), mine, overwrite=True)
    assert "\n" not in str(error.value) and str(mine) in str(error.value)
    assert mine.read_text() == "my notes" and sorted(p.name for p in tmp_path.iterdir()) == ["x.zarr"]


def test_a_folder_written_onto_a_plain_file_is_one_line_and_leaves_no_temporary(tmp_path):
    """A plain file counts as fowt's output (tables, figures carry no mark), but a folder cannot replace it."""
    plain = tmp_path / "figures"
    plain.write_text("a file where a folder goes")
    with pytest.raises(FowtInputError, match="cannot be replaced") as error:
        with store.atomic_path(plain) as tmp:
            tmp.mkdir()
            (tmp / "a.png").write_bytes(b"png")
    assert "\n" not in str(error.value) and str(plain) in str(error.value)
    assert plain.read_text() == "a file where a folder goes"
    assert sorted(p.name for p in tmp_path.iterdir()) == ["figures"]
