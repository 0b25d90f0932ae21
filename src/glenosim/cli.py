"""The ``glenosim`` command line: thin wrappers that parse, call the API and print.

Nothing ends in a traceback (unless ``--debug``): every failure is one line on stderr and an exit status,

* 0: the run finished (status ``ok``, ``unstable`` or ``reserves_used``);
* 2: bad input (model, motion, settings, output folder), named by file and key before any simulating;
* 3: the run stopped or finished flagged (``diverged``, ``wrap_failed``, ``numerical_error``, ...); the
  results up to the failure are written;
* 4: a file could not be read or written (disk full, permissions);
* 70: a bug in glenosim (an unexpected exception; ``--debug`` shows its traceback);
* 130, 143: interrupted by Ctrl-C (SIGINT) or SIGTERM; once a first chunk is computed, the run writes what it
  computed (status ``interrupted``) before it exits.
"""

import argparse
import os
import signal
import sys
from pathlib import Path

from glenosim._version import __version__
from glenosim.errors import InputError

EXIT_OK = 0
EXIT_BAD_INPUT = 2
EXIT_RUN_FLAGGED = 3
EXIT_IO_ERROR = 4
EXIT_INTERNAL_ERROR = 70
EXIT_INTERRUPTED = 130


def _add_model_option(p: argparse.ArgumentParser) -> None:
    p.add_argument("--model", default="default", metavar="default|full|multiline|FILE",
                   help="shipped model name or a model file (TOML); default: %(default)s")


def _add_wrapping_option(p: argparse.ArgumentParser) -> None:
    p.add_argument("--wrapping", choices=("source", "continuous"), default=None,
                   help="muscle wrapping: continuous, the shortest path that does not pass through the obstacle "
                        "(lengths continuous in the pose), or source, the EPFL code's rules (reproduces its moment "
                        "arms; lengths can jump); default: the model file's 'wrapping' (continuous if absent)")


def _cmd_model_show(args) -> int:
    from glenosim.model.load import load_model
    from glenosim.results.report import model_table

    print(model_table(load_model(args.model)))
    return 0


def _cmd_geometry(args) -> int:
    from glenosim.commands.paths import geometry_on_poses

    geometry_on_poses(args.poses, args.model, args.out)
    print(f"wrote {args.out}")
    return 0


def _cmd_moment_arms(args) -> int:
    from pathlib import Path

    import numpy as np

    from glenosim.commands.paths import moment_arms_along_elevation
    from glenosim.model.load import model_label
    from glenosim.plotting.moment_arms import plot_moment_arms

    csv_path, model, elev, along = moment_arms_along_elevation(args.model, args.out, args.plane, args.max_elevation,
                                                               args.steps, args.wrapping, overwrite=args.overwrite)
    png_path = plot_moment_arms(Path(args.out) / "moment_arms.png", np.degrees(elev), along.B, model.muscle_names,
                                model_label(model), args.plane)
    _print_jumps(along.jumps, "elevation", "deg", np.degrees(1.0), model.wrapping_label)
    _print_inside(along.inside, "elevation", "deg", np.degrees(1.0))
    print(f"wrote {csv_path}\nwrote {png_path}")
    return 0


def _print_jumps(jumps, where: str, unit: str, scale: float, wrapping: str) -> None:
    if not jumps:
        print(f"path lengths: no jumps above 1 mm (wrapping {wrapping})")
        return
    print(f"path_jump: {len(jumps)} path-length jumps above 1 mm (wrapping {wrapping}):")
    for j in jumps:
        print(f"  {j.muscle:16s} at {where} {j.time * scale:8.4g} {unit}: {j.size * 1e3:+7.1f} mm")


def _print_inside(inside, where: str, unit: str, scale: float) -> None:
    from glenosim.geometry.monitor import INSIDE_THRESHOLD_M

    if not inside:
        return
    print(f"path_inside: {len(inside)} stretch{'es' if len(inside) != 1 else ''} where a path passes more than "
          f"{INSIDE_THRESHOLD_M * 1e3:g} mm inside its thorax or humerus cylinder, where the two overlap "
          "(docs/wrapping.md):")
    for run in inside:
        print(f"  {run.muscle:16s} at {where} {run.start * scale:.4g}-{run.end * scale:.4g} {unit}: up to "
              f"{run.depth * 1e3:.1f} mm")


