"""``glenosim reproduce``: the seed paper's experiments, with the paper's numbers beside ours.

Scenarios (paper, Results): feedforward only at steps 1e-5, 1e-4 and 1e-2 s (Fig. 2) and feedforward + feedback
at 0.01 and 0.1 s (Fig. 3), all on the paper's motion with fixed-step Runge-Kutta-Fehlberg 4(5).  The paper's
"stepsize" is run in both readings: the controller evaluated at every Runge-Kutta stage (``continuous``) and the
whole controller evaluated once per step and held over it (``zoh``).  Each runs on two arms:

- ``default``: the default model (rigid arm of 3.51 kg with its inertia from segment data);
- ``source``: the same model with the arm the source code used, the data set's stored DYDATA segment (3.67 kg,
  COM at mid-humerus, inertia 1.996/1.996/0.309 taken as kg m^2: about 100 times a real arm's).

The open-loop linearization along the motion (``open_loop_growth``) explains the feedforward drift.
"""

import json
import time as wallclock
from pathlib import Path

import numpy as np

PAPER_FF_1E5_S = 6.5 * 3600.0  # s, "6.5 [hrs] of CPU time"
PAPER_FFFB_001_S = 135.0  # s, FF+FB at 0.01 s, "roughly the same computational effort" as FF at 0.01 s
PAPER_RATIO_FF1E4_OVER_FFFB01 = 393.0
# The paper gives no time for FF at 1e-4 s; with a cost proportional to the number of steps it is a tenth of
# the 1e-5 s run, and FF+FB at 0.1 s is then 393 times less than that.
PAPER_FF_1E4_DERIVED_S = PAPER_FF_1E5_S / 10.0
PAPER_FFFB_01_DERIVED_S = PAPER_FF_1E4_DERIVED_S / PAPER_RATIO_FF1E4_OVER_FFFB01

ARMS = ("source", "default")
FF_STEPS = (1e-5, 1e-4, 1e-2)
FFFB_STEPS = (1e-2, 1e-1)
MODES = ("continuous", "zoh")
QUICK_SKIP_STEP = 1e-5


def paper_time(controller: str, step: float) -> tuple[float | None, str]:
    """The paper's CPU time for a scenario (s) and where it comes from."""
    if controller == "ff" and step == 1e-5:
        return PAPER_FF_1E5_S, "stated: 6.5 h"
    if controller == "ff" and step == 1e-4:
        return PAPER_FF_1E4_DERIVED_S, "derived: 6.5 h / 10 (cost proportional to steps)"
    if controller == "ff" and step == 1e-2:
        return PAPER_FFFB_001_S, "stated as roughly the FF+FB 0.01 s effort (135 s)"
    if controller == "ff+fb" and step == 1e-2:
        return PAPER_FFFB_001_S, "stated: 135 s"
    if controller == "ff+fb" and step == 1e-1:
        return PAPER_FFFB_01_DERIVED_S, "derived: FF 1e-4 s time / 393"
    return None, ""


STABILITY_SCENARIOS = tuple((arm, "ff+fb", 1e-2, "continuous") for arm in ARMS)
"""(arm, controller, step, mode) run again with the glenoid stability condition, after the paper's scenarios."""


def scenarios(quick: bool = False):
    """(arm, controller, step, mode) in the order they are run."""
    out = []
    for arm in ARMS:
        for step in FF_STEPS:
            if quick and step == QUICK_SKIP_STEP:
                continue
            out += [(arm, "ff", step, mode) for mode in MODES]
        for step in FFFB_STEPS:
            out += [(arm, "ff+fb", step, mode) for mode in MODES]
    return out


