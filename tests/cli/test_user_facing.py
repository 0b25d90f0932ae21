"""What a user sees: help texts, messages, figure titles and scales, model names, the compiled cache's folder and
the compile notice, the docs' references to scripts."""

import io
import json
import os
import re
import subprocess
import sys
import textwrap
import time
import types
from pathlib import Path

import numpy as np
import pytest
from numba import njit

from glenosim import Settings, simulate
from glenosim._native.cache import COMPILES, NOTICE, CompileClock, cache_folder, default_cache_folder, layout_key
from glenosim.cli import build_parser, main
from glenosim.model.load import load_model, model_label, shipped_model_path
from glenosim.plotting import run_figures as figures
from glenosim.results.report import run_label

REPO = Path(__file__).resolve().parents[2]


def _help(command):
    import argparse

    parser = build_parser()
    sub = next(a for a in parser._actions if isinstance(a, argparse._SubParsersAction)).choices[command]
    return sub.format_help()


def test_run_help_names_its_values_and_the_motion_formats():
    text = " ".join(_help("run").split())
    assert "--lambda L" in text and "LAMBDA_" not in text
    assert "--integrator {rkf45,dopri54} Runge-Kutta pair" in text
    for word in ("elv_angle, shoulder_elv, shoulder_rot", "plane_of_elevation", "_deg/_rad", "# units=deg|rad",
                 "shifted to 0"):
        assert word in text


def test_bench_help_promises_only_rows_it_has():
    text = " ".join(_help("bench").split())
    assert "if installed" not in text and "benchmarks/opensim_cmc.py" in text
    from glenosim.commands import bench

    rows = {"cold start", "first-ever compile", "batch", "one evaluation"}
    assert all(row in text for row in rows)
    assert {"cold_start", "first_compile", "batch", "evaluation"} <= set(re.findall(r'kind="(\w+)"', Path(
        bench.__file__).read_text()))


def test_reproduce_help_says_what_reproduction_md_is():
    assert "reproduction.md (the table, what its columns mean, and why" in " ".join(_help("reproduce").split())


def test_an_edited_model_copy_is_named_by_its_file(tmp_path):
    copy = tmp_path / "weak_supra.toml"
    copy.write_text(shipped_model_path("default").read_text())
    assert load_model(copy).name == "default"  # the file's own name key, unchanged
    assert model_label(load_model(copy)) == "weak_supra.toml"
    assert model_label(load_model("default")) == "default"


def _fake_result(**settings):
    base = dict(controller="ff+fb", gain=10.0, integrator="rkf45", step=0.01, hold=None,
                sample_period=None, feedback="pd", hand_load=0.0)
    return types.SimpleNamespace(settings=base | settings, provenance={"model_label": "weak_supra.toml"})


def test_titles_name_the_controller_and_feedback_law():
    pd = run_label(_fake_result(hold="feedback", sample_period=0.1))
    lqr = run_label(_fake_result(hold="feedback", sample_period=0.1, feedback="lqr"))
    assert pd == "FF+FB, PD lambda 10/s, feedback held Ts 0.1 s, RKF45 h 0.01 s; model weak_supra.toml"
    assert lqr == "FF+FB, LQR, feedback held Ts 0.1 s, RKF45 h 0.01 s; model weak_supra.toml"
    assert run_label(_fake_result(controller="ff")).startswith("FF, every stage")
    assert not any(word in pd + lqr for word in ("zoh", "mode ", "continuous"))


@pytest.fixture(scope="module")
def saturating_run():
    """The paper's motion up to 4.2 s: DELT_ANT and CORACO reach their F_max near 4 s, reserves are used."""
    return simulate(settings=Settings(duration=4.2))


def test_saturation_is_counted_against_the_bounds(saturating_run):
    r = saturating_run
    summary = r.summary()
    bounds = load_model("default").max_force
    np.testing.assert_array_equal(r.muscle_force_max, bounds)
    at_bound = r.force_total >= bounds * (1 - 1e-6)
    assert summary["muscle_saturated_samples"] == dict(zip(r.muscle_names, map(int, at_bound.sum(axis=0))))
    assert summary["muscle_saturated_samples"]["DELT_ANT"] > 0
    assert summary["compile_time_s"] >= 0.0 and summary["wall_time_s"] > 0.0


