"""The public API (docs/api.md): top-level names, settings checked when made, a run folder read back bit for bit,
the pandas table with units, and the rerun recipe of summary.json."""

import dataclasses
import json

import numpy as np
import pytest

import glenosim as gs
from glenosim import InputError, Result, Settings, load_model, simulate

ARRAYS = [f.name for f in dataclasses.fields(Result)
          if f.name not in ("coordinate_names", "muscle_names", "body_weight_N", "status", "message", "counters",
                            "settings", "provenance", "path_jumps", "paths_inside", "reserve_threshold_Nm", "flags")]
UNITS = ("_s", "_rad", "_rad_s", "_Nm", "_N", "_m", "_percent_bw", "_W", "_ratio", "_flag")


def test_the_public_names_load():
    assert set(gs.__all__) == {"__version__", *gs._API}
    for name in gs.__all__:
        assert getattr(gs, name) is not None
    with pytest.raises(AttributeError, match="no attribute 'simulation_settings'"):
        gs.simulation_settings  # noqa: B018


@pytest.mark.parametrize("kwargs, where", [
    (dict(step=-1.0), "step"), (dict(step=0.01, rtol=1e-6), "step / rtol"), (dict(hold="all"), "hold"),
    (dict(sample_period=0.1, hold="feedforward"), "hold"), (dict(threads=3), "threads"),
    (dict(controller="pid"), "controller"), (dict(feedback="lqr"), "feedback lqr"),
])
def test_settings_are_checked_when_made(kwargs, where):
    with pytest.raises(InputError) as caught:
        Settings(**kwargs)
    assert caught.value.where == where


def test_settings_defaults_and_names():
    assert Settings().step == 0.01 and Settings().threads == 1 and Settings().held is None
    assert Settings(rtol=1e-6).step is None
    assert Settings(sample_period=0.1).hold == "feedback"
    assert Settings(sample_period=0.1, hold="all").held == "all"


@pytest.fixture(scope="module")
def run():
    return simulate(load_model("default"), gs.paper_motion(), Settings(duration=0.3, extra={"study": "api"}))


def _same(a, b):
    """Bitwise equal arrays (NaN included), or both None."""
    if a is None or b is None:
        return a is None and b is None
    return a.dtype == b.dtype and a.shape == b.shape and a.tobytes() == b.tobytes()


def test_a_run_folder_reads_back_bit_for_bit(run, tmp_path):
    run.write(tmp_path / "run", figures=False)
    again = Result.read(tmp_path / "run")
    for name in ARRAYS:
        assert _same(getattr(again, name), getattr(run, name)), name
    for name in ("coordinate_names", "muscle_names", "body_weight_N", "status", "message", "counters", "settings",
                 "provenance", "path_jumps", "paths_inside", "reserve_threshold_Nm", "flags"):
        assert getattr(again, name) == getattr(run, name), name
    assert again.summary() == run.summary()


def test_a_failed_run_reads_back_its_finite_part(tmp_path):
    from test_result import diverged  # the synthetic runs of the Result tests

    failed = diverged(first_bad=600)
    failed.write(tmp_path / "run", figures=False)
    again = Result.read(tmp_path / "run")
    assert again.status == "diverged" and again.n_samples == failed.n_finite == 600
    for name in ("time", "q", "force_ff", "joint_force_thorax"):
        assert _same(getattr(again, name), getattr(failed, name)[:600]), name


def test_reading_a_folder_that_is_no_run_names_it(tmp_path):
    with pytest.raises(InputError, match="summary.json"):
        Result.read(tmp_path)
    (tmp_path / "summary.json").write_text('{"schema_version": 1}')
    with pytest.raises(InputError, match=str(tmp_path)):
        Result.read(tmp_path)


def test_to_pandas_has_every_sample_and_units_in_the_labels(run):
    frame = run.to_pandas()
    assert frame.index.name == "time_s" and np.array_equal(frame.index.to_numpy(), run.time)
    assert all(label.endswith(UNITS) for label in frame.columns), [c for c in frame.columns if not c.endswith(UNITS)]
    assert np.array_equal(frame["SUPRA_force_ff_N"].to_numpy(), run.force_ff[:, run.muscle_names.index("SUPRA")])
    assert np.array_equal(frame["joint_force_percent_bw"].to_numpy(), run.joint_force_bw)


def test_plot_returns_figures_or_writes_them(run, tmp_path):
    figures = run.plot()
    assert set(figures) == {"tracking.png", "tracking_error.png", "muscle_forces.png", "joint_reaction.png",
                            "reserves.png"}
    paths = run.plot(tmp_path)
    assert sorted(p.name for p in paths) == sorted(figures)
    assert all(p.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n" for p in paths)


def test_the_rerun_recipe_of_summary_json(run, tmp_path):
    run.write(tmp_path / "run", figures=False)
    summary = json.loads((tmp_path / "run" / "summary.json").read_text())
    p = summary["provenance"]
    again = simulate(p["model_path"], p["motion"], Settings.from_dict(summary["settings"]))
    assert again.settings == run.settings
    for name in ARRAYS:
        assert _same(getattr(again, name), getattr(run, name)), name
