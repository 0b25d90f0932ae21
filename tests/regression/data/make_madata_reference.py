"""Extract the MADATA reference moment arms and what is needed to recompute them into madata_reference.json.

Run from the repository root: ``python tests/regression/data/make_madata_reference.py [path/to/shoulder_model.json]``
(default: the shared EPFL data set beside the checkout).  Only values are copied, unchanged; nothing is computed.
"""

import hashlib
import json
import re
import sys
from pathlib import Path

HERE = Path(__file__).resolve().parent
DEFAULT_SOURCE = HERE.parents[2].parent / "shared" / "data" / "epfl_shoulder" / "shoulder_model.json"
ANGLES_KEY = "joint_angles_rad [xc,yc,zc,xs,ys,zs,zh,yh,zzh]"


def _point(entry):
    return {"body": entry["body"], "local_m": entry["local_m"]}


def _muscle(m):
    via = {v["role"][:4]: _point(v) for v in m["via_points"]}
    obstacle = m["obstacle"]
    parts = []
    if obstacle and obstacle.get("type"):
        parts = [
            {k: part[k] for k in ("body", "centre_local_m", "axis_z_local", "radius_signed_m")}
            for part in obstacle["parts"]
        ]
    return {
        "id": m["id"],
        "origin": _point(m["origin"]),
        "via_a": via.get("viaA"),
        "via_b": via.get("viaB"),
        "insertion": _point(m["insertion"]),
        "obstacle": {"type": obstacle["type"], "parts": parts} if parts else None,
    }


def main(source: Path):
    raw = source.read_bytes()
    data = json.loads(raw)
    ref = data["reference_moment_arms_MADATA"]
    arms = ref["gh_moment_arm_vectors_thorax_m"]
    muscles = {m["id"]: m for m in data["muscles"]}
    lm = data["landmarks_local_m"]
    meta = data["meta"]
    out = {
        "provenance": {
            "what": ref["what"],
            "source_repository": meta["source_repository"].split(" ")[0],
            "source_commit": re.search(r"commit ([0-9a-f]{7,40})", meta["source_repository"]).group(1),
            "source_files": [f for f in meta["source_files"] if "MADATA" in f or "MWDATA" in f or "BLDATA" in f],
            "authors_of_source": meta["authors_of_source"],
            "licence_of_source": meta["licence_of_source"],
            "credit": "Sarshari et al. 2021, Sci Rep 11:20806; Ingram 2015, EPFL thesis",
            "extracted_from": "shared/data/epfl_shoulder/shoulder_model.json (neutral SI re-packaging of the source)",
            "extracted_from_sha256": hashlib.sha256(raw).hexdigest(),
            "extracted_by": "tests/regression/data/make_madata_reference.py (values copied unchanged)",
            "keys": "reference_moment_arms_MADATA, muscles[] (path points and obstacles), landmarks_local_m",
        },
        "units": "m, rad; moment arms per newton of tension, thorax frame",
        "chain_landmarks_m": {
            "sc_thorax": lm["thorax (origin IJ)"]["SC"],
            "ac_clavicle": lm["clavicle (origin SC)"]["AC"],
            "ac_scapula": lm["scapula (origin AA)"]["AC"],
            "gh_scapula": lm["scapula (origin AA)"]["GH"],
        },
        "joint_angles_rad": ref[ANGLES_KEY],
        "joint_angle_names": ["xc", "yc", "zc", "xs", "ys", "zs", "zh", "yh", "zzh"],
        "muscles": [_muscle(muscles[name]) for name in arms],
        "gh_moment_arm_vectors_thorax_m": arms,
    }
    (HERE / "madata_reference.json").write_text(json.dumps(out, indent=1) + "\n")


if __name__ == "__main__":
    main(Path(sys.argv[1]) if len(sys.argv) > 1 else DEFAULT_SOURCE)