def test_figures_scale_to_their_data(saturating_run, tmp_path):
    r = saturating_run
    paths = figures.run_figures(r, tmp_path)
    assert [p.name for p in paths] == ["tracking.png", "tracking_error.png", "muscle_forces.png",
                                       "joint_reaction.png", "reserves.png"]
    error_axes = figures._tracking_error(r).axes[0]
    assert error_axes.get_yscale() == "log"
    low, high = error_axes.get_ylim()
    assert high < 10.0 and low < 1e-8  # errors of ~1e-8 deg fill the axis, under the 1 deg line
    tracking = figures._tracking(r)
    labels = [ax.get_ylabel() for ax in tracking.axes]
    assert "plane of elevation (deg)" in labels and "elevation (deg)" in labels and "flexion (deg)" in labels
    forces = figures._muscle_forces(r)
    titles = {ax.get_title().split(":")[0]: ax.get_title() for ax in forces.axes if ax.get_visible()}
    assert "at F_max" in titles["DELT_ANT"] and titles["DELT_POST"].endswith("unused")
    for ax in forces.axes:
        if ax.get_visible():  # each muscle on its own scale, at least 10 N high
            assert ax.get_ylim()[1] >= 10.0
    reserves = figures._reserves(r).axes[0]
    assert "of 421 output times" in reserves.get_title()


def test_path_jumps_are_marked_in_their_muscle_panel(saturating_run):
    """Where a result carries path_jump flags (muscle, time_s, size_m), the muscle's panel marks each."""
    import dataclasses

    r = dataclasses.replace(saturating_run)
    object.__setattr__(r, "path_jumps", ({"muscle": "SUPRA", "time_s": 2.0, "size_m": 0.004},))
    forces = figures._muscle_forces(r)
    panel = next(ax for ax in forces.axes if ax.get_title().startswith("SUPRA"))
    assert panel.get_title().endswith("1 path jump")
    assert any(list(line.get_xdata()) == [2.0, 2.0] for line in panel.get_lines())
    assert "Orange dots: path-length jumps." in forces._suptitle.get_text()


def test_paths_inside_a_cylinder_are_shaded_in_their_muscle_panel(saturating_run):
    """Where a result carries path_inside flags (muscle, start_s, end_s, depth_m), the muscle's panel shades each
    stretch and its title gives the depth."""
    import dataclasses

    r = dataclasses.replace(saturating_run)
    object.__setattr__(r, "paths_inside", ({"muscle": "SUPRA", "start_s": 1.0, "end_s": 1.5, "depth_m": 0.006},))
    forces = figures._muscle_forces(r)
    panel = next(ax for ax in forces.axes if ax.get_title().startswith("SUPRA"))
    assert panel.get_title().endswith("path 6 mm inside (shaded)")
    assert [tuple(patch.get_x() + np.array([0.0, patch.get_width()])) for patch in panel.patches] == [(1.0, 1.5)]
    assert "Purple: the path passes inside a wrapping cylinder." in forces._suptitle.get_text()


def test_isb_angles_of_the_paper_end_pose():
    from glenosim.motion.library import PAPER_END_ISB, paper_end_pose

    angles = figures.isb_angles(np.array([np.zeros(3), paper_end_pose()]))
    assert np.isnan(angles[0, 0]) and np.isnan(angles[0, 2])  # the arm hanging: plane and axial undefined
    np.testing.assert_allclose(angles[1], np.degrees(list(PAPER_END_ISB.values())), atol=1e-9)


def test_divergence_names_the_limit_with_its_unit():
    r = simulate(settings=Settings(controller="ff", step=0.1))
    assert r.status == "diverged"
    assert re.search(r"left \|[\w ]+\| <= (6\.28319 rad \(360 deg\)|200 rad/s \(11459 deg/s\))", r.message), r.message


def test_the_run_prints_a_note_for_columns_it_does_not_use(tmp_path, capsys):
    from glenosim.motion.files import write_motion

    time = np.linspace(0.0, 0.5, 11)
    write_motion(tmp_path / "m.mot", time, {"elv_angle": 0.3 + 0 * time, "shoulder_elv": 0.2 + time,
                                            "shoulder_rot": 0 * time, "elbow_flexion": time})
    assert main(["run", "--motion", str(tmp_path / "m.mot"), "--out", str(tmp_path / "out"), "--no-figures"]) == 0
    err = capsys.readouterr().err
    assert "glenosim: note: " in err and "1 column not used (elbow_flexion)" in err
    summary = json.loads((tmp_path / "out" / "summary.json").read_text())
    assert summary["provenance"]["motion_notes"] == [err.split("glenosim: note: ")[1].strip()]


