"""``glenosim bench``: wall time of the paper's simulations, side by side with the paper's published times.

Every figure is measured in the same run: each scenario is simulated once to compile (or load the compiled
cache), then ``repeats`` times, and the median is reported.  ``wall`` is the integration (the compiled driver
calls of :func:`glenosim.simulation.simulate.simulate`, what the paper's CPU time measures); ``total`` adds the set-up
and the post-processing into a Result.  ``us/RHS`` divides the integration time by the right-hand-side
evaluations; with a controller evaluated at every stage each includes the controller (its one or two QPs).

Paper times (seed paper, Results): FF-only at 1e-5 s took 6.5 h of CPU; FF+FB at 0.01 s took 135 s, "roughly the
same computational effort" as FF-only at 0.01 s, so FF at 0.01 s is also quoted as 135 s; FF+FB at 0.1 s needed
393 times less than FF-only at 1e-4 s, which the paper does not time: with a cost proportional to the number of
steps, FF at 1e-4 s is 6.5 h / 10 = 2340 s and FF+FB at 0.1 s is 2340 s / 393 = 5.95 s.  (The same scaling from
the 1e-5 s run would put FF at 0.01 s at 23 s, not 135 s: the paper's figures are not mutually proportional, so
the derived ones are approximate.)

Also measured: cold start (a fresh ``glenosim run`` process with the compiled cache present), the first-ever
compile (the same in an empty ``NUMBA_CACHE_DIR``), and batch throughput (independent simulations with per-muscle
PCSA scalings on 1 and 2 worker processes).  Module-level imports stay light: the CLI imports this module to
build its parser.
"""

import dataclasses
import json
import os
import shutil
import statistics
import subprocess
import sys
import tempfile
import time
from pathlib import Path

PAPER_FF_1E5_S = 6.5 * 3600.0  # s, paper: FF-only, 1e-5 s steps
PAPER_FFFB_001_S = 135.0  # s, paper: FF+FB, 0.01 s steps (and FF-only at 0.01 s, "roughly the same")
PAPER_RATIO_FFFB_01 = 393.0  # paper: FF+FB at 0.1 s costs 393 times less than FF-only at 1e-4 s
PAPER_FF_1E4_S = PAPER_FF_1E5_S / 10.0  # derived: cost proportional to the number of steps
PAPER_S = {
    ("ff+fb", 0.01): PAPER_FFFB_001_S,
    ("ff+fb", 0.1): PAPER_FF_1E4_S / PAPER_RATIO_FFFB_01,
    ("ff", 0.01): PAPER_FFFB_001_S,
    ("ff", 1e-4): PAPER_FF_1E4_S,
    ("ff", 1e-5): PAPER_FF_1E5_S,
}
SCENARIOS = (("ff+fb", 0.01, "default"), ("ff+fb", 0.01, "multiline"), ("ff+fb", 0.1, "default"),
             ("ff", 0.01, "default"), ("ff", 1e-4, "default"), ("ff", 1e-5, "default"), ("ff", 1e-5, "source"))
"""(controller, step s, arm): ``default`` the default model; ``source`` the same with the arm the source code used
(:func:`glenosim.commands.reproduce.source_arm_model`), on which FF-only at 1e-5 s completes all 720,000 steps as the
paper's run did (with the default arm it leaves the motion at 2.7 s); ``multiline`` the shipped multi-line model
(45 muscle lines, the default arm)."""
STABILITY_SCENARIOS = (("ff+fb", 0.01),)
"""(controller, step s) timed again with the glenoid stability condition (``cone``), beside the paper's ``off``."""
SINGLE_RUN = {("ff", 1e-5, "default"), ("ff", 1e-5, "source")}  # 720,000 steps: measured once
EVALUATION_TIMES = 7201  # distinct times along the motion for the one-evaluation row
THREADS = (1, 2)  # every scenario on one thread and with the feedforward ahead on a second
COLD_START_DURATION_S = 0.1  # s simulated by the cold-start and compile runs
PAPER_DURATION_S = 7.2  # s, the paper's motion
BATCH_SIMULATIONS = 8
BATCH_PCSA_SPREAD = 0.3  # per-muscle PCSA scalings drawn uniformly from 1 +- this
BATCH_SEED = 5


