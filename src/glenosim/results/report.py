"""Plain-text tables for people: the model summary (and later run summaries)."""

import numpy as np

from glenosim.model.spec import Model


def _table(header: list[str], rows: list[list[str]]) -> str:
    widths = [max(len(h), *(len(r[i]) for r in rows)) for i, h in enumerate(header)]
    line = "  ".join(h.ljust(w) for h, w in zip(header, widths))
    out = [line, "  ".join("-" * w for w in widths)]
    out += ["  ".join(c.ljust(w) for c, w in zip(r, widths)) for r in rows]
    return "\n".join(out)


def model_table(model: Model) -> str:
    """Bodies, arm inertia, rhythm and one row per muscle (units in the column headers)."""
    lines = [f"model {model.name}: {model.description}", f"file {model.path} (sha256 {model.sha256[:12]})",
             f"source: {model.source.get('credit', 'not stated')}", ""]
    body_rows = [[b.name, b.parent or "-", b.joint or "-", ", ".join(b.landmarks)] for b in model.bodies.values()]
    lines += [_table(["body", "parent", "joint", "landmarks"], body_rows), ""]
    arm = model.arm
    lines += [
        f"arm: {arm.mass:.3f} kg, COM {np.round(arm.com * 1000, 1).tolist()} mm (humerus frame), principal inertia "
        f"{np.round(np.linalg.eigvalsh(arm.inertia_com), 4).tolist()} kg m^2 about the COM",
        f"GH centre: {model.gh_centre.replace('_', ' ')}; rhythm: {model.rhythm.kind}, girdle moves up to "
        f"{np.degrees(model.rhythm.max_elevation):.0f} deg of elevation; body mass {model.body_mass:.1f} kg",
        f"girdle formulation: {model.girdle} (see docs/girdle.md); wrapping: {model.wrapping_label} "
        "(see docs/wrapping.md)",
        "",
    ]
    rows = []
    for m in model.muscles:
        via = "+".join(k for k, p in (("A", m.via_a), ("B", m.via_b)) if p is not None) or "-"
        if m.obstacle is None:
            obstacle = "-"
        else:
            obstacle = ", ".join(f"{m.obstacle.kind.replace('_', ' ')} on {p.body} r={p.radius * 1000:+.1f} mm"
                                 if i == 0 else f"{p.body} r={p.radius * 1000:+.1f} mm"
                                 for i, p in enumerate(m.obstacle.parts))
        rows.append([m.name, m.origin.body, m.insertion.body, via, obstacle, f"{m.pcsa * 1e4:.2f}",
                     f"{m.max_force:.1f}"])
    lines.append(_table(["muscle", "origin", "insertion", "via", "obstacle (signed radius)", "PCSA cm^2", "F_max N"],
                        rows))
    return "\n".join(lines)


CONTROLLER_WORDS = {"ff": "FF", "ff+fb": "FF+FB", "ff+fb-single": "FF+FB (one QP)"}


def run_label(result) -> str:
    """The run in a few words: controller and feedback law, sampling, integrator and step, load, model.

    E.g. ``FF+FB, PD lambda 10/s, every stage, RKF45 h 0.01 s; model default`` or ``FF+FB, LQR, feedback held
    Ts 0.1 s, RKF45 h 0.01 s; model default``.  A ``scenario`` setting, when given, replaces the settings part.
    """
    settings = result.settings
    model = result.provenance.get("model_label") or result.provenance.get("model_name")
    given = settings.get("scenario")
    if isinstance(given, str) and given:
        parts = [given]
    else:
        controller = settings.get("controller")
        parts = [CONTROLLER_WORDS.get(controller, str(controller))]
        if controller != "ff" and settings.get("feedback"):
            law = settings["feedback"]
            parts.append(f"PD lambda {settings.get('gain', 0):g}/s" if law == "pd" else law.upper())
        ts = settings.get("sample_period")
        if ts is None:
            parts.append("every stage")
        elif settings.get("hold") == "all":
            parts.append(f"controller held Ts {ts:g} s")
        else:
            parts.append(f"feedback held Ts {ts:g} s")
        integrator = str(settings.get("integrator", "")).upper()
        if settings.get("step") is not None:
            parts.append(f"{integrator} h {settings['step']:g} s")
        elif settings.get("rtol") is not None:
            parts.append(f"{integrator} rtol {settings['rtol']:g}")
        if settings.get("girdle") == "constrained":
            parts.append("constrained girdle")
        if settings.get("hand_load"):
            parts.append(f"hand load {settings['hand_load']:g} kg")
    return ", ".join(parts) + (f"; model {model}" if model else "")