# ------------------------------------------------------------------------------------- compiled cache


def _python(code, env):
    done = subprocess.run([sys.executable, "-c", code], env=env, capture_output=True, text=True, timeout=300)
    assert done.returncode == 0, done.stderr
    return done.stdout.strip()


def test_the_cache_lives_in_a_per_user_folder_unless_the_user_chose_one(tmp_path):
    env = {k: v for k, v in os.environ.items() if k != "NUMBA_CACHE_DIR"} | {"XDG_CACHE_HOME": str(tmp_path)}
    code = "import glenosim, numba; print(numba.config.CACHE_DIR)"
    if sys.platform.startswith("linux"):
        folder = Path(_python(code, env))
        assert folder.parent == tmp_path / "glenosim" / "numba" and re.fullmatch("[0-9a-f]{12}", folder.name)
    assert _python(code, env | {"NUMBA_CACHE_DIR": str(tmp_path / "mine")}) == str(tmp_path / "mine")


def test_glenosim_compiles_at_optimization_level_1_unless_the_user_chose_one(tmp_path):
    """Level 1 compiles faster and runs as fast (docs/performance.md); a level the user sets is kept, numba's
    configuration follows even when numba was imported first, and each level has its own cache folder."""
    env = {k: v for k, v in os.environ.items() if k not in ("NUMBA_OPT", "NUMBA_CACHE_DIR")}
    env |= {"XDG_CACHE_HOME": str(tmp_path)}
    code = "import glenosim, numba; print(int(numba.config.OPT), numba.config.CACHE_DIR)"
    level, folder = _python(code, env).split()
    chosen, chosen_folder = _python(code, env | {"NUMBA_OPT": "3"}).split()
    assert (level, chosen) == ("1", "3") and folder != chosen_folder
    assert _python("import numba, glenosim; print(int(numba.config.OPT))", env) == "1"


def test_each_version_of_the_sources_has_its_own_cache_folder(tmp_path):
    """numba checks only a cached function's own file: code inlined from another module may be stale, and an index
    written before a module moved names types that no longer import.  A folder per version of the sources."""
    package = tmp_path / "pkg"
    (package / "geometry").mkdir(parents=True)
    (package / "geometry" / "arrays.py").write_text("N = 1\n")
    (package / "paths.py").write_text("from pkg.geometry.arrays import N\n")
    before = layout_key(package)
    assert layout_key(package) == before  # the same sources, the same folder
    (package / "geometry" / "arrays.py").write_text("N = 2\n")  # a dependency changes, its user does not
    changed = layout_key(package)
    assert changed != before
    (package / "model").mkdir()
    (package / "geometry" / "arrays.py").rename(package / "model" / "arrays.py")
    assert layout_key(package) not in (before, changed)


def test_a_reinstall_finds_the_cache_again(tmp_path):
    """A reinstall rewrites the sources (same bytes, new times): numba's cache, keyed on their content, still hits."""
    package = tmp_path / "site" / "pkg"
    package.mkdir(parents=True)
    source = "from numba import njit\n\n\n@njit(cache=True)\ndef twice(x):\n    return 2.0 * x\n"
    (package / "kernels.py").write_text(source)
    env = dict(os.environ, NUMBA_CACHE_DIR=str(tmp_path / "cache"), PYTHONPATH=str(tmp_path / "site"))
    code = "from pkg.kernels import twice; twice(1.0); print(sum(twice.stats.cache_hits.values()))"
    assert _python(code, env) == "0"
    (package / "kernels.py").unlink()
    (package / "kernels.py").write_text(source)
    os.utime(package / "kernels.py", (2e9, 2e9))
    assert _python(code, env) == "1"


def test_cache_command_shows_and_clears_the_folder(tmp_path, monkeypatch, capsys):
    monkeypatch.setenv("NUMBA_CACHE_DIR", str(tmp_path / "numba"))
    (tmp_path / "numba" / "sub").mkdir(parents=True)
    (tmp_path / "numba" / "sub" / "f.nbi").write_bytes(b"x" * 1000)
    assert cache_folder() == tmp_path / "numba"
    assert main(["cache"]) == 0
    assert f"compiled cache: {tmp_path / 'numba'} (1 file, " in capsys.readouterr().out
    assert main(["cache", "--clear"]) == 0
    assert not (tmp_path / "numba").exists() and "the next run compiles again" in capsys.readouterr().out