def add_arguments(parser):
    """Command-line arguments of `glenosim bench`."""
    parser.add_argument("--repeats", type=int, default=3, help="runs per scenario, median reported (default: 3)")
    parser.add_argument("--json", metavar="FILE", help="also write the rows as a JSON list of objects")
    parser.add_argument("--quick", action="store_true",
                        help="skip the 1e-5 s run (720,000 steps) and the first-ever compile")


def simulation_row(controller: str, step: float, repeats: int, arm: str = "default", threads: int = 1,
                   stability: str = "off") -> dict:
    """Median timing of the paper's motion with ``controller`` at the fixed ``step`` (s) on the ``arm``
    (:data:`SCENARIOS`) with ``threads`` (2: the feedforward computed ahead on a second thread) and the glenoid
    ``stability`` condition (``off``, as the paper; ``cone``)."""
    from glenosim.commands.reproduce import source_arm_model
    from glenosim.model.load import load_model
    from glenosim.simulation.settings import Settings
    from glenosim.simulation.simulate import simulate

    model = load_model("multiline" if arm == "multiline" else "default")
    model = source_arm_model(model) if arm == "source" else model
    settings = Settings(controller=controller, step=step, threads=threads, stability=stability)
    simulate(model, settings=dataclasses.replace(settings, duration=COLD_START_DURATION_S))  # compile or load cache
    walls, cpus, totals, rhs = [], [], [], 0
    for _ in range(repeats):
        start = time.perf_counter()
        result = simulate(model, settings=settings)
        totals.append(time.perf_counter() - start)
        walls.append(result.counters["wall_time_s"])
        cpus.append(result.counters["cpu_time_s"])
        rhs = result.counters["rhs_calls"]
    wall, cpu = statistics.median(walls), statistics.median(cpus)
    paper = PAPER_S.get((controller, step))
    simulated = float(result.time[-1]) if result.time.size else 0.0
    # a run that stops early (FF-only drifts until the state limit) is compared per simulated second
    full_run_wall = wall * PAPER_DURATION_S / simulated if simulated > 0 else None
    return dict(kind="simulation", controller=controller, step_s=step, arm=arm, threads=threads, repeats=repeats,
                stability=stability,
                wall_s_median=wall, cpu_s_median=cpu, total_s_median=statistics.median(totals),
                simulated_s=simulated, rhs_calls=rhs, rhs_per_s=rhs / wall, us_per_rhs=wall / rhs * 1e6,
                cpu_us_per_rhs=cpu / rhs * 1e6, paper_s=paper,
                paper_ratio=paper / full_run_wall if paper and full_run_wall else None, status=result.status)


def evaluation_row(repeats: int) -> dict:
    """Median time of one feedforward evaluation at distinct times along the paper's motion, on one thread: the
    unit the speed issue calls one RHS evaluation (pose, 11 muscle paths, 3 x 3 inverse dynamics, one 11-variable
    load-sharing QP).  A stage of the closed loop costs more: it also evaluates the plant at the actual state."""
    import numpy as np

    from glenosim.engine.ahead import feedforward_loop
    from glenosim.engine.system import build_system, new_workspace
    from glenosim.model.load import load_model
    from glenosim.motion.library import paper_motion

    motion = paper_motion()
    system = build_system(load_model("default"), motion.knots, motion.coeffs, controller="ff")
    work = new_workspace(system)
    times = np.linspace(0.0, motion.duration, EVALUATION_TIMES)
    feedforward_loop(system, work, times[:2])  # compile or load the cache
    walls = []
    for _ in range(repeats):
        start = time.perf_counter()
        feedforward_loop(system, work, times)
        walls.append((time.perf_counter() - start) / times.size)
    wall = statistics.median(walls)
    return dict(kind="evaluation", controller="ff", step_s=None, repeats=repeats, evaluations=times.size,
                wall_s_median=wall * times.size, total_s_median=wall * times.size, rhs_calls=None, rhs_per_s=None,
                us_per_rhs=wall * 1e6, cpu_us_per_rhs=None, paper_s=None, paper_ratio=None, status="ok")


