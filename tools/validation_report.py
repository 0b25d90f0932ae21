"""Regenerate docs/validation.md and its figures: the GH joint force along the paper's motion, scapular-plane
elevation and forward flexion to 150 deg, with the glenoid stability condition off and on, next to in-vivo and
model values from the literature; and the rotator-cuff-deficiency cases of examples/cuff_deficiency.py.

    PYTHONPATH=src:examples python tools/validation_report.py [--docs docs]

Every number in the generated page comes from the runs made here (about 12 runs of a few seconds each).
"""

import argparse
import sys
from pathlib import Path

import numpy as np
from matplotlib.backends.backend_agg import FigureCanvasAgg
from matplotlib.figure import Figure

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT / "examples"))

from cuff_deficiency import CASES, run_cases
from glenosim import Settings, simulate
from glenosim.kinematics.rotations import humeral_elevation, humerus_rotation
from shoulder_cases import SAGITTAL_PLANE_DEG, SCAPULAR_PLANE_DEG, elevation_motion

ELEVATIONS_DEG = (30, 60, 90, 120, 150)
BERGMANN_PEAK_BW = 238.0  # % BW, highest in-vivo peak of the 6 patients (Bergmann et al. 2011, J Biomech 44:1543)
CHARLTON_ADL_BW = (23.0, 75.0)  # % BW, Newcastle model, ten activities of daily living (Charlton & Johnson 2006)


def elevation_of(result):
    """Humerothoracic elevation (deg) at every output time."""
    return np.degrees([humeral_elevation(humerus_rotation(q)) for q in result.q[:result.n_finite]])


def rising_samples(elevation):
    """Output times on the way up (elevation increasing, before the hold), to read values at an elevation."""
    peak = int(np.argmax(elevation))
    return np.arange(peak + 1)


def at_elevations(result):
    """(%BW, stability ratio, angle to the centre line deg) at ELEVATIONS_DEG on the way up."""
    elevation = elevation_of(result)
    up = rising_samples(elevation)
    rows = []
    for e in ELEVATIONS_DEG:
        if elevation[up].max() < e - 0.5:
            rows.append((e, None, None, None))
            continue
        i = up[int(np.argmin(np.abs(elevation[up] - e)))]
        rows.append((e, result.joint_force_bw[i], result.stability_ratio[i], np.degrees(result.joint_force_angle[i])))
    return rows


JUMP_M = 0.01  # a path length changing by more than this between output times (0.05 s of motion) is a jump


def path_jumps(result):
    """[(elevation deg, muscle, jump m)] where a muscle's path length jumps between consecutive output times."""
    elevation = elevation_of(result)
    change = np.abs(np.diff(result.muscle_length[:result.n_finite], axis=0))
    return [(elevation[i], result.muscle_names[j], change[i, j]) for i, j in zip(*np.nonzero(change > JUMP_M))]


def leaves_inside_above(result):
    """Elevation (deg) on the way up above which the force stays inside the cone."""
    elevation = elevation_of(result)
    up = rising_samples(elevation)
    outside = np.flatnonzero(result.stability_ratio[up] > 1.0)
    return elevation[up][outside[-1]] if outside.size else elevation[0]


def peak_bounds(result):
    """(time s, names of the lines at their F_max) at the joint-force peak of ``result``."""
    k = int(np.nanargmax(np.linalg.norm(result.joint_force_thorax[:result.n_finite], axis=1)))
    force = result.force_ff[k] + result.force_fb[k]
    at_max = [name for name, f, f_max in zip(result.muscle_names, force, result.muscle_force_max, strict=True)
              if f >= 0.999 * f_max]
    return float(result.time[k]), at_max


def rotation_arm_mm(model_name, q, line):
    """External-rotation moment arm -dL/dq (mm, about the humerus's long axis) of ``line`` at the coordinates
    ``q`` (rad) in each wrapping mode."""
    from glenosim.dynamics.forward import state_terms
    from glenosim.engine.system import build_system
    from glenosim.model.load import load_model
    from glenosim.motion.library import paper_motion

    motion, arms = paper_motion(), {}
    for wrapping in ("continuous", "source"):
        model = load_model(model_name).with_wrapping(wrapping)
        system = build_system(model, motion.knots, motion.coeffs)
        B = state_terms(system, np.array(q, dtype=float), np.zeros(3))[0].B
        arms[wrapping] = 1e3 * B[2, model.muscle_names.index(line)]
    return arms