def source_arm_model(model):
    """``model`` with the arm the source code used: the data set's stored lumped segment (DYDATA_VHP).

    Mass 3.67 kg at mid-humerus (0, 0, -0.157) m, inertia about the COM diag(1.996, 1.996, 0.309) read as
    kg m^2, as the source's code does (its comment sums upper-arm, forearm and hand values without the
    parallel-axis theorem; as kg m^2 they are about 100 times a real arm's).
    """
    import dataclasses

    from glenosim.model.spec import Arm

    arm = Arm(3.67, np.array([0.0, 0.0, -0.1570247]), np.diag([1.996, 1.996, 0.309]), model.arm.load_point,
              "stored DYDATA_VHP humerus segment, inertia as the source code uses it")
    return dataclasses.replace(model, arm=arm, name=f"{model.name} (source-code arm)")


def run_scenario(model, controller: str, step: float, mode: str, duration: float | None, stability: str = "off"):
    """One scenario's Result (the whole controller held over each step in ``zoh`` mode); ``stability`` ``off``
    as the paper, ``cone`` with the glenoid stability condition."""
    from glenosim.simulation.settings import Settings
    from glenosim.simulation.simulate import simulate

    settings = Settings(controller=controller, step=step, hold="all" if mode == "zoh" else None,
                        sample_period=step if mode == "zoh" else None, duration=duration,
                        output_step=max(step, 0.01), stability=stability,
                        extra={"scenario": f"{controller} step {step:g} s {mode}"
                               + (", stability cone" if stability == "cone" else "")})
    return simulate(model, None, settings)


def table_row(result, arm: str, controller: str, step: float, mode: str, wall: float, stability: str = "off") -> dict:
    """The reproduction table's row for one scenario (degrees, seconds)."""
    s = result.summary()
    paper_s, paper_note = paper_time(controller, step)
    err = np.degrees(np.abs(result.tracking_error)) if result.n_finite else np.zeros((0, 3))
    row = {
        "arm": arm, "controller": controller, "step_s": step, "mode": mode, "stability": stability,
        "status": result.status,
        "t_reached_s": float(result.time[result.n_finite - 1]) if result.n_finite else 0.0,
        "max_error_deg": float(err.max()) if err.size else None,
    }
    for name in result.coordinate_names:
        row[f"max_error_{name}_deg"] = s["tracking_error_max_deg"][name]
        row[f"rms_error_{name}_deg"] = s["tracking_error_rms_deg"][name]
    row.update({
        "time_error_exceeds_1deg_s": s["time_error_exceeds_1deg_s"],
        "stability_ratio_peak": s["stability_ratio_peak"],
        "time_outside_cone_fraction": s["time_outside_cone_fraction"],
        "joint_force_peak_bw": s["joint_force_peak_bw"],
        "rhs_calls": result.counters["rhs_calls"], "qp_calls": result.counters["qp_calls"],
        "wall_s": wall, "paper_s": paper_s, "paper_note": paper_note,
        "paper_over_glenosim": paper_s / wall if paper_s else None,
    })
    return row


def open_loop_growth(model, times):
    """Largest real part (1/s) of the eigenvalues of the open-loop linearization along the paper's motion.

    At each time the feedforward forces of the desired state are frozen and the plant's Jacobian d(xdot)/dx
    is taken by central differences; a positive real eigenvalue is the rate at which a small error grows.
    """
    from glenosim.engine.controller import controller
    from glenosim.engine.plant import plant
    from glenosim.engine.system import build_system, new_workspace
    from glenosim.motion.library import paper_motion

    reference = paper_motion()
    system = build_system(model, reference.knots, reference.coeffs, controller="ff")
    params = (system, new_workspace(system))
    h = 1e-6
    growth = np.empty(len(times))
    for k, t in enumerate(times):
        q, qd, _ = reference(t)
        x = np.concatenate([q, qd])
        u = controller(t, x, params)
        A = np.empty((6, 6))
        for i in range(6):
            dx = np.zeros(6)
            dx[i] = h
            A[:, i] = (plant(t, x + dx, u, params) - plant(t, x - dx, u, params)) / (2 * h)
        growth[k] = np.linalg.eigvals(A).real.max()
    return growth