def _timed_run(env: dict, out: Path) -> float:
    """Wall time (s) of a fresh ``glenosim run --duration 0.1`` process (interpreter start, imports, cache load
    or compile, simulation, result files)."""
    command = [sys.executable, "-c", "import sys; from glenosim.cli import main; sys.exit(main())", "run",
               "--duration", str(COLD_START_DURATION_S), "--out", str(out), "--no-figures"]
    start = time.perf_counter()
    done = subprocess.run(command, env=env, capture_output=True, text=True)
    wall = time.perf_counter() - start
    if done.returncode not in (0, 3):  # 3: a run that finished with a flag (e.g. reserves used)
        raise RuntimeError(f"glenosim run failed ({done.returncode}): {done.stderr.strip()[-500:]}")
    return wall


def process_rows(repeats: int, compile_too: bool) -> list[dict]:
    """Cold start (fresh process, compiled cache present) and, if ``compile_too``, the first-ever compile
    (empty ``NUMBA_CACHE_DIR``) of ``glenosim run --duration 0.1``."""
    rows = []
    with tempfile.TemporaryDirectory() as tmp:
        tmp = Path(tmp)
        _timed_run(dict(os.environ), tmp / "warm")  # make sure the cache exists
        colds = [_timed_run(dict(os.environ), tmp / f"cold{i}") for i in range(repeats)]
        base = dict(controller="ff+fb", step_s=0.01, rhs_calls=None, rhs_per_s=None, us_per_rhs=None,
                    paper_s=None, paper_ratio=None, status="ok")
        rows.append(dict(base, kind="cold_start", repeats=repeats, wall_s_median=statistics.median(colds),
                         total_s_median=statistics.median(colds)))
        if compile_too:
            cache = tmp / "numba-cache"
            cache.mkdir()
            first = _timed_run(dict(os.environ, NUMBA_CACHE_DIR=str(cache)), tmp / "compile")
            rows.append(dict(base, kind="first_compile", repeats=1, wall_s_median=first, total_s_median=first))
            shutil.rmtree(cache)
    return rows


def _batch_one(scaling):
    """One FF+FB simulation at 0.01 s of the paper's motion with PCSAs scaled per muscle; returns the final
    tracking error (rad)."""
    import numpy as np

    from glenosim.engine.controller import controller
    from glenosim.engine.plant import plant
    from glenosim.engine.system import build_system, new_workspace
    from glenosim.integrate.solve import integrate_fixed
    from glenosim.model.load import load_model
    from glenosim.motion.library import paper_motion

    model, motion = load_model("default"), paper_motion()
    weights = 1.0 / (model.pcsa * np.asarray(scaling)) ** 2
    system = build_system(model, motion.knots, motion.coeffs, weights=weights)
    x0 = np.concatenate(motion(0.0)[:2])
    run = integrate_fixed(plant, controller, (system, new_workspace(system)), x0, (0.0, motion.duration), 0.01)
    return float(np.abs(run.x_reached[:3] - motion(motion.duration)[0]).max())


def batch_rows(n_simulations: int = BATCH_SIMULATIONS, workers=(1, 2)) -> list[dict]:
    """Throughput of ``n_simulations`` independent simulations on 1 and 2 worker processes (fork)."""
    import multiprocessing

    import numpy as np

    rng = np.random.default_rng(BATCH_SEED)
    from glenosim.model.load import load_model

    n_muscles = load_model("default").n_muscles
    scalings = [1.0 + BATCH_PCSA_SPREAD * rng.uniform(-1.0, 1.0, n_muscles) for _ in range(n_simulations)]
    _batch_one(scalings[0])  # compile or load the cache before forking
    context = multiprocessing.get_context("fork")
    rows, base_rate = [], None
    for n_workers in workers:
        with context.Pool(n_workers) as pool:
            pool.map(_batch_one, scalings[:n_workers])  # start the workers
            start = time.perf_counter()
            errors = pool.map(_batch_one, scalings, chunksize=1)
            wall = time.perf_counter() - start
        rate = n_simulations / wall
        base_rate = base_rate or rate
        rows.append(dict(kind="batch", controller="ff+fb", step_s=0.01, repeats=1, workers=n_workers,
                         simulations=n_simulations, wall_s_median=wall, total_s_median=wall,
                         simulations_per_s=rate, scaling_vs_1_worker=rate / base_rate, rhs_calls=None,
                         rhs_per_s=None, us_per_rhs=None, paper_s=None, paper_ratio=None,
                         status="ok" if max(errors) < 0.01 else f"tracking error {max(errors):.3g} rad"))
    return rows


