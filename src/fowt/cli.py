"""The ``fowt`` command line: ``fowt simulate``, ``fowt dashboard`` and the pipeline's stage commands."""

from __future__ import annotations

import argparse
import json
import os
import sys
import warnings
from collections.abc import Callable, Sequence
from pathlib import Path

import numpy as np

from fowt.dashboard import server as dashboard_server
from fowt.errors import FowtInputError
from fowt.inputs.environment import TURBULENCE_CLASSES, WIND_MODELS, Environment
from fowt.inputs.seeds import check_root_seed, stream_rng
from fowt.inputs.turbsim import BTS_AVERAGES
from fowt.inputs.waves import (
    DEFAULT_PHASE_METHOD,
    PHASE_METHODS,
    check_steepness,
    describe_sea,
    legacy_phases_rad,
    make_wave_field,
    sea_attributes,
    stream_phases_rad,
)
from fowt.inputs.wind import hold_on_steps, read_wind_series
from fowt.model.limits import WIND_SAMPLE_MPS
from fowt.model.physics import PRESETS, QUIRK_SWITCHES, Physics, preset
from fowt.model.rotor import rotor_table
from fowt.model.rotor_sources import DEFAULT_ROTOR_TABLE
from fowt.model.run import RunSettings
from fowt.pipeline import stages
from fowt.pipeline.fields import check_field
from fowt.pipeline.library import EnvironmentFields, PhysicsOverrides, RunFields
from fowt.pipeline.study import StudyConfig
from fowt.store import check_destination, write_atomically, write_text_atomic

OUTPUT_SUFFIXES = (".nc", ".zarr")
DEGREES_PER_RADIAN = 180.0 / np.pi


class OneLineParser(argparse.ArgumentParser):
    """Argument errors as one line: ``fowt simulate: error: … (see --help)``."""

    def error(self, message: str) -> None:  # type: ignore[override]
        self.exit(2, f"{self.prog}: error: {message} (see {self.prog} --help)\n")


def _add_physics_arguments(p: argparse.ArgumentParser) -> None:
    physics = p.add_argument_group("physics")
    physics.add_argument("--physics", choices=sorted(PRESETS), default="paper",
                         help="model preset: 'paper' (the authors' model, every quirk) or 'corrected' (default: paper)")
    physics.add_argument("--set", action="append", default=[], metavar="SWITCH=BOOL",
                         help=f"turn one quirk switch on or off, e.g. --set nearest_lookup=false; switches: "
                              f"{', '.join(QUIRK_SWITCHES)} (repeatable)")
    physics.add_argument("--rotor-table", default=DEFAULT_ROTOR_TABLE, metavar="NAME|PATH",
                         help="C_p/C_t table: 'aerodyn' (bundled, the authors' AeroDyn table), 'rosco' (bundled, "
                              "ROSCO's NREL-5MW table) or the path of a ROSCO Cp_Ct_Cq.*.txt or netCDF (AeroDyn layout) "
                              "file (default: %(default)s)")
    physics.add_argument("--fixed-blade-pitch", type=float, metavar="DEG",
                         help="hold the blade pitch at DEG degrees (controller off)")
    physics.add_argument("--generator-torque", type=float, metavar="NM",
                         help="constant generator torque in N·m on the high-speed shaft (default: 43093.55)")


def _add_turbulence_arguments(wind: argparse._ArgumentGroup) -> None:
    wind.add_argument("--mean-wind", type=float, default=20.0, metavar="MPS",
                      help="mean hub-height wind speed in m/s for synthetic turbulence (default: 20)")
    wind.add_argument("--wind-model", choices=WIND_MODELS, default="IECVKM",
                      help="IEC turbulence model: von Kármán (IECVKM) or Kaimal (IECKAI) (default: IECVKM)")
    wind.add_argument("--turbulence-class", choices=TURBULENCE_CLASSES, default="B",
                      help="IEC 61400-1 turbulence class (default: B)")


def _add_sea_state_arguments(waves: argparse._ArgumentGroup) -> None:
    waves.add_argument("--wave-reference-wind", type=float, metavar="MPS",
                       help="U_19.5 of the wave spectrum in m/s (default: the mean wind)")
    waves.add_argument("--wave-hs", type=float, metavar="M",
                       help="significant wave height Hs in m of a JONSWAP sea state (HydroDyn WaveHs; with --wave-tp; "
                            "replaces the U_19.5 sea)")
    waves.add_argument("--wave-tp", type=float, metavar="S", help="peak period Tp in s of the sea state (HydroDyn WaveTp)")
    waves.add_argument("--wave-gamma", type=float, metavar="G",
                       help="peak enhancement γ of the sea state, 1 to 7, 1 = Pierson-Moskowitz (HydroDyn WavePkShp; "
                            "default: the IEC 61400-3-1 value from Tp/√Hs)")