def run_reproduction(out_dir, *, quick: bool = False, duration: float | None = None, overwrite: bool = False,
                     progress: bool = True):
    """Run every scenario, write the table (CSV, Markdown), figures and summary; return the table rows."""
    from tqdm import tqdm

    from glenosim.errors import InputError
    from glenosim.io.atomic import atomic_write_text
    from glenosim.model.load import load_model
    from glenosim.plotting.reproduction import plot_figure, plot_growth

    out = Path(out_dir)
    own = ("reproduction.csv", "reproduction.md", "reproduction.json", "open_loop_growth.png") + tuple(
        f"{fig}{arm}{mode}.png" for fig in ("figure2", "figure3") for arm in ("", "_default") for mode in ("", "_zoh"))
    present = [n for n in own if (out / n).exists()]
    if present and not overwrite:
        raise InputError(f"--out {out}", "a folder without reproduction results, or --overwrite",
                         f"files of an earlier run: {', '.join(present)}")
    out.mkdir(parents=True, exist_ok=True)
    default = load_model("default")
    models = {"default": default, "source": source_arm_model(default)}
    rows, results = [], {}
    bar = tqdm(scenarios(quick), desc="reproduce", unit="scenario", disable=not progress)
    for arm, controller, step, mode in bar:
        bar.set_postfix_str(f"{arm} arm, {controller} {step:g} s {mode}")
        start = wallclock.perf_counter()
        result = run_scenario(models[arm], controller, step, mode, duration)
        wall = wallclock.perf_counter() - start
        rows.append(table_row(result, arm, controller, step, mode, wall))
        results[(arm, controller, step, mode)] = result
    for arm, controller, step, mode in STABILITY_SCENARIOS:  # beside the paper's: with the stability condition
        start = wallclock.perf_counter()
        result = run_scenario(models[arm], controller, step, mode, duration, stability="cone")
        rows.append(table_row(result, arm, controller, step, mode, wallclock.perf_counter() - start, "cone"))
    growth_t = np.linspace(0.0, duration or 7.2, 145)
    growth = {arm: open_loop_growth(models[arm], growth_t) for arm in ARMS}

    columns = list(rows[0])
    csv_lines = [",".join(columns)] + [",".join("" if r[c] is None else str(r[c]) for c in columns) for r in rows]
    atomic_write_text(out / "reproduction.csv", "\n".join(csv_lines) + "\n")
    claims = {arm: headline_claims([r for r in rows if r["arm"] == arm and r["stability"] == "off"]) for arm in ARMS}
    amplification = {arm: float(np.trapezoid(np.maximum(g, 0.0), growth_t) / np.log(10)) for arm, g in growth.items()}
    atomic_write_text(out / "reproduction.md", report(rows, growth, amplification, duration))
    summary = {"rows": rows, "claims": claims, "open_loop_growth_per_s": {
        "time_s": growth_t.tolist(), **{arm: g.tolist() for arm, g in growth.items()}},
        "open_loop_amplification_log10": amplification}
    atomic_write_text(out / "reproduction.json", json.dumps(summary, indent=2) + "\n")
    for arm in ARMS:
        for mode in MODES:
            suffix = ("" if arm == "source" else "_default") + ("" if mode == "continuous" else "_zoh")
            for fig, controller, title in (("figure2", "ff", "Feedforward only (paper Fig. 2)"),
                                           ("figure3", "ff+fb", "Feedforward + feedback (paper Fig. 3)")):
                picked = [results[k] for k in results if k[0] == arm and k[1] == controller and k[3] == mode]
                plot_figure(out / f"{fig}{suffix}.png", picked, f"{title}, {arm} arm", mode)
    plot_growth(out / "open_loop_growth.png", growth_t, growth)
    return rows, claims