def test_cache_command_prunes_the_folders_of_other_versions(tmp_path, monkeypatch, capsys):
    """glenosim's own cache keeps a folder per version of the sources and optimization level; `glenosim cache`
    says how much the others hold and `--prune` removes them, keeping this version's."""
    monkeypatch.setenv("XDG_CACHE_HOME", str(tmp_path))
    own = default_cache_folder()
    monkeypatch.setenv("NUMBA_CACHE_DIR", str(own))  # as glenosim's import sets it
    (own / "sub").mkdir(parents=True)
    (own / "sub" / "f.nbc").write_bytes(b"x" * 1000)
    for name in ("0123456789ab", "ba9876543210"):
        (own.parent / name).mkdir()
        (own.parent / name / "g.nbc").write_bytes(b"y" * 2_000_000)
    assert main(["cache"]) == 0
    assert f"2 more folders in {own.parent} (4.0 MB)" in capsys.readouterr().out
    assert main(["cache", "--prune"]) == 0
    assert "removed 2 folders of other versions (2 files, 4.0 MB)" in capsys.readouterr().out
    assert sorted(own.parent.iterdir()) == [own] and (own / "sub" / "f.nbc").is_file()
    monkeypatch.setenv("NUMBA_CACHE_DIR", str(tmp_path / "mine"))
    assert main(["cache", "--prune"]) == 2
    assert "NUMBA_CACHE_DIR is set" in capsys.readouterr().err


class _Terminal(io.StringIO):
    def isatty(self):
        return True


def test_compile_clock_times_compilation_and_shows_the_notice_on_a_terminal(monkeypatch):
    COMPILES.install()
    before, count = COMPILES.seconds, COMPILES.count

    @njit
    def fresh(x):
        return x + 1.5

    assert fresh(1.0) == 2.5
    assert COMPILES.count > count and COMPILES.seconds > before

    clock = CompileClock()
    clock.SHOW_AFTER_S = 0.0
    terminal = _Terminal()
    monkeypatch.setattr(sys, "stderr", terminal)
    clock.show_notice()
    try:
        @njit
        def fresh_too(x):
            return x * 3.0

        clock._start()  # the clock's own listener also hears numba's events; hold the burst open by hand
        assert fresh_too(2.0) == 6.0
        for _ in range(100):
            if NOTICE in terminal.getvalue():
                break
            time.sleep(0.05)
        clock._end()
        clock.finish_notice()
    finally:
        clock.uninstall()
    assert NOTICE in terminal.getvalue() and "done in" in terminal.getvalue()
    monkeypatch.setattr(sys, "stderr", io.StringIO())  # not a terminal: no notice
    quiet = CompileClock()
    quiet.show_notice()
    try:
        assert quiet._notice is False
    finally:
        quiet.uninstall()


# ----------------------------------------------------------------------------------------------- docs


def test_docs_cite_only_scripts_that_exist():
    cited = set()
    for doc in [REPO / "README.md", *sorted((REPO / "docs").glob("*.md"))]:
        cited |= set(re.findall(r"\b((?:benchmarks|tools|tests)/[\w/.-]+\.py)\b", doc.read_text()))
    assert cited and all((REPO / path).is_file() for path in cited), sorted(p for p in cited
                                                                            if not (REPO / p).is_file())
    readme = (REPO / "README.md").read_text()
    assert "last round" not in readme and "this round" not in readme
    assert "about 45 s" not in readme and "1.5 minutes" not in readme and "1-2 minutes" not in readme
    assert readme.count("3-5 minutes") >= 2


def test_the_opensim_benchmark_asks_for_its_peer_folder(tmp_path):
    script = REPO / "benchmarks" / "opensim_cmc.py"
    assert "/work/" not in script.read_text()
    done = subprocess.run([sys.executable, str(script), "--peer", str(tmp_path)], capture_output=True, text=True,
                          timeout=120)
    assert done.returncode == 2
    assert done.stderr.strip() == textwrap.dedent(f"""\
        opensim_cmc.py: error: --peer {tmp_path}: expected the OpenSim CMC set-up folder (with scripts/run_cmc.py,
        scripts/analyze_cmc.py), found no scripts/run_cmc.py, scripts/analyze_cmc.py""").replace("\n", " ")