def _add_grid_arguments(p: argparse.ArgumentParser) -> None:
    grid = p.add_argument_group("time grid")
    grid.add_argument("--duration", type=float, default=2000.0, metavar="S", help="simulated time in s (default: 2000)")
    grid.add_argument("--spin-up", type=float, default=500.0, metavar="S",
                      help="initial time discarded in s (default: 500)")
    grid.add_argument("--dt", type=float, default=0.05, metavar="S", help="RK4 step in s (default: 0.05)")
    grid.add_argument("--output-dt", type=float, default=0.5, metavar="S", help="output interval in s (default: 0.5)")


def _simulate_parser(subparsers: argparse._SubParsersAction) -> None:
    p = subparsers.add_parser(
        "simulate",
        help="simulate trajectories to a .nc or .zarr file",
        description=(
            "Simulate the reduced Betti model of the NREL 5MW TLP. By default N trials draw their wind "
            "and waves from one root seed (trial i depends only on the seed and i). Defaults are the "
            "paper's: 2000 s at dt 0.05 s, the first 500 s discarded, output every 0.5 s."
        ),
    )
    _add_physics_arguments(p)
    trials = p.add_argument_group("trials and seeds")
    trials.add_argument("--trials", type=int, default=1, metavar="N", help="number of trials (default: 1)")
    trials.add_argument("--seed", type=int, default=0, metavar="ROOT", help="root seed of all trials (default: 0)")
    trials.add_argument("--threads", type=int, metavar="N", help="threads (default: all cores)")
    wind = p.add_argument_group("wind")
    _add_turbulence_arguments(wind)
    source = wind.add_mutually_exclusive_group()
    source.add_argument("--wind-file", type=Path, metavar="PATH",
                        help="external hub-height wind for one trial: TurbSim .hh or .bts (full field, needs the "
                             "openfast extra), .npy or .csv (m/s)")
    source.add_argument("--constant-wind", type=float, metavar="MPS", help="constant wind speed in m/s")
    wind.add_argument("--wind-dt", type=float, metavar="S",
                      help="time step in s of --wind-file (needed for .npy and one-column .csv)")
    wind.add_argument("--wind-bts-average", choices=BTS_AVERAGES, default="hub",
                      help="which u series of a .bts --wind-file: 'hub' (the grid point nearest the hub) or 'disk' "
                           "(the mean over the grid points inside the 63 m rotor disk) (default: hub)")
    waves = p.add_argument_group("waves")
    sea = waves.add_mutually_exclusive_group()
    sea.add_argument("--wave-seed", type=int, metavar="N",
                     help="one wave seed for every trial (default: each trial's own wave stream)")
    sea.add_argument("--still-water", action="store_true", help="no waves")
    waves.add_argument("--wave-phases", choices=PHASE_METHODS, default=DEFAULT_PHASE_METHOD,
                       help="phase draw: 'seedsequence' (fowt's streams) or 'numpy-legacy' (np.random.seed(s); "
                            "2π·rand(N), to reproduce the paper's published seeds) (default: seedsequence)")
    _add_sea_state_arguments(waves)
    _add_grid_arguments(p)
    p.add_argument("--out", type=Path, required=True, metavar="PATH", help="output file: .nc (netCDF) or .zarr")
    p.add_argument("--overwrite", action="store_true",
                   help="replace --out if it is an output fowt wrote (anything else is never replaced)")
    p.add_argument("--quiet", action="store_true", help="no progress bar")
    p.set_defaults(func=cmd_simulate)


def _parse_bool(name: str, text: str) -> bool:
    lowered = text.strip().lower()
    if lowered in ("true", "1", "yes", "on"):
        return True
    if lowered in ("false", "0", "no", "off"):
        return False
    raise FowtInputError(f"--set {name}: {text!r} is not allowed; use true or false")