def _cmd_paths(args) -> int:
    from glenosim.commands.paths import paths_along_motion
    from glenosim.plotting.paths import plot_paths

    csv_path, jumps_path, model, along = paths_along_motion(args.model, args.motion, args.out,
                                                            wrapping=args.wrapping, step=args.step)
    png_path = plot_paths(Path(args.out) / "paths.png", along.time, "time (s)", along, model.muscle_names,
                          f"model '{model.name}', wrapping {model.wrapping_label}, "
                          f"{'the paper' if args.motion is None else Path(args.motion).name}'s motion")
    _print_jumps(along.jumps, "t =", "s", 1.0, model.wrapping_label)
    _print_inside(along.inside, "t =", "s", 1.0)
    print(f"wrote {csv_path}\nwrote {jumps_path}\nwrote {png_path}")
    return 0


def _cmd_run(args) -> int:
    from glenosim.engine.ahead import available_cores
    from glenosim.interrupts import EXIT_STATUS, stop_requests
    from glenosim.results.report import run_table
    from glenosim.results.result import COMPLETED_STATUSES, run_folder
    from glenosim.simulation.settings import Settings
    from glenosim.simulation.simulate import simulate

    adaptive = args.rtol is not None
    settings = Settings(
        controller=args.controller, gain=args.lambda_, integrator=args.integrator,
        step=None if adaptive else args.step, rtol=args.rtol, atol=args.atol,
        sample_period=args.sample_period, hold=args.hold if args.sample_period is not None else None,
        hand_load=args.hand_load, duration=args.duration, feedback=args.feedback,
        threads=args.threads or min(2, available_cores()),
        girdle=args.girdle, output_step=args.output_step, stability=args.stability,
        wrapping=args.wrapping,
    )
    out = Path(args.out)
    with stop_requests() as stop:
        folder = run_folder(out, overwrite=args.overwrite).open()  # checked and locked before simulating
        with folder:
            result = simulate(args.model, args.motion, settings, progress=True)
            paths = result.write(out, figures=not args.no_figures, folder=folder)
        print(run_table(result))
        print(f"wrote {len(paths)} files to {out}/")
        if stop.requested:
            if result.status != "interrupted":
                print(f"glenosim: {stop.words} received while writing; the run was written complete",
                      file=sys.stderr)
            return EXIT_STATUS[stop.signum]
    if result.status == "interrupted":
        return EXIT_INTERRUPTED
    return EXIT_OK if result.status in COMPLETED_STATUSES else EXIT_RUN_FLAGGED


class _Parser(argparse.ArgumentParser):
    """Usage errors in one line (the full usage is one ``--help`` away)."""

    def error(self, message):
        self.exit(EXIT_BAD_INPUT, f"{self.prog}: error: {message} (see {self.prog} --help)\n")