def headline_claims(rows) -> dict:
    """The paper's two headline claims as measured numbers, per control mode."""
    by = {(r["controller"], r["step_s"], r["mode"]): r for r in rows}
    claims = {}
    for mode in MODES:
        ff, fb = by.get(("ff", 1e-2, mode)), by.get(("ff+fb", 1e-2, mode))
        if ff and fb:
            claims[f"ff+fb_vs_ff_at_0.01_{mode}"] = {
                "error_ratio_ff_over_ff+fb": ff["max_error_deg"] / max(fb["max_error_deg"], 1e-300),
                "wall_ratio_ff+fb_over_ff": fb["wall_s"] / ff["wall_s"],
                "ff_status": ff["status"], "ff_t_reached_s": ff["t_reached_s"],
            }
        ff4, fb1 = by.get(("ff", 1e-4, mode)), by.get(("ff+fb", 1e-1, mode))
        if ff4 and fb1:
            claims[f"ff+fb_0.1_vs_ff_1e-4_{mode}"] = {
                "wall_ratio_ff_over_ff+fb": ff4["wall_s"] / fb1["wall_s"],
                "rhs_ratio_ff_over_ff+fb": ff4["rhs_calls"] / fb1["rhs_calls"],
                "qp_ratio_ff_over_ff+fb": ff4["qp_calls"] / fb1["qp_calls"],
                "paper_ratio": PAPER_RATIO_FF1E4_OVER_FFFB01,
                "max_error_deg_ff_1e-4": ff4["max_error_deg"], "max_error_deg_ff+fb_0.1": fb1["max_error_deg"],
                "ff_1e-4_status": ff4["status"], "ff+fb_0.1_status": fb1["status"],
            }
    return claims


def markdown_table(rows) -> str:
    header = ["arm", "controller", "step s", "mode", "stability", "status", "max error deg (flex/abd/rot)",
              "RMS error deg", "first > 1 deg s", "peak joint force % BW", "time outside cone", "RHS", "QP", "wall s",
              "paper s", "paper / glenosim"]
    lines = ["| " + " | ".join(header) + " |", "|" + "---|" * len(header)]

    def f(v, fmt):
        return "-" if v is None else format(v, fmt)

    for r in rows:
        maxes = "/".join(f(r[k], ".3g") for k in r if k.startswith("max_error_") and k != "max_error_deg")
        rms = "/".join(f(r[k], ".3g") for k in r if k.startswith("rms_error_"))
        status = r["status"] if r["status"] != "diverged" else f"diverged at {r['t_reached_s']:.2f} s"
        lines.append("| " + " | ".join([
            r["arm"], r["controller"], f"{r['step_s']:g}", r["mode"], r["stability"], status, maxes, rms,
            f(r["time_error_exceeds_1deg_s"], ".2f"), f(r["joint_force_peak_bw"], ".0f"),
            f(r["time_outside_cone_fraction"] and 100 * r["time_outside_cone_fraction"], ".1f") + " %",
            str(r["rhs_calls"]), str(r["qp_calls"]),
            f(r["wall_s"], ".3g"), f(r["paper_s"], ".4g"), f(r["paper_over_glenosim"], ".3g"),
        ]) + " |")
    return "\n".join(lines)


def add_arguments(parser) -> None:
    """Command-line arguments of ``glenosim reproduce``."""
    parser.description = ("Rerun the seed paper's experiments: feedforward only at 1e-5, 1e-4 and 0.01 s steps "
                          "(Fig. 2) and feedforward + feedback at 0.01 and 0.1 s (Fig. 3), each with the controller "
                          "at every stage and held over each step, on the default arm and the source code's arm.  "
                          "Writes "
                          "reproduction.md (the table, what its columns mean, and why the results look as they "
                          "do, from this run's numbers), reproduction.csv, reproduction.json and the figures.")
    parser.add_argument("--out", default="glenosim-reproduction", help="output folder (default: %(default)s)")
    parser.add_argument("--quick", action="store_true", help="skip the 1e-5 s feedforward runs")
    parser.add_argument("--duration", type=float, default=None,
                        help="simulate only the first DURATION s of the motion (default: all 7.2 s)")
    parser.add_argument("--overwrite", action="store_true", help="replace an earlier reproduction in --out")