def physics_from_args(args: argparse.Namespace) -> Physics:
    """The preset with the command line's switches and settings applied."""
    changes: dict[str, object] = {}
    for item in args.set:
        name, sep, value = item.partition("=")
        if not sep or name not in QUIRK_SWITCHES:
            raise FowtInputError(
                f"--set: {item!r} is not allowed; use SWITCH=true|false with SWITCH one of {', '.join(QUIRK_SWITCHES)}"
            )
        changes[name] = _parse_bool(name, value)
    if args.fixed_blade_pitch is not None:
        check_field(PhysicsOverrides, "fixed_blade_pitch_rad", args.fixed_blade_pitch, "--fixed-blade-pitch",
                    "degrees", DEGREES_PER_RADIAN)
        changes["fixed_blade_pitch_rad"] = float(np.radians(args.fixed_blade_pitch))
    if args.generator_torque is not None:
        check_field(PhysicsOverrides, "generator_torque_nm", args.generator_torque, "--generator-torque", "N·m")
        changes["generator_torque_nm"] = args.generator_torque
    return preset(args.physics, **changes)


def _wind_inputs(args: argparse.Namespace, environment: Environment, run: RunSettings) -> np.ndarray | None:
    """(n_trials, n_steps + 1) wind for --wind-file / --constant-wind, or None for synthetic trials."""
    if args.wind_file is not None:
        if args.trials != 1:
            raise FowtInputError(f"--trials: {args.trials} is not allowed with --wind-file; an external series is one trial")
        speed, series_dt = read_wind_series(args.wind_file, args.wind_dt, args.wind_bts_average, dt_name="--wind-dt")
        held = hold_on_steps(speed, series_dt, run.dt_s, run.n_steps + 1, str(args.wind_file))
        _check_wind_samples(held, f"--wind-file: {args.wind_file}")
        return held[None, :]
    if args.wind_dt is not None:
        raise FowtInputError("--wind-dt: only allowed with --wind-file")
    if args.constant_wind is not None:
        return np.full((args.trials, run.n_steps + 1), float(args.constant_wind))
    return None


def _check_wind_samples(speed_mps: np.ndarray, what: str) -> None:
    """Refuse a given wind series with a sample outside :data:`~fowt.model.limits.WIND_SAMPLE_MPS`."""
    low, high = WIND_SAMPLE_MPS
    with np.errstate(invalid="ignore"):
        bad = ~(np.isfinite(speed_mps) & (speed_mps >= low) & (speed_mps <= high))
    if bad.any():
        index = int(np.argmax(bad))
        at = f" (sample {index})" if speed_mps.size > 1 else ""
        raise FowtInputError(
            f"{what}: {float(speed_mps[index])!r} m/s{at} is not allowed; every wind speed must be from {low:g} to {high:g} m/s"
        )


def _sea(args: argparse.Namespace, physics: Physics, environment: Environment):
    """The sea shared by all trials (still water or --wave-seed), or None for per-trial streams."""
    if args.still_water:
        return [None] * args.trials
    if args.wave_seed is None:
        return None
    if args.wave_phases == "numpy-legacy":
        phases = legacy_phases_rad(args.wave_seed, physics.wave_components)
    else:
        phases = stream_phases_rad(stream_rng(check_root_seed(args.wave_seed)), physics.wave_components)
    return [make_wave_field(physics, environment.sea, phases)] * args.trials


def _check_output(path: Path, overwrite: bool) -> None:
    if path.suffix not in OUTPUT_SUFFIXES:
        raise FowtInputError(f"--out: {str(path)!r} is not allowed; the name must end in .nc or .zarr")
    _check_destination("--out", path, overwrite)
    if not path.parent.exists():
        raise FowtInputError(f"--out: folder {str(path.parent)!r} does not exist")
    if not os.access(path.parent, os.W_OK):
        raise FowtInputError(f"--out: folder {str(path.parent)!r} is not writable")


def _check_destination(flag: str, path: Path, overwrite: bool, ours: Callable[[Path], bool] | None = None) -> None:
    """Refuse, in one line naming ``flag``, to write ``path`` over anything fowt did not write (a plain
    file there must also pass ``ours``: fowt's mark on that kind of file), or over an output of fowt's
    without ``overwrite`` (:func:`fowt.store.check_destination`)."""
    try:
        if ours is not None and path.is_file() and not path.is_symlink() and not ours(path):
            raise FowtInputError(f"{path}: a file fowt did not write is there; it is left as it is "
                                 "(choose another name, or remove it)")
        check_destination(path, overwrite=overwrite)
    except FowtInputError as exc:
        raise FowtInputError(f"{flag}: {exc}") from None


def write_dataset(ds, path: Path, overwrite: bool = False) -> None:
    """Write ``ds`` to .nc or .zarr atomically (:func:`fowt.store.write_atomically`: a temporary sibling, then a rename)."""
    try:
        write_atomically(ds, path, overwrite=overwrite)
    except FowtInputError as exc:
        raise FowtInputError(f"--out: {exc}") from None