def build_parser() -> argparse.ArgumentParser:
    parser = _Parser(
        prog="glenosim",
        description="Forward-dynamics simulation of the human shoulder (EPFL shoulder model data set: "
                    "Sarshari et al. 2021; Ingram 2015).",
    )
    parser.add_argument("--version", action="version", version=f"glenosim {__version__}")
    parser.add_argument("--debug", action="store_true", help="show the traceback of an unexpected error")
    sub = parser.add_subparsers(dest="command", required=True, metavar="COMMAND")

    model = sub.add_parser("model", help="inspect a model")
    model_sub = model.add_subparsers(dest="model_command", required=True, metavar="ACTION")
    show = model_sub.add_parser("show", help="table of bodies, muscles, obstacles, PCSA and F_max")
    _add_model_option(show)
    show.set_defaults(func=_cmd_model_show)

    geo = sub.add_parser("geometry", help="muscle lengths and GH moment arms on given bone poses (CSV in, CSV out)",
                         description="POSES.csv has one row per pose with the rotation matrices of clavicle, scapula "
                                     "and humerus relative to the thorax, row-major, columns clavicle_R11 .. "
                                     "humerus_R33. The output has <MUSCLE>_length_m, <MUSCLE>_r_x_m/_r_y_m/_r_z_m "
                                     "(GH moment-arm vector rho x n in the thorax frame, m) and <MUSCLE>_status "
                                     "per pose, as `glenosim moment-arms` names them.")
    geo.add_argument("poses", metavar="POSES.csv")
    _add_model_option(geo)
    geo.add_argument("--out", default="arms.csv", help="output CSV (default: %(default)s)")
    geo.set_defaults(func=_cmd_geometry)

    arms = sub.add_parser("moment-arms", help="moment arms along an elevation of the arm, as CSV and a PNG plot",
                          description="Muscle lengths and moment arms along an elevation of the arm in one ISB "
                                      "plane of elevation, girdle moved by the rhythm: moment_arms.csv "
                                      "(elevation_deg, <MUSCLE>_length_m, <MUSCLE>_r_x_m/_r_y_m/_r_z_m, the GH "
                                      "moment-arm vector in the thorax frame, <MUSCLE>_B_<coordinate>_m = -dL/dq "
                                      "with the girdle held still, <MUSCLE>_status) and moment_arms.png.  A "
                                      "positive moment arm drives its coordinate positive (flexion forward, "
                                      "abduction sideways, external rotation outward).")
    _add_model_option(arms)
    arms.add_argument("--plane", type=float, default=30.0, help="ISB plane of elevation, deg (0 abduction, 90 "
                      "flexion; default: %(default)s)")
    arms.add_argument("--max-elevation", type=float, default=150.0,
                      help="largest humerothoracic elevation, deg (default: %(default)s)")
    arms.add_argument("--steps", type=int, default=151, help="number of poses (default: %(default)s)")
    _add_wrapping_option(arms)
    arms.add_argument("--out", default="glenosim-moment-arms", help="output folder (default: %(default)s)")
    arms.add_argument("--overwrite", action="store_true", help="replace moment_arms.csv/.png already in --out")
    arms.set_defaults(func=_cmd_moment_arms)

    paths = sub.add_parser("paths", help="muscle paths along a motion: lengths, moment arms, wrap status, jumps",
                           description="Per muscle along a motion (the girdle from the model's rhythm): path length, "
                                       "moment arms about the three coordinates (-dL/dq with the girdle held still), "
                                       "wrap status and path-length jumps above 1 mm, as paths.csv, path_jumps.csv "
                                       "and paths.png (one panel per muscle, jumps marked).")
    _add_model_option(paths)
    paths.add_argument("--motion", default=None, metavar="FILE",
                       help="motion (.mot/.sto/.csv); default: the paper's motion")
    _add_wrapping_option(paths)
    paths.add_argument("--step", type=float, default=0.01, help="sampling step along the motion, s (default: "
                                                                "%(default)s)")
    paths.add_argument("--out", required=True, help="output folder")
    paths.set_defaults(func=_cmd_paths)

    run = sub.add_parser("run", help="simulate a motion (default: the paper's motion on the default model)",
                         description="Forward-dynamics simulation: feedforward static optimization (+ feedback "
                                     "linearization) drive the arm along the desired motion; writes .sto/.csv "
                                     "results, summary.json and PNG figures, and prints a summary table.")
    _add_model_option(run)
    run.add_argument("--motion", default=None, metavar="FILE",
                     help="desired motion, .mot/.sto (OpenSim, inDegrees=yes|no) or .csv (labels with _deg/_rad, or "
                          "a first line '# units=deg|rad'), one angle set: glenosim's flexion, abduction, "
                          "external_rotation; ISB plane_of_elevation, elevation, axial_rotation; or OpenSim "
                          "MoBL-ARMS elv_angle, shoulder_elv, shoulder_rot (other columns are named and not used; "
                          "a motion starting at t0 > 0 is shifted to 0); default: the paper's motion (150 deg "
                          "elevation in the 70 deg plane with 35 deg external rotation, 7.2 s)")
    run.add_argument("--controller", choices=("ff", "ff+fb", "ff+fb-single"), default="ff+fb",
                     help="feedforward only, feedforward + feedback (two QPs, the paper), or one QP on the total "
                          "force (as OpenSim CMC); default: %(default)s")
    run.add_argument("--lambda", dest="lambda_", type=float, default=10.0, metavar="L",
                     help="feedback gain lambda, 1/s: the error decays as exp(-lambda t) (critically damped); "
                          "default: %(default)s")
    run.add_argument("--integrator", choices=("rkf45", "dopri54"), default="rkf45",
                     help="Runge-Kutta pair: rkf45, Runge-Kutta-Fehlberg 4(5) as the paper (steps with the 4th-"
                          "order solution); dopri54, Dormand-Prince 5(4) (5th order); default: %(default)s")
    run.add_argument("--step", type=float, default=0.01, metavar="H", help="fixed step, s (default: %(default)s)")
    run.add_argument("--rtol", type=float, default=None, help="adaptive steps with this relative tolerance")
    run.add_argument("--atol", type=float, default=None, help="absolute tolerance (default: rtol)")
    run.add_argument("--sample-period", type=float, default=None, metavar="TS",
                     help="zero-order hold: evaluate the controller every TS s and hold it (default: at every "
                          "Runge-Kutta stage)")
    run.add_argument("--feedback", choices=("pd", "lqr"), default="pd",
                     help="feedback law: pd, the paper's Eq. 7 with --lambda; lqr, a sampled LQR designed for the "
                          "sample period (needs --sample-period and --hold feedback; recommended for Ts >= 0.05 s); "
                          "default: %(default)s")
    run.add_argument("--hold", choices=("feedback", "all"), default="feedback",
                     help="with --sample-period: hold only the feedback (the feedforward is a schedule of time, "
                          "evaluated at every stage) or the whole controller; default: %(default)s")
    run.add_argument("--threads", type=int, choices=(1, 2), default=None,
                     help="2: compute the feedforward (a function of time) ahead on a second thread, fixed steps "
                          "only, bitwise the same results; 1 for runs sharing the cores, e.g. parallel sweeps "
                          "(default: 2 where two cores are free; the Python API runs one unless asked)")
    run.add_argument("--girdle", choices=("driven", "constrained"), default=None,
                     help="how the equations of motion treat the girdle's motion: driven, imposed by the "
                          "scapulohumeral rhythm (the seed paper's Eq. 1); constrained, a workless constraint of "
                          "the arm-girdle chain, as OpenSim's coupled coordinates (default: the model's, driven "
                          "for the shipped models)")
    run.add_argument("--output-step", type=float, default=0.01, metavar="S",
                     help="output sampling, s; finer than --step by dense (cubic Hermite) output "
                          "(default: %(default)s)")
    _add_wrapping_option(run)
    run.add_argument("--hand-load", type=float, default=0.0, metavar="KG", help="mass held in the hand, kg")
    run.add_argument("--stability", choices=("cone", "off"), default=None,
                     help="cone: every load-sharing QP keeps the joint force inside the glenoid stability cone; "
                          "off: no such condition (the seed paper's scenarios); default: the model's "
                          "glenoid.stability (cone for the shipped models; off with --feedback lqr)")
    run.add_argument("--duration", type=float, default=None, metavar="S",
                     help="simulated time, s (default: the motion's)")
    run.add_argument("--out", default="glenosim-out", help="output folder (default: %(default)s)")
    run.add_argument("--overwrite", action="store_true", help="replace glenosim results already in --out")
    run.add_argument("--no-figures", action="store_true", help="skip the PNG figures")
    run.set_defaults(func=_cmd_run)

    cache = sub.add_parser("cache", help="where the compiled numerical core is cached, and how to clear it",
                           description="glenosim compiles its numerical core on the first run (3-5 minutes) "
                                       "and caches it in a per-user folder that survives reinstalls: "
                                       "$NUMBA_CACHE_DIR if set, else ~/.cache/glenosim/numba/<key> on Linux "
                                       "($XDG_CACHE_HOME respected), ~/Library/Caches/glenosim/numba on macOS, "
                                       "%LOCALAPPDATA%\\glenosim\\Cache\\numba on Windows; <key> names the "
                                       "sources and numba's optimization level (NUMBA_OPT, 1 unless set).")
    cache_action = cache.add_mutually_exclusive_group()
    cache_action.add_argument("--clear", action="store_true",
                              help="remove the cache, all versions (the next run compiles again)")
    cache_action.add_argument("--prune", action="store_true",
                              help="remove the folders of other versions and optimization levels, keep this one's")
    cache.set_defaults(func=_cmd_cache)

    for name, module, summary in (
        ("reproduce", "commands.reproduce",
         "rerun the seed paper's experiments (Figs. 2-3, effort table) and explain them"),
        ("bench", "commands.bench",
         "timing table: the paper's scenarios (FF and FF+FB, 1 and 2 threads) beside the paper's "
                           "published times, one evaluation of the equations, a cold start, the first-ever compile "
                           "and batch throughput (OpenSim CMC side by side: benchmarks/opensim_cmc.py in the "
                           "source repository)"),
        ("view", "plotting.viewer", "write a run's 3-D viewer: one HTML file that opens with no network"),
        ("export-osim", "export.opensim",
         "write the model as an OpenSim 4 model (.osim), girdle coupled to the rhythm"),
        ("sweep", "commands.sweep", "parameter sweeps and Monte Carlo studies on Dask (cases.csv, cases.nc, figures)"),
    ):
        sub_parser = sub.add_parser(name, help=summary, description=summary)
        _delegate(sub_parser, module)
    return parser