def latissimus_sentence(arms):
    """What the latissimus line's external-rotation moment arms (mm, per wrapping mode) say against cadaver data,
    in which latissimus dorsi is an internal rotator throughout flexion (Ackland & Pandy 2011)."""
    text = (f"The latissimus line's external-rotation moment arm there is {arms['continuous']:+.1f} mm in the "
            f"default `continuous` wrapping and {arms['source']:+.1f} mm in `source`")
    if arms["continuous"] > 0 > arms["source"]:
        return (text + ": the shortest-path rule takes it round the other side of the humeral shaft, which makes "
                "it an external rotator against the cadaver data, so the load sharing can recruit it for the "
                "external rotation the other lines lack and balance its adduction with the deltoid and the cuff "
                "([wrapping.md](wrapping.md)).")
    return text + "."


def run(model, motion, stability, label):
    settings = Settings(stability=stability, threads=1, extra={"scenario": f"{label}, stability {stability}"})
    return simulate(model, motion, settings)


def figure(path, runs, title):
    fig = Figure(figsize=(10, 7), layout="constrained")
    top, bottom = fig.subplots(2, 1, sharex=True)
    for (label, result), colour in zip(runs.items(), ("tab:blue", "tab:orange", "tab:green", "tab:red")):
        elevation = elevation_of(result)
        up = rising_samples(elevation)
        top.plot(elevation[up], result.joint_force_bw[:result.n_finite][up], color=colour, label=label)
        bottom.plot(elevation[up], result.stability_ratio[:result.n_finite][up], color=colour, label=label)
    top.axhline(BERGMANN_PEAK_BW, color="grey", ls=":", label="highest in-vivo peak, Bergmann et al. 2011")
    top.set_ylabel("joint force (% body weight)")
    bottom.axhline(1.0, color="black", ls="--", lw=1.0, label="glenoid cone boundary")
    bottom.set_ylabel("stability ratio (< 1 inside)")
    bottom.set_xlabel("humerothoracic elevation (deg), on the way up")
    for ax in (top, bottom):
        ax.grid(alpha=0.3)
        ax.legend(fontsize=8)
    fig.suptitle(title)
    FigureCanvasAgg(fig)
    fig.savefig(path, dpi=110)


def fmt(value, spec):
    return "-" if value is None else format(value, spec)


def summary_row(label, result):
    s = result.summary()
    return (f"| {label} | {result.status} | {fmt(s['joint_force_peak_bw'], '.0f')} at "
            f"{fmt(s['joint_force_peak_time_s'], '.2f')} s | {fmt(s['joint_force_peak_reserve_free_bw'], '.0f')} | "
            f"{fmt(s['stability_ratio_peak'], '.2f')} | {100 * s['time_outside_cone_fraction']:.1f} % | "
            f"{max(s['reserve_peak_Nm'].values()):.3g} |")


def elevation_table(runs):
    lines = ["| elevation deg | " + " | ".join(f"{label}: % BW / ratio" for label in runs) + " |",
             "|---|" + "---|" * len(runs)]
    tables = {label: at_elevations(result) for label, result in runs.items()}
    for k, e in enumerate(ELEVATIONS_DEG):
        cells = []
        for label in runs:
            _, bw, ratio, _ = tables[label][k]
            cells.append("-" if bw is None else f"{bw:.0f} / {ratio:.2f}")
        lines.append(f"| {e} | " + " | ".join(cells) + " |")
    return "\n".join(lines), tables


def main():
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--docs", default=str(ROOT / "docs"))
    args = parser.parse_args()
    docs = Path(args.docs)
    (docs / "figures").mkdir(parents=True, exist_ok=True)

    paper = {}
    for model in ("default", "full"):
        for stability in ("off", "cone"):
            paper[f"paper motion, {model}, {stability}"] = run(model, None, stability, f"paper motion, {model}")
    motions = {"scapular-plane elevation": elevation_motion(SCAPULAR_PLANE_DEG),
               "forward flexion": elevation_motion(SAGITTAL_PLANE_DEG)}
    elevations = {f"{name}, {stability}": run("default", motion, stability, name)
                  for name, motion in motions.items() for stability in ("off", "cone")}
    figure(docs / "figures" / "validation_paper_motion.png",
           {k: v for k, v in paper.items()}, "Paper motion: GH joint force along the elevation")
    figure(docs / "figures" / "validation_elevations.png", elevations,
           "Elevation to 150 deg, default model: GH joint force")
    cuff = run_cases(Path("/tmp") / "glenosim-cuff-deficiency", write=False)
    page = render(paper, elevations, cuff)
    target = docs / "validation.md"
    kept = target.read_text() if target.is_file() else ""  # the moment-arm section is written by another tool
    if "\n## Moment arms" in kept:
        page = page.rstrip("\n") + "\n\n" + kept[kept.index("\n## Moment arms") + 1:]
    target.write_text(page)
    print(page)