def _check_numbers(args: argparse.Namespace) -> RunSettings:
    """Every number of ``fowt simulate`` against the range of its config field; the time grid."""
    check_field(StudyConfig, "n_trials", args.trials, "--trials")
    check_field(StudyConfig, "seed_root", args.seed, "--seed")
    if args.wave_seed is not None:
        check_field(StudyConfig, "seed_root", args.wave_seed, "--wave-seed")
    if args.threads is not None:
        check_field(StudyConfig, "threads", args.threads, "--threads")
    if args.constant_wind is not None:
        _check_wind_samples(np.array([args.constant_wind]), "--constant-wind")
    return check_model_numbers(args)


def check_model_numbers(args: argparse.Namespace) -> RunSettings:
    """The wind, sea-state and time-grid flags against the ranges of their config fields; the time grid."""
    check_field(EnvironmentFields, "mean_wind_mps", args.mean_wind, "--mean-wind", "m/s")
    if args.wave_reference_wind is not None:
        check_field(EnvironmentFields, "wave_reference_wind_mps", args.wave_reference_wind, "--wave-reference-wind", "m/s")
    for flag, name, value, unit in (("--wave-hs", "significant_wave_height_m", args.wave_hs, "m"),
                                    ("--wave-tp", "peak_period_s", args.wave_tp, "s"),
                                    ("--wave-gamma", "peak_enhancement", args.wave_gamma, "")):
        if value is not None:
            check_field(EnvironmentFields, name, value, flag, unit)
    _check_sea_state_flags(args)
    for flag, name, value in (("--duration", "duration_s", args.duration), ("--spin-up", "spin_up_s", args.spin_up),
                              ("--dt", "dt_s", args.dt), ("--output-dt", "output_dt_s", args.output_dt)):
        check_field(RunFields, name, value, flag, "s")
    try:
        return RunSettings(args.duration, args.spin_up, args.dt, args.output_dt)
    except FowtInputError as exc:
        name, sep, rest = str(exc).partition(": ")
        flag = {"duration": "--duration", "spin_up": "--spin-up", "dt": "--dt", "output_dt": "--output-dt"}.get(name)
        raise FowtInputError(f"{flag}: {rest}" if sep and flag else str(exc)) from None


def _check_sea_state_flags(args: argparse.Namespace) -> None:
    """The sea-state flags together: --wave-hs with --wave-tp, a sea that can exist, no U_19.5 beside it."""
    if (args.wave_hs is None) != (args.wave_tp is None):
        missing, given = ("--wave-tp", "--wave-hs") if args.wave_tp is None else ("--wave-hs", "--wave-tp")
        raise FowtInputError(f"{missing}: missing; {given} needs it (a sea state is both --wave-hs and --wave-tp)")
    if args.wave_hs is None:
        if args.wave_gamma is not None:
            raise FowtInputError(f"--wave-gamma: {args.wave_gamma:g} is not allowed without --wave-hs and --wave-tp")
        return
    if args.wave_reference_wind is not None:
        raise FowtInputError(
            f"--wave-reference-wind: {args.wave_reference_wind:g} m/s is not allowed with a sea state "
            "(--wave-hs, --wave-tp); give one or the other"
        )
    check_steepness(args.wave_hs, args.wave_tp, "--wave-hs", "--wave-tp")


def environment_from_args(args: argparse.Namespace) -> Environment:
    """The environment of the wind and sea-state flags."""
    return Environment(
        mean_wind_mps=args.mean_wind, wind_model=args.wind_model, turbulence_class=args.turbulence_class,
        wave_reference_wind_mps=args.wave_reference_wind, significant_wave_height_m=args.wave_hs,
        peak_period_s=args.wave_tp, peak_enhancement=args.wave_gamma,
    )


def table_from_args(args: argparse.Namespace):
    """The rotor table of ``--rotor-table``."""
    try:
        return rotor_table(args.rotor_table)
    except FowtInputError as exc:
        raise FowtInputError(f"--rotor-table: {exc}") from None