def _delegate(sub_parser: argparse.ArgumentParser, module: str) -> None:
    """A subcommand whose arguments and work live in ``glenosim.<module>`` (``add_arguments``, ``main``)."""
    import importlib

    mod = importlib.import_module(f"glenosim.{module}")
    mod.add_arguments(sub_parser)
    sub_parser.set_defaults(func=mod.main)


def _fail(text: str, status: int) -> int:
    print("glenosim: error: " + " ".join(text.split()), file=sys.stderr)
    return status


def _count(n: int, noun: str) -> str:
    """``"1 folder"``, ``"2 folders"``."""
    return f"{n} {noun}" if n == 1 else f"{n} {noun}s"


def _folder_size(folder: Path) -> tuple[int, float]:
    """(files, MB) under ``folder``."""
    files = [p for p in folder.rglob("*") if p.is_file()] if folder.is_dir() else []
    return len(files), sum(p.stat().st_size for p in files) / 1e6


def _cmd_cache(args) -> int:
    import shutil

    from glenosim._native.cache import cache_folder, default_cache_folder

    folder = cache_folder()
    # glenosim's own folder has one subfolder per version of the sources and optimization level: the others are
    # read only by other installations (another environment, an older version)
    own = folder == default_cache_folder()
    root = folder.parent if own else folder
    others = sorted(p for p in root.iterdir() if p.is_dir() and p != folder) if own and root.is_dir() else []
    if args.clear:
        n_files, size_mb = _folder_size(root)
        if root.is_dir():
            shutil.rmtree(root)
        print(f"removed {root} ({_count(n_files, 'file')}, {size_mb:.1f} MB); the next run compiles again")
        return EXIT_OK
    if args.prune:
        if not own:
            return _fail(f"--prune works on glenosim's own cache folder; NUMBA_CACHE_DIR is set ({folder}): "
                         "remove what you no longer need there yourself, or use --clear", EXIT_BAD_INPUT)
        sizes = [_folder_size(p) for p in others]
        for p in others:
            shutil.rmtree(p)
        print(f"removed {_count(len(others), 'folder')} of other versions ({_count(sum(s[0] for s in sizes), 'file')}, "
              f"{sum(s[1] for s in sizes):.1f} MB) from {root}; kept {folder.name}")
        return EXIT_OK
    n_files, size_mb = _folder_size(folder)
    print(f"compiled cache: {folder} ({_count(n_files, 'file')}, {size_mb:.1f} MB); `glenosim cache --clear` removes "
          f"{'it and every other version' if own else 'it'}, set NUMBA_CACHE_DIR to use another folder")
    if others:
        other_mb = sum(_folder_size(p)[1] for p in others)
        print(f"  {_count(len(others), 'more folder')} in {root} ({other_mb:.1f} MB): other versions of glenosim or "
              "other optimization levels (NUMBA_OPT); `glenosim cache --prune` removes them (an installation "
              "that uses one compiles again)")
    return EXIT_OK