def render(paper, elevations, cuff):
    head = "| run | status | peak joint force % BW (time) | peak without reserves % BW | peak stability ratio | " \
           "time outside cone | peak reserve N m |\n|---|---|---|---|---|---|---|"
    paper_rows = "\n".join(summary_row(label, r) for label, r in paper.items())
    elev_rows = "\n".join(summary_row(label, r) for label, r in elevations.items())
    paper_table, _ = elevation_table(paper)
    elev_table, elev_values = elevation_table(elevations)
    flex_off = elev_values["forward flexion, off"]
    flex_cone = elev_values["forward flexion, cone"]
    cuff_lines = [("| case | stability | status | deltoid peak N | joint force peak % BW | without reserves % BW | "
                   "peak stability ratio | time outside cone | peak reserve N m |"), "|" + "---|" * 9]
    for (label, stability), r in cuff.items():
        cuff_lines.append(
            f"| {label} | {stability} | {r['status']} | {r['deltoid_peak_N']:.0f} | "
            f"{fmt(r['joint_force_peak_bw'], '.0f')} | "
            f"{fmt(r['joint_force_peak_reserve_free_bw'], '.0f')} | {fmt(r['stability_ratio_peak'], '.2f')} | "
            f"{r['time_outside_cone_percent']:.1f} % | {r['reserve_peak_Nm']:.3g} |")
    intact_off, intact_cone = cuff[("intact", "off")], cuff[("intact", "cone")]
    no_supra_off = cuff[(CASES[1][0], "off")]
    worst_off, worst_cone = cuff[(CASES[-1][0], "off")], cuff[(CASES[-1][0], "cone")]
    scap_off, scap_cone = elev_values["scapular-plane elevation, off"], elev_values["scapular-plane elevation, cone"]
    low = [row[1] for table in (scap_off, flex_off, scap_cone, flex_cone) for row in table[:2]]
    flex_summary = elevations["forward flexion, cone"].summary()
    reserve_coordinate = max(flex_summary["reserve_peak_Nm"], key=flex_summary["reserve_peak_Nm"].get)
    jumps = path_jumps(elevations["forward flexion, off"])
    jump_text = ("; ".join(f"{name} by {100 * size:.1f} cm at {e:.0f} deg" for e, name, size in jumps)
                 if jumps else "none")
    glenoid30 = elevations["scapular-plane elevation, off"].joint_force_glenoid[
        rising_samples(elevation_of(elevations["scapular-plane elevation, off"]))][
        int(np.argmin(np.abs(elevation_of(elevations["scapular-plane elevation, off"])[
            rising_samples(elevation_of(elevations["scapular-plane elevation, off"]))] - 30)))]
    shear = ("superior" if glenoid30[2] > 0 else "inferior") if abs(glenoid30[2]) >= abs(glenoid30[1]) else (
        "anterior" if glenoid30[1] > 0 else "posterior")
    inside_above = leaves_inside_above(elevations["scapular-plane elevation, off"])
    flexion = elevations["forward flexion, off"]
    peak_time, at_max = peak_bounds(flexion)
    lat = rotation_arm_mm("default", flexion.q[int(np.searchsorted(flexion.time, peak_time))], "LAT_DORSI_LUMB")
    return TEMPLATE.format(
        paper_summary=head + "\n" + paper_rows, paper_table=paper_table,
        elev_summary=head + "\n" + elev_rows, elev_table=elev_table, cuff_table="\n".join(cuff_lines),
        low_min=f"{min(low):.0f}", low_max=f"{max(low):.0f}",
        low_verdict=("the size agrees" if CHARLTON_ADL_BW[0] <= min(low) and max(low) <= CHARLTON_ADL_BW[1]
                     else "the size agrees in part"),
        within="within" if CHARLTON_ADL_BW[0] <= min(low) and max(low) <= CHARLTON_ADL_BW[1] else "partly above",
        high_verdict=("does not keep rising" if scap_cone[4][1] < max(scap_cone[2][1], scap_cone[3][1])
                      and flex_cone[4][1] < max(flex_cone[2][1], flex_cone[3][1]) else "also rises"),
        scap30_off=fmt(scap_off[0][1], ".0f"), scap30_cone=fmt(scap_cone[0][1], ".0f"),
        scap30_ratio=fmt(scap_off[0][2], ".2f"),
        scap90=fmt(scap_cone[2][1], ".0f"), scap120=fmt(scap_cone[3][1], ".0f"), scap150=fmt(scap_cone[4][1], ".0f"),
        flex90=fmt(flex_cone[2][1], ".0f"), flex120=fmt(flex_cone[3][1], ".0f"), flex150=fmt(flex_cone[4][1], ".0f"),
        flex_peak=fmt(flex_summary["joint_force_peak_bw"], ".0f"),
        flex_free=fmt(flex_summary["joint_force_peak_reserve_free_bw"], ".0f"),
        flex_reserve=f"{max(flex_summary['reserve_peak_Nm'].values()):.2g}",
        reserve_coordinate=reserve_coordinate.replace("_", " "), jump_text=jump_text, shear=shear,
        inside_above=f"{inside_above:.0f}",
        delt_intact=f"{intact_off['deltoid_peak_N']:.0f}", delt_no_supra=f"{no_supra_off['deltoid_peak_N']:.0f}",
        delt_worst=f"{worst_off['deltoid_peak_N']:.0f}",
        jf_intact=fmt(intact_off["joint_force_peak_bw"], ".0f"), jf_worst=fmt(worst_off["joint_force_peak_bw"], ".0f"),
        out_intact_off=f"{intact_off['time_outside_cone_percent']:.0f}",
        out_worst_off=f"{worst_off['time_outside_cone_percent']:.0f}",
        ratio_intact_off=fmt(intact_off["stability_ratio_peak"], ".2f"),
        ratio_worst_off=fmt(worst_off["stability_ratio_peak"], ".2f"),
        res_intact_cone=f"{intact_cone['reserve_peak_Nm']:.3g}", res_worst_cone=f"{worst_cone['reserve_peak_Nm']:.3g}",
        out_worst_cone=f"{worst_cone['time_outside_cone_percent']:.1f}", status_worst_cone=worst_cone["status"],
        peak_time=f"{peak_time:.2f}", at_max=", ".join(at_max) or "no line",
        lat_sentence=latissimus_sentence(lat),
        bergmann=f"{BERGMANN_PEAK_BW:.0f}", charlton_lo=f"{CHARLTON_ADL_BW[0]:.0f}",
        charlton_hi=f"{CHARLTON_ADL_BW[1]:.0f}",
    )