def cmd_simulate(args: argparse.Namespace) -> int:
    from fowt.simulate import check_fits, simulate_series, simulate_trials

    run = _check_numbers(args)
    environment = environment_from_args(args)
    physics = physics_from_args(args)
    _check_output(args.out, args.overwrite)
    check_fits(args.trials, run)
    table = table_from_args(args)
    root = check_root_seed(args.seed)
    wind = _wind_inputs(args, environment, run)
    sea = _sea(args, physics, environment)
    if not (args.still_water or args.quiet):
        print(f"fowt simulate: {describe_sea(physics, environment.sea)}", file=sys.stderr)
    progress = not args.quiet
    if wind is None and sea is None:
        ds = simulate_trials(range(args.trials), root, physics=physics, environment=environment, run=run,
                             rotor_table=table, wave_phases=args.wave_phases, threads=args.threads, progress=progress)
    else:
        from fowt.inputs.seeds import seed_table
        from fowt.simulate import trial_seas, trial_winds_mps

        seeds = seed_table(root, range(args.trials))
        if wind is None:
            wind = trial_winds_mps(seeds["wind_seed"], environment, run)
        if sea is None:
            sea = trial_seas(seeds["wave_seed"], physics, environment, args.wave_phases)
        ds = simulate_series(wind, sea, physics=physics, run=run, rotor_table=table, threads=args.threads,
                             progress=progress)
        ds.attrs["seed_root"] = root
        if not args.still_water:
            ds.attrs.update(sea_attributes(physics, environment.sea))
    ds.attrs["command"] = " ".join(["fowt", *sys.argv[1:]]) if sys.argv else "fowt simulate"
    write_dataset(ds, args.out, overwrite=args.overwrite)
    print(f"wrote {args.trials} trajectories × {ds.sizes['time']} samples to {args.out}", file=sys.stderr)
    return 0


def _dashboard_parser(subparsers: argparse._SubParsersAction) -> None:
    p = subparsers.add_parser(
        "dashboard",
        help="serve the dashboard of a results folder (http://localhost:5006/app, this machine only)",
        description="Serve the Panel dashboard of a results folder: every trial against the ensemble, "
                    "the flagged events with their spectra and re-runs, the distributions. It listens on "
                    "127.0.0.1 (this machine only) unless --address says otherwise, and serves only requests "
                    "addressed to localhost:PORT or 127.0.0.1:PORT, or to the origins --allow-origin names.",
    )
    p.add_argument("results", nargs="?", type=Path, default=Path("results"),
                   help="the pipeline's results folder, or a folder of several studies with their "
                        "studies.json (default: ./results)")
    p.add_argument("--port", type=int, default=dashboard_server.DEFAULT_PORT, help="port (default: %(default)s)")
    p.add_argument("--address", default=dashboard_server.DEFAULT_ADDRESS,
                   help="IP address to listen on (default: %(default)s, this machine only; 0.0.0.0: every "
                        "interface, which needs --allow-origin)")
    p.add_argument("--allow-origin", action="append", default=[], metavar="HOST[:PORT]",
                   help="a name and port visitors reach the server by (PORT defaults to --port; repeatable): "
                        "only these are served, instead of localhost:PORT and 127.0.0.1:PORT")
    p.add_argument("--show", action="store_true", help="open the page in a browser")
    p.set_defaults(func=_dashboard)


def _dashboard(args: argparse.Namespace) -> int:
    if not 0 < args.port < 65536:
        raise FowtInputError(f"--port: {args.port} is not allowed; use a port from 1 to 65535")
    command = dashboard_server.panel_serve_command(args.results, port=args.port, address=args.address,
                                                   origins=args.allow_origin, show=args.show)
    sys.stdout.flush()
    # The server replaces this process, so a signal to `fowt dashboard` reaches Panel itself.
    os.execv(command[0], command)


def _compare_parser(subparsers: argparse._SubParsersAction) -> None:
    p = subparsers.add_parser(
        "compare",
        help="compare two studies of the same trials: band statistics and paired differences",
        description="Compare the ensembles of two studies run with the same seeds (e.g. two rotor tables): per "
                    "channel the time-mean median, 12.5-87.5 %% band width and min-max envelope across trials, "
                    "their relative difference and its paired bootstrap interval (fowt.compare).",
    )
    p.add_argument("a", help="the reference study: its results folder, URL or ensemble.zarr")
    p.add_argument("b", help="the other study")
    p.add_argument("--names", nargs=2, metavar=("A", "B"), help="the studies' names (default: their rotor tables)")
    p.add_argument("--output", type=Path, required=True, help="the table (.csv)")
    p.add_argument("--figure", type=Path, help="the figure (.png, .pdf or .svg)")
    p.add_argument("--overwrite", action="store_true",
                   help="replace --output and --figure if fowt wrote them (anything else is never replaced)")
    p.add_argument("--n-boot", type=int, default=200, help="bootstrap resamples of the trials (default: %(default)s)")
    p.add_argument("--stride", type=int, default=10,
                   help="time samples thinned to every N-th inside the bootstrap (default: %(default)s)")
    p.set_defaults(func=_compare)


