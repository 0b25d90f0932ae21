"""The command line: help, model show, geometry on poses, moment arms, and clear errors (exit 2, no traceback)."""

import csv
import json

import numpy as np
import pytest

from glenosim.cli import main
from glenosim.geometry.paths import evaluate
from glenosim.kinematics.girdle import kinematics_arrays, shoulder_pose
from glenosim.kinematics.rotations import coordinates_from_rotation, rotation_from_isb
from glenosim.model.load import load_model


def test_help_lists_commands(capsys):
    with pytest.raises(SystemExit) as info:
        main(["--help"])
    assert info.value.code == 0
    out = capsys.readouterr().out
    for command in ("model", "geometry", "moment-arms", "run"):
        assert command in out


def test_model_show(capsys):
    assert main(["model", "show"]) == 0
    out = capsys.readouterr().out
    assert "SUPRA" in out and "PCSA cm^2" in out and "Sarshari" in out


def _poses(path, elevations_deg):
    model = load_model("default")
    kin = kinematics_arrays(model)
    R, o, J, b = np.empty((4, 3, 3)), np.empty((4, 3)), np.empty((3, 3)), np.empty(3)
    rows, poses = [], []
    for th in elevations_deg:
        q = coordinates_from_rotation(rotation_from_isb(np.radians(30), np.radians(th), -np.radians(30)))
        shoulder_pose(kin, q, np.zeros(3), R, o, J, b, np.empty((4, 2, 3)), np.empty(3))
        poses.append((R.copy(), o.copy()))
        rows.append({f"{bone}_R{i + 1}{j + 1}": repr(float(R[k][i, j])) for k, bone in
                     ((1, "clavicle"), (2, "scapula"), (3, "humerus")) for i in range(3) for j in range(3)})
    with open(path, "w", newline="") as f:
        writer = csv.DictWriter(f, fieldnames=list(rows[0]))
        writer.writeheader()
        writer.writerows(rows)
    return model, poses


def test_geometry_on_poses_matches_the_api(tmp_path):
    model, poses = _poses(tmp_path / "poses.csv", [40, 90, 130])
    out = tmp_path / "arms.csv"
    assert main(["geometry", str(tmp_path / "poses.csv"), "--out", str(out)]) == 0
    with open(out, newline="") as f:
        table = list(csv.DictReader(f))
    assert len(table) == 3
    for row, (R, o) in zip(table, poses):
        g = evaluate(R, o, model.arrays)
        for j, name in enumerate(model.muscle_names):
            assert float(row[f"{name}_length_m"]) == pytest.approx(g.length[j], abs=1e-9)
            assert float(row[f"{name}_r_y_m"]) == pytest.approx(g.arm[j, 1], abs=1e-9)


def test_geometry_rejects_a_non_rotation(tmp_path, capsys):
    _poses(tmp_path / "poses.csv", [60])
    text = (tmp_path / "poses.csv").read_text().splitlines()
    header, values = text[0].split(","), text[1].split(",")
    values[header.index("scapula_R11")] = "2.0"
    (tmp_path / "bad.csv").write_text(text[0] + "\n" + ",".join(values) + "\n")
    assert main(["geometry", str(tmp_path / "bad.csv"), "--out", str(tmp_path / "a.csv")]) == 2
    err = capsys.readouterr().err
    assert "bad.csv: line 2, scapula_R11..R33" in err and "rotation matrix" in err


def test_moment_arms_writes_csv_and_png(tmp_path, capsys):
    assert main(["moment-arms", "--out", str(tmp_path), "--steps", "11"]) == 0
    assert (tmp_path / "moment_arms.png").stat().st_size > 10_000
    with open(tmp_path / "moment_arms.csv", newline="") as f:
        rows = list(csv.DictReader(f))
    assert len(rows) == 11
    before = (tmp_path / "moment_arms.csv").read_bytes()
    capsys.readouterr()
    assert main(["moment-arms", "--out", str(tmp_path), "--steps", "5"]) == 2  # an earlier output is kept
    assert "moment_arms.csv" in capsys.readouterr().err and (tmp_path / "moment_arms.csv").read_bytes() == before
    assert main(["moment-arms", "--out", str(tmp_path), "--steps", "5", "--overwrite"]) == 0


def test_geometry_and_moment_arms_name_their_columns_alike(tmp_path):
    """Both commands label lengths and moment-arm vectors with their unit: <MUSCLE>_length_m, _r_x_m ..."""
    _poses(tmp_path / "poses.csv", [60])
    assert main(["geometry", str(tmp_path / "poses.csv"), "--out", str(tmp_path / "arms.csv")]) == 0
    assert main(["moment-arms", "--out", str(tmp_path / "ma"), "--steps", "3"]) == 0
    geometry = (tmp_path / "arms.csv").read_text().splitlines()[0].split(",")[1:]
    arms = set((tmp_path / "ma" / "moment_arms.csv").read_text().splitlines()[0].split(","))
    assert geometry and all(label in arms for label in geometry)


def test_paths_writes_csv_png_and_jumps(tmp_path, capsys):
    assert main(["paths", "--wrapping", "source", "--step", "0.05", "--out", str(tmp_path)]) == 0
    out = capsys.readouterr().out
    assert "path_jump: 3" in out and "DELT_MID" in out
    assert (tmp_path / "paths.png").stat().st_size > 10_000
    with open(tmp_path / "paths.csv", newline="") as f:
        rows = list(csv.DictReader(f))
    assert len(rows) == 145
    assert {"time_s", "DELT_MID_length_m", "DELT_MID_B_abduction_m", "DELT_MID_status"} <= set(rows[0])
    with open(tmp_path / "path_jumps.csv", newline="") as f:
        assert [r["muscle"] for r in csv.DictReader(f)] == ["DELT_MID", "DELT_MID", "LAT_DORSI_LUMB"]
    assert main(["paths", "--step", "0.05", "--out", str(tmp_path)]) == 0
    assert "no jumps" in capsys.readouterr().out


def test_a_line_with_its_own_wrapping_mode_is_recorded_and_shown(tmp_path, capsys):
    import tomllib

    import tomli_w

    from glenosim.model.load import shipped_model_path

    doc = tomllib.loads(shipped_model_path("default").read_text())
    doc["muscles"]["LAT_DORSI_LUMB"]["wrapping"] = "source"
    model_path = tmp_path / "lat_source.toml"
    model_path.write_text(tomli_w.dumps(doc))
    out = tmp_path / "run"
    assert main(["run", "--model", str(model_path), "--duration", "0.2", "--no-figures", "--out", str(out)]) in (0, 3)
    summary = json.loads((out / "summary.json").read_text())
    assert summary["settings"]["wrapping"] == "continuous"
    assert summary["provenance"]["model_wrapping_lines"] == {"LAT_DORSI_LUMB": "source"}
    capsys.readouterr()
    assert main(["model", "show", "--model", str(model_path)]) == 0
    assert "wrapping: continuous, LAT_DORSI_LUMB: source" in capsys.readouterr().out


def test_run_records_wrapping_and_path_jumps(tmp_path):
    out = tmp_path / "run"
    assert main(["run", "--wrapping", "source", "--duration", "2.5", "--no-figures", "--out", str(out)]) == 0
    summary = json.loads((out / "summary.json").read_text())
    assert summary["settings"]["wrapping"] == "source"
    assert [(j["flag"], j["muscle"], round(j["time_s"], 2)) for j in summary["path_jumps"]] == [
        ("path_jump", "DELT_MID", 1.99), ("path_jump", "DELT_MID", 2.3)]
    assert "path_jump" in summary["message"] and summary["counters"]["path_jumps"] == 2