def main(argv=None) -> int:
    for name in ("stdout", "stderr"):  # a closed stream (``>&-``) is None: write nowhere instead of failing
        if getattr(sys, name) is None:
            setattr(sys, name, open(os.devnull, "w"))  # noqa: SIM115 (open for the process)
    parser = build_parser()
    args = parser.parse_args(argv)
    from glenosim._native.cache import COMPILES

    try:
        COMPILES.show_notice()
        status = args.func(args)
        COMPILES.finish_notice()
        sys.stdout.flush()  # here, so that a closed pipe is met inside this handler and not at interpreter exit
        return status
    except InputError as exc:
        return _fail(str(exc), EXIT_BAD_INPUT)
    except KeyboardInterrupt as exc:
        from glenosim.interrupts import EXIT_STATUS, SIGNAL_WORDS

        signum = getattr(exc, "signum", signal.SIGINT)
        return _fail(f"interrupted by {SIGNAL_WORDS[signum]}; nothing was written, "
                     "the output folder is as it was", EXIT_STATUS[signum])
    except BrokenPipeError:  # the reader of stdout went away (e.g. `glenosim run | head`): stop quietly
        os.dup2(os.open(os.devnull, os.O_WRONLY), sys.stdout.fileno())
        return EXIT_IO_ERROR
    except OSError as exc:
        where = f"{exc.filename}: " if exc.filename else ""
        return _fail(f"{where}{exc.strerror or exc}", EXIT_IO_ERROR)
    except Exception as exc:
        if args.debug:
            raise
        return _fail(f"internal error, a bug in glenosim (rerun with --debug for the traceback): "
                     f"{type(exc).__name__}: {exc}", EXIT_INTERNAL_ERROR)


if __name__ == "__main__":
    sys.exit(main())