def _compare(args: argparse.Namespace) -> int:
    from fowt.analysis.compare import compare_ensembles
    from fowt.store import open_ensemble, write_text_atomic

    if args.output.suffix.lower() != ".csv":
        raise FowtInputError(f"--output: {str(args.output)!r} is not allowed; use a .csv file")
    # Both destinations checked before any work: only a table (figure) fowt wrote is replaced, with --overwrite.
    _check_destination("--output", args.output, args.overwrite, _is_comparison_table)
    if args.figure is not None:
        _check_destination("--figure", args.figure, args.overwrite, _is_matplotlib_figure)
    a, b = open_ensemble(args.a), open_ensemble(args.b)
    names = tuple(args.names) if args.names else (str(a.attrs.get("rotor_table", "a")), str(b.attrs.get("rotor_table", "b")))
    table = compare_ensembles(a.load(), b.load(), names, n_boot=args.n_boot, stride=args.stride)
    try:
        write_text_atomic(args.output, table.to_csv(index=False, float_format="%.6g"), overwrite=args.overwrite)
    except FowtInputError as exc:
        raise FowtInputError(f"--output: {exc}") from None
    if args.figure is not None:
        from fowt.figures.compare import plot_comparison

        _check_destination("--figure", args.figure, args.overwrite, _is_matplotlib_figure)
        plot_comparison(table, args.figure)
    print(table.to_string(index=False, float_format=lambda v: f"{v:.4g}"))
    return 0


def _first_bytes(path: Path, size: int = 1 << 16) -> tuple[bytes, bytes]:
    """The first and the last ``size`` bytes of the file ``path`` (empty if it cannot be read)."""
    try:
        with open(path, "rb") as handle:
            head = handle.read(size)
            handle.seek(max(handle.seek(0, os.SEEK_END) - size, 0))
            return head, handle.read(size)
    except OSError:
        return b"", b""


def _is_comparison_table(path: Path) -> bool:
    """Whether ``path`` holds a table ``fowt compare`` wrote: its header is fowt.analysis.compare's."""
    header = _first_bytes(path)[0].split(b"\n", 1)[0].decode("utf-8", errors="replace").strip()
    return header.startswith("channel,units,statistic,") and header.endswith(
        ",difference,relative_difference,ci_low,ci_high")


def _is_matplotlib_figure(path: Path) -> bool:
    """Whether ``path`` is a figure written by Matplotlib, fowt's plotting (which names itself in every format)."""
    return any(b"matplotlib" in part.lower() for part in _first_bytes(path))


def _export_openfast_parser(subparsers: argparse._SubParsersAction) -> None:
    p = subparsers.add_parser(
        "export-openfast",
        help="write chosen trials as OpenFAST ASCII output files (.out) with OpenFAST channel names",
        description="Write chosen trials of an ensemble as OpenFAST ASCII output files, one per trial "
                    "(trial<NNNNNNN>.out), with OpenFAST's channel names (PtfmSurge, PtfmPitch, RotSpeed, BldPitch1, "
                    "Wind1VelX, Wave1Elev, ...): pCrunch and OpenFAST's post-processors read them (fowt.interop.openfast).",
    )
    p.add_argument("results", help="the results folder, URL or ensemble.zarr")
    p.add_argument("--trials", type=int, nargs="+", required=True, help="trial numbers")
    p.add_argument("--output", type=Path, required=True,
                   help="the folder of .out files (created; other files in it are left alone)")
    p.add_argument("--overwrite", action="store_true",
                   help="replace trial files an earlier export wrote there (anything else is never replaced)")
    p.set_defaults(func=_export_openfast)


def _export_openfast(args: argparse.Namespace) -> int:
    from fowt.interop.openfast import check_destinations, export_trials

    try:  # before the ensemble is read
        check_destinations(args.output, args.trials, overwrite=args.overwrite)
    except FowtInputError as exc:
        raise FowtInputError(f"--output: {exc}") from None
    for path in export_trials(args.results, args.trials, args.output, overwrite=args.overwrite):
        print(path)
    return 0