def _number_text(value, spec: str) -> str:
    return "-" if value is None else format(value, spec)


def run_table(result) -> str:
    """Printed summary of a run (a :class:`glenosim.results.result.Result`), from its ``summary()``.

    The status comes first, in capitals, when it is not ``ok``; then tracking error per coordinate (RMS and max,
    deg) with reserve torques (peak and RMS, N m), peak muscle forces (N), the peak joint force (N and % body
    weight) with its largest angle to the glenoid centre line (deg), the counters and the wall time.
    """
    s = result.summary()
    lines = []
    if s["status"] != "ok":
        lines += [f"*** STATUS {s['status'].upper()} ***" + (f"  {s['message']}" if s["message"] else "")]
        if s["n_samples_finite"] < s["n_samples"]:
            end = _number_text(s["time_end_s"], ".4g")
            lines += [f"    finite results up to t = {end} s ({s['n_samples_finite']} of {s['n_samples']} samples)"]
        lines += [""]
    span = f"t = {_number_text(s['time_start_s'], '.4g')} .. {_number_text(s['time_end_s'], '.4g')} s"
    lines += [f"run: {run_label(result)}",
              f"status {s['status']}; {span}, {s['n_samples']} samples", ""]
    coordinate_rows = [[name.replace("_", " "), _number_text(s["tracking_error_rms_deg"][name], ".3g"),
                        _number_text(s["tracking_error_max_deg"][name], ".3g"),
                        _number_text(s["reserve_peak_Nm"][name], ".3g"), _number_text(s["reserve_rms_Nm"][name], ".3g")]
                       for name in s["coordinate_names"]]
    lines += [_table(["coordinate", "RMS error deg", "max error deg", "reserve peak N m", "reserve RMS N m"],
                     coordinate_rows)]
    first = s["time_error_exceeds_1deg_s"]
    lines += ["tracking error within 1 deg throughout" if first is None
              else f"tracking error first exceeds 1 deg at t = {first:.4g} s", ""]
    if s["muscle_names"]:
        muscle_rows = [[name, _number_text(s["muscle_force_peak_N"][name], ".1f")] for name in s["muscle_names"]]
        lines += [_table(["muscle", "peak force N"], muscle_rows), ""]
    lines += [f"joint force (humerus on glenoid): peak {_number_text(s['joint_force_peak_N'], '.1f')} N = "
              f"{_number_text(s['joint_force_peak_bw'], '.1f')} % body weight at t = "
              f"{_number_text(s['joint_force_peak_time_s'], '.4g')} s; largest angle to the glenoid centre line "
              f"{_number_text(s['joint_force_angle_max_deg'], '.1f')} deg"]
    if s.get("joint_force_peak_reserve_free_N") != s["joint_force_peak_N"]:
        free_n = _number_text(s['joint_force_peak_reserve_free_N'], '.1f')
        lines += [f"  peak over the samples without reserves {free_n}"
                  f" N = {_number_text(s['joint_force_peak_reserve_free_bw'], '.1f')} % body weight"]
    fraction = s.get("time_outside_cone_fraction")
    lines += [f"glenoid stability ({s['settings'].get('stability', '?')}): peak stability ratio "
              f"{_number_text(s.get('stability_ratio_peak'), '.3f')} (< 1 inside the cone), outside the cone "
              f"{_number_text(fraction and 100 * fraction, '.1f')} % of the time"]
    if s.get("girdle_work_J") is not None:
        lines += [f"girdle ({s['settings'].get('girdle', 'driven')}): work done on the arm and the ropes "
                  f"{_number_text(s['girdle_work_J'], '.3g')} J"]
    jumps = s.get("path_jumps", [])
    if jumps:
        shown = ", ".join(f"{j['muscle']} at t = {j['time_s']:.4g} s ({j['size_m'] * 1e3:+.1f} mm)" for j in jumps[:5])
        more = f" and {len(jumps) - 5} more (summary.json)" if len(jumps) > 5 else ""
        lines_own = s.get("provenance", {}).get("model_wrapping_lines", {})
        own = "".join(f", {name}: {mode}" for name, mode in lines_own.items())
        lines += [f"path_jump: {len(jumps)} muscle path lengths jump (wrapping "
                  f"{s['settings'].get('wrapping', '?')}{own}): {shown}{more}"]
    else:
        lines += ["path lengths: no jumps"]
    inside = s.get("paths_inside", [])
    if inside:
        muscles = dict.fromkeys(run["muscle"] for run in inside)
        shown = "; ".join(_inside_text(name, [run for run in inside if run["muscle"] == name]) for name in muscles)
        lines += [f"path_inside: paths inside their thorax or humerus cylinder, where the two overlap "
                  f"(docs/wrapping.md): {shown}"]
    peaks = {name: value for name, value in s["reserve_peak_Nm"].items() if value}
    samples = s["counters"].get("reserve_samples")
    if peaks or samples:
        worst = max(peaks, key=peaks.get) if peaks else None
        lines += ["reserves USED: " + (f"at {samples} controller samples, " if samples else "")
                  + (f"peak {peaks[worst]:.3g} N m on {worst.replace('_', ' ')}" if worst else "peak 0 N m")]
    else:
        lines += ["reserves: none used"]
    reach = s.get("reachability")
    if reach is not None:
        lines += [_reachability_line(reach)]
    times = ("wall_time_s", "cpu_time_s", "compile_time_s")
    counters = [f"{name} {value}" for name, value in s["counters"].items() if name not in times]
    if counters:
        lines += ["counters: " + ", ".join(counters)]
    cpu = s["counters"].get("cpu_time_s")
    compiled = s.get("compile_time_s")
    lines += [f"wall time {_number_text(s['wall_time_s'], '.3g')} s"
              + (f" (CPU {_number_text(cpu, '.3g')} s, all threads)" if cpu is not None else "")
              + (f"; compiling the numerical core took {compiled:.0f} s more (first run only)"
                 if compiled is not None and compiled >= 0.5 else "")]
    return "\n".join(lines)


