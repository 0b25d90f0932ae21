"""Plain-text tables for people: the model summary (and later run summaries)."""

import numpy as np

from .model.spec import Model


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