#: ``fowt tails`` flags of analysis.tails' fields (errors name the flag the user wrote).
TAILS_FLAGS: dict[str, str] = {
    "scores": "--score", "target_probability": "--target", "stop_level": "--level", "p0": "--p0",
    "n_per_level": "--n-per-level", "runs": "--runs", "seed": "--seed", "max_levels": "--max-levels",
    "budget": "--budget",
}


def _tails_parser(subparsers: argparse._SubParsersAction) -> None:
    from fowt.analysis.scores import COMMON_SCORES, SENSES

    p = subparsers.add_parser(
        "tails",
        help="tail probabilities down to 1e-6 per trial by subset simulation",
        description=(
            "How large is the motion one trial in a million reaches, and is it made by the wind or the waves? "
            "Subset simulation with pCN moves in the trials' standard-normal inputs (docs/tails.md): per score, "
            "DIR/tails.csv (one row per level: level, probability, cov, lower, upper), DIR/tails.zarr, "
            "DIR/tails_attribution.csv and DIR/tails.png. Defaults are analysis.tails' (config/config.yaml)."
        ),
    )
    tails = p.add_argument_group("tails")
    tails.add_argument("--score", action="append", metavar="NAME",
                       help=f"<sense>_<variable>, sense {' | '.join(SENSES)} (e.g. {', '.join(COMMON_SCORES)}); repeatable")
    tails.add_argument("--target", type=float, metavar="P", help="stop at the level of this probability per trial")
    tails.add_argument("--level", type=float, metavar="X", help="or stop at this level of the score (its unit)")
    tails.add_argument("--p0", type=float, help="conditional probability of each level (1/k)")
    tails.add_argument("--n-per-level", type=int, metavar="N", help="samples per level")
    tails.add_argument("--runs", type=int, metavar="R", help="independent runs, combined")
    tails.add_argument("--seed", type=int, metavar="S", help="seed of the runs' streams")
    tails.add_argument("--max-levels", type=int, metavar="K", help="at most this many levels")
    tails.add_argument("--budget", type=int, metavar="TRIALS", help="refuse to start if the runs need more trials")
    _add_physics_arguments(p)
    _add_turbulence_arguments(p.add_argument_group("wind"))
    _add_sea_state_arguments(p.add_argument_group("waves"))
    _add_grid_arguments(p)
    p.add_argument("--threads", type=int, metavar="N", help="threads (default: all cores)")
    p.add_argument("--out", type=Path, metavar="DIR", help="folder of the outputs (created)")
    p.add_argument("--overwrite", action="store_true", help="replace outputs fowt wrote in DIR")
    p.add_argument("--quiet", action="store_true", help="no progress bar")
    pipeline = p.add_argument_group("as a pipeline stage (instead of the flags above)")
    pipeline.add_argument("--settings", metavar="FILE", help="the stage's settings file (tails/settings.json)")
    pipeline.add_argument("--output", metavar="ZARR", help="the store, with --settings")
    pipeline.add_argument("--table", metavar="CSV", help="the per-level table, with --settings")
    pipeline.add_argument("--attribution", metavar="CSV", help="the wind-or-waves table, with --settings")
    pipeline.add_argument("--no-progress", action="store_true", help="no progress bar (with --settings)")
    p.set_defaults(func=cmd_tails)


def _tails_settings(args: argparse.Namespace):
    """analysis.tails from the flags given (the others keep the section's defaults), errors naming the flag."""
    from pydantic import ValidationError

    from fowt.pipeline.config import format_validation_error
    from fowt.pipeline.tails_settings import TailsSettings

    given = {"scores": args.score, "target_probability": args.target, "stop_level": args.level, "p0": args.p0,
             "n_per_level": args.n_per_level, "runs": args.runs, "seed": args.seed, "max_levels": args.max_levels,
             "budget": args.budget}
    for name, value in given.items():
        if value is not None and name != "scores":
            check_field(TailsSettings, name, value, TAILS_FLAGS[name])
    try:
        return TailsSettings(enabled=True, **{k: v for k, v in given.items() if v is not None})
    except ValidationError as exc:
        message = format_validation_error(exc).removeprefix("config: ")
        field, _, rest = message.partition(": ")
        flag = TAILS_FLAGS.get(field.split("[")[0], field)
        raise FowtInputError(f"{flag}: {rest}") from None