def _inside_text(muscle: str, runs: list) -> str:
    """``MUSCLE up to D mm at t = a-b s`` (and how many more intervals) from its ``path_inside`` flags."""
    first = runs[0]
    when = (f"{first['start_s']:.4g} s" if first["start_s"] == first["end_s"]
            else f"{first['start_s']:.4g}-{first['end_s']:.4g} s")
    more = f" and {len(runs) - 1} more interval{'s' if len(runs) > 2 else ''}" if len(runs) > 1 else ""
    return f"{muscle} up to {max(run['depth_m'] for run in runs) * 1e3:.1f} mm at t = {when}{more}"


def _reachability_line(reach: dict) -> str:
    """One line: whether every demanded torque lies in the cone of the moment arms (forces F >= 0, unbounded)."""
    if not reach["unreachable_samples"]:
        return ("reachability: every demanded torque can be produced by muscle forces F >= 0 (reserves, if any, "
                "are a strength limit" + _strength_text(reach) + ")")
    return (f"reachability: at {reach['unreachable_samples']} output times (from t = "
            f"{_number_text(reach['unreachable_first_time_s'], '.4g')} s) no muscle forces F >= 0 of any size can "
            f"produce the demanded torque (up to {_number_text(reach['unreachable_peak_Nm'], '.3g')} N m outside "
            f"the moment arms' cone); reserve times: {reach['reserve_samples_strength_limit']} strength limit"
            + _strength_text(reach) + f", {reach['reserve_samples_geometry_limit']} geometry limit")


def _strength_text(reach: dict) -> str:
    factor = reach.get("strength_factor_needed_max")
    return "" if factor is None else f" (every F_max x {factor:.3g} would do)"