def _fmt(value, spec):
    return "-" if value is None else format(value, spec)


def table(rows: list[dict]) -> str:
    """The rows as a plain-text table."""
    head = (f"{'scenario':<38} {'wall s':>9} {'total s':>9} {'sim s':>6} {'RHS/s':>10} {'us/RHS':>8} "
            f"{'CPU us':>8} {'paper s':>9} {'x paper':>9}  status")
    lines = [head, "-" * len(head)]
    for r in rows:
        if r["kind"] == "simulation":
            variant = {"source": ", source arm", "multiline": ", multiline"}.get(r["arm"], "")
            name = (f"{r['controller'].upper()} h={r['step_s']:g} s{variant}"
                    + (", cone" if r.get("stability") == "cone" else "") + f", {r['threads']} thr")
        elif r["kind"] == "batch":
            name = (f"batch {r['simulations']} x FF+FB, {r['workers']} wk")
        elif r["kind"] == "evaluation":
            name = "one evaluation: 11 paths, dyn., QP"
        else:
            name = r["kind"].replace("_", " ") + f" (run {COLD_START_DURATION_S:g} s)"
        extra = ""
        if r["kind"] == "batch":
            extra = f"  {r['simulations_per_s']:.2f} sim/s, x{r['scaling_vs_1_worker']:.2f} vs 1 worker"
        lines.append(f"{name:<38} {r['wall_s_median']:>9.4f} {r['total_s_median']:>9.4f} "
                     f"{_fmt(r.get('simulated_s'), '6.2f'):>6} "
                     f"{_fmt(r['rhs_per_s'], '10.3g'):>10} {_fmt(r['us_per_rhs'], '8.2f'):>8} "
                     f"{_fmt(r.get('cpu_us_per_rhs'), '8.2f'):>8} "
                     f"{_fmt(r['paper_s'], '9.4g'):>9} {_fmt(r['paper_ratio'], '9.3g'):>9}  {r['status']}{extra}")
    lines.append("wall: integration; total: with set-up and post-processing; sim s: simulated time reached "
                 "(x paper per simulated second when a run stops early); us/RHS: wall per RHS, including the "
                 "controller; CPU us: CPU time per RHS, all threads; thr: threads (2: the feedforward computed "
                 "ahead on a second thread); cone: with the glenoid stability condition (the others without, as the "
                 "paper)")
    return "\n".join(lines)


def run_all(repeats: int = 3, quick: bool = False, progress=print) -> list[dict]:
    """Every row of the bench table."""
    rows = []
    for scenario in SCENARIOS:
        if quick and scenario in SINGLE_RUN:
            continue
        controller, step, arm = scenario
        for threads in THREADS:
            progress(f"timing {controller} at h = {step:g} s, {arm} arm, {threads} thread(s) ...")
            rows.append(simulation_row(controller, step, 1 if scenario in SINGLE_RUN else repeats, arm, threads))
    for controller, step in STABILITY_SCENARIOS:
        for threads in THREADS:
            progress(f"timing {controller} at h = {step:g} s with the stability cone, {threads} thread(s) ...")
            rows.append(simulation_row(controller, step, repeats, "default", threads, stability="cone"))
    progress("timing one evaluation (11 muscle paths, dynamics, one QP) ...")
    rows.append(evaluation_row(max(repeats, 5)))
    progress("timing cold start" + ("" if quick else " and first-ever compile (about a minute)") + " ...")
    rows += process_rows(repeats, compile_too=not quick)
    progress("timing batch throughput ...")
    rows += batch_rows()
    return rows


def main(args) -> int:
    if args.repeats < 1:
        raise SystemExit("glenosim bench: --repeats must be at least 1")
    rows = run_all(args.repeats, args.quick, progress=lambda m: print(m, file=sys.stderr))
    print(table(rows))
    if args.json:
        Path(args.json).write_text(json.dumps(rows, indent=1) + "\n")
    return 0