def cmd_tails(args: argparse.Namespace) -> int:
    from fowt.pipeline.stages import tails as stage_module
    from fowt.pipeline.tails_settings import tails_stage

    if args.threads is not None:
        check_field(StudyConfig, "threads", args.threads, "--threads")
    if args.settings is not None:
        missing = [flag for flag in ("output", "table", "attribution") if getattr(args, flag) is None]
        if missing:
            raise FowtInputError(f"--settings: needs {', '.join('--' + m for m in missing)} (where the stage writes)")
        stage_module.tails(settings=args.settings, rotor_table=args.rotor_table, output=args.output, table=args.table,
                           attribution=args.attribution, threads=args.threads, no_progress=args.no_progress)
        return 0
    if args.out is None:
        raise FowtInputError("--out: required; the folder fowt tails writes tails.csv, tails.zarr and tails.png to")
    settings = _tails_settings(args)
    run = check_model_numbers(args)
    environment = environment_from_args(args)
    physics = physics_from_args(args)
    table = table_from_args(args)
    outputs = {name: args.out / name for name in ("tails.zarr", "tails.csv", "tails_attribution.csv", "tails.png",
                                                  "tails_costs.json")}
    for path in outputs.values():
        try:
            check_destination(path, overwrite=args.overwrite)
        except FowtInputError as exc:
            raise FowtInputError(f"--out: {exc}") from None
    stage = tails_stage(settings, physics, environment, run, table.source)
    ds, levels, attribution, costs = stage_module.run_stage(stage, table, threads=args.threads, progress=not args.quiet)
    stage_module.write_outputs(ds, levels, attribution, stage, output=outputs["tails.zarr"],
                               table_path=outputs["tails.csv"], attribution_path=outputs["tails_attribution.csv"])
    from fowt.figures.tails import plot_tails

    plot_tails(ds, outputs["tails.png"])
    write_text_atomic(outputs["tails_costs.json"], json.dumps(costs, indent=2) + "\n")
    print(f"fowt tails: wrote {', '.join(str(p) for p in outputs.values())}", file=sys.stderr)
    return 0


def _verify_parser(subparsers: argparse._SubParsersAction) -> None:
    p = subparsers.add_parser(
        "verify",
        help="check every store of a results folder against the checksums recorded when it was written",
        description="Check every Zarr store of a results folder (the simulation blocks, the ensemble, the "
                    "analyses) against the SHA-256 of each file recorded when it was written; name every missing "
                    "or corrupted chunk. Exit status 1 if any store fails.",
    )
    p.add_argument("results", type=Path, help="the results folder (or one .zarr store)")
    p.set_defaults(func=_verify)


def _verify(args: argparse.Namespace) -> int:
    from fowt.checksums import has_checksums, verify_store

    root = args.results
    if not root.is_dir():
        raise FowtInputError(f"results: {root} is not a folder; give a results folder or a .zarr store")
    stores = [root] if root.suffix == ".zarr" else sorted(
        p for p in root.rglob("*.zarr") if p.is_dir() and not any(parent.suffix == ".zarr" for parent in p.relative_to(root).parents if parent.name)
    )
    failed = unrecorded = 0
    for store_path in stores:
        problems = verify_store(store_path)
        for problem in problems:
            print(f"{store_path}: {problem}")
        failed += bool(problems)
        unrecorded += not has_checksums(store_path)
    note = f"; {unrecorded} record no checksums (written before fowt recorded them)" if unrecorded else ""
    print(f"verify: {len(stores) - failed} of {len(stores)} stores intact{note}", file=sys.stderr)
    return 1 if failed else 0


def build_parser() -> argparse.ArgumentParser:
    parser = OneLineParser(
        prog="fowt",
        description="Stochastic simulation and rare-event analysis of a floating offshore wind turbine.",
    )
    subparsers = parser.add_subparsers(dest="command", required=True, metavar="COMMAND",
                                       parser_class=OneLineParser)
    _simulate_parser(subparsers)
    _tails_parser(subparsers)
    _dashboard_parser(subparsers)
    _compare_parser(subparsers)
    _export_openfast_parser(subparsers)
    _verify_parser(subparsers)
    stages.register(subparsers)
    return parser


def _one_line_warning(message, category, filename, lineno, line=None) -> str:
    return f"fowt: warning: {message}\n"


def main(argv: Sequence[str] | None = None) -> int:
    parser = build_parser()
    args = parser.parse_args(argv)
    try:
        with warnings.catch_warnings():
            warnings.formatwarning = _one_line_warning
            return int(args.func(args) or 0)
    except FowtInputError as error:
        print(f"fowt {args.command}: error: {error}", file=sys.stderr)
        return 2
    except KeyboardInterrupt:
        print(f"fowt {args.command}: interrupted; nothing partial was written", file=sys.stderr)
        return 130


if __name__ == "__main__":
    sys.exit(main())