TEMPLATE = """# Validation: the glenohumeral joint force

Generated by `tools/validation_report.py` (rerun it after any change to the dynamics, the model or the load
sharing; every number below comes from those runs).  Joint force: the force of the humerus on the glenoid, in
percent of body weight (BW, the model's 70 kg); stability ratio: its angle to the glenoid centre line over the
stability cone's half-angle in that direction (below 1 inside the cone, data set half-angles 29.7 and 36.7 deg).
`off`: load sharing without the stability condition (the seed paper); `cone`: with it (the default of
`glenosim run`).  Controller FF+FB, RKF45 at 0.01 s, one thread.

## References

- Bergmann G. et al. (2011), In vivo gleno-humeral joint loads during forward flexion and abduction, J Biomech
  44:1543-1552: instrumented implants in 6 patients, straight arm; forces up to {bergmann} % BW; below 90 deg of
  elevation the forces agreed with many model-based calculations, above it the measured loads still rose where
  models' fell; the force direction relative to the humerus stayed nearly constant.
- Charlton I.W., Johnson G.R. (2006), A model for the prediction of the forces at the glenohumeral joint,
  Proc IMechE H 220:801-812 (Newcastle shoulder model): {charlton_lo}-{charlton_hi} % BW over ten activities of
  daily living.
- Sarshari E. et al. (2021), Sci Rep 11:20806 (the seed laboratory's model, with the stability cone): abduction in
  the scapular plane, joint force within 13 % of in-vivo values.
- Terrier A. et al. (2007), Clin Biomech 22:645: supraspinatus deficiency during abduction, the scenario of the
  last section.

## Paper motion (150 deg elevation in the 70 deg plane, 7.2 s)

{paper_summary}

Along the elevation (on the way up):

{paper_table}

![paper motion](figures/validation_paper_motion.png)

## Elevation to 150 deg: scapular plane (30 deg) and forward flexion (90 deg plane)

The model's coordinates lock with the shaft straight lateral, so frontal-plane abduction through 90 deg cannot
be simulated; the scapular plane is the closest plane they allow and the plane of the data set's girdle motion.
Minimum-jerk elevation from 5 to 150 deg in 6 s, then held 1 s (`examples/shoulder_cases.py`).

{elev_summary}

{elev_table}

![elevations](figures/validation_elevations.png)

## What agrees, what does not, and why

- Below 90 deg {low_verdict}.  At 30 and 60 deg of elevation the joint force is {low_min}-{low_max} % BW over
  both motions and both settings, {within} the {charlton_lo}-{charlton_hi} % BW of the Newcastle model's
  activities of daily living and below the in-vivo peaks; Bergmann et al. found the in-vivo forces below 90 deg
  in agreement with model values.
- Without the condition the direction is not that of a stable joint.  Up to {inside_above} deg of scapular-plane
  elevation (and over a similar range in the other motions) the load sharing without it sends the force out of the
  glenoid cone (scapular plane at 30 deg: stability ratio
  {scap30_ratio}, the force's largest shear component {shear}): squared stresses are cheapest with the deltoid
  lifting and little cuff.  With the condition the cuff presses the head into the glenoid and the force grows
  (scapular plane at 30 deg: {scap30_off} -> {scap30_cone} % BW) but stays inside.  Above {inside_above} deg the
  unconstrained force is already inside the cone, and the condition changes nothing there.
- Above 90 deg the in-vivo force still rises (up to {bergmann} % BW in Bergmann's patients); here it
  {high_verdict}: scapular plane {scap90}, {scap120}, {scap150} % BW and forward flexion {flex90}, {flex120},
  {flex150} % BW at 90, 120, 150 deg (with the condition).  The forward-flexion peak ({flex_peak} % BW;
  {flex_free} % BW over the samples without reserves) lies in the range where the muscles cannot produce the
  {reserve_coordinate} torque (reserves up to {flex_reserve} N m): there the load sharing drives single muscles
  to their bounds.  At the peak (forward flexion without the condition, {peak_time} s) the lines at their F_max
  are: {at_max}.  {lat_sentence}
  Likely reasons, in the model, why the force does not rise like the in-vivo one: (1) only the GH-spanning lines act
  on the humerus, so no biceps or triceps adds compression along the shaft; (2) the girdle follows a fixed rhythm and
  scapular muscles are not
  modelled; (3) the arm's elbow is fixed at 28 deg of flexion (Bergmann's patients held the arm straight), which
  shortens the lever of the forearm's weight; (4) squared stresses favour the muscles with the longest moment
  arms, which need the fewest newtons.
- The force jumps where a muscle path's length jumps between output times (forward flexion: {jump_text}): the
  wrapping rule of the source changes branch there, an artefact of the path, not physics.

## Rotator-cuff deficiency (after Terrier et al. 2007)

Terrier et al. removed the supraspinatus from a finite-element model of abduction in the scapular plane.  Here
the same muscle removal (not their contact model): scapular-plane elevation to 150 deg with the default model
intact, without SUPRA, and without SUPRA and INFRA (`examples/cuff_deficiency.py`).

{cuff_table}

- Deltoid compensation: the summed deltoid peak rises from {delt_intact} N (intact) to {delt_no_supra} N without
  SUPRA and {delt_worst} N without SUPRA and INFRA; the peak joint force from {jf_intact} to {jf_worst} % BW.
- Joint-force direction without the condition: outside the cone {out_intact_off} % of the time intact (peak ratio
  {ratio_intact_off}) and {out_worst_off} % without SUPRA and INFRA (peak ratio {ratio_worst_off}).
- With the condition the remaining muscles hold the head in the glenoid: peak reserve {res_intact_cone} N m
  intact and {res_worst_cone} N m without SUPRA and INFRA, the force outside the cone {out_worst_cone} % of the
  time (status `{status_worst_cone}`).  Where the muscles left cannot keep the force in the cone even with
  reserves, the run reports `unstable` at those times (`tests/physics/test_stability_runs.py` checks this on an
  arm with 2 N muscles).
"""


if __name__ == "__main__":
    main()