def _scenario_words(row) -> str:
    return f"{row['controller']} {row['step_s']:g} s {row['mode']}"


def report(rows, growth, amplification, duration) -> str:
    """reproduction.md: what was run, the table, what its columns mean, and why the results look as they do,
    with this run's own numbers (open-loop growth, which scenarios diverged)."""
    span = f"the first {duration:g} s of" if duration else "all 7.2 s of"
    lines = [
        "# glenosim reproduce: the seed paper's experiments",
        "",
        f"Runs {span} the paper's motion (minimum jerk from rest to 150 deg of elevation in the 70 deg plane with "
        "35 deg of external rotation) with fixed-step Runge-Kutta-Fehlberg 4(5): feedforward only (paper Fig. 2) "
        "and feedforward + feedback linearization with lambda = 10/s (Fig. 3).",
        "",
        "- mode `continuous`: the controller evaluated at every Runge-Kutta stage; `zoh`: evaluated once per "
        "step and held over it (the two readings of the paper's \"stepsize\").",
        "- arm `default`: the default model's arm (3.51 kg, inertia from segment data); `source`: the arm the "
        "source code uses (3.67 kg, stored inertia read as kg m^2, about 100 times a real arm's).",
        "- columns: the largest and RMS tracking error per coordinate (flexion/abduction/external rotation, deg), "
        "the first time an error exceeds 1 deg, right-hand-side and QP evaluations, the wall time of this run, "
        "the paper's CPU time (stated or derived, see `paper_note` in reproduction.csv) and their ratio.",
        "",
        markdown_table(rows),
        "",
        "## Why",
        "",
    ]
    for arm in ARMS:
        peak = float(np.max(growth[arm]))
        diverged = ", ".join(_scenario_words(r) + f" at {r['t_reached_s']:.2f} s" for r in rows
                             if r["arm"] == arm and r["status"] == "diverged")
        ff_ok = ", ".join(_scenario_words(r) for r in rows
                          if r["arm"] == arm and r["controller"] == "ff" and r["status"] != "diverged")
        lines.append(
            f"- {arm} arm: under frozen feedforward forces the arm's largest open-loop growth rate along the motion "
            f"is {peak:.3g}/s (positive: unstable), which amplifies a small error by a factor 10^"
            f"{amplification[arm]:.3g} over the simulated span (open_loop_growth.png); diverged: "
            + (diverged or "none")
            + "; feedforward only reached the end in: " + (ff_ok or "none") + ".")
    lines += [
        "- Feedback linearization corrects the drift wherever the controller runs at every stage; held over a "
        "0.1 s step the PD feedback can lag the instability (docs/reproduction.md and README's `--feedback lqr`).",
        "",
        "Figures: figure2*.png (feedforward only), figure3*.png (feedforward + feedback), `_default` for the "
        "default arm, `_zoh` for the held controller; reproduction.json holds the table, the paper's two headline "
        "claims as measured ratios and the growth rates.",
    ]
    return "\n".join(lines) + "\n"


def main(args) -> int:
    rows, claims = run_reproduction(args.out, quick=args.quick, duration=args.duration, overwrite=args.overwrite)
    print(markdown_table(rows))
    for arm, arm_claims in claims.items():
        for name, values in arm_claims.items():
            print(f"{arm} arm, {name}: " + ", ".join(f"{k} {v:.4g}" if isinstance(v, float) else f"{k} {v}"
                                                     for k, v in values.items()))
    print(f"wrote the table, figures and reproduction.json to {args.out}/")
    return 0
