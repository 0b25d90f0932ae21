"""Model files: the shipped models load, user edits load, and every kind of bad input names file and key."""

import copy
import math
import tomllib

import numpy as np
import pytest
import tomli_w

from glenosim.errors import ModelFileError
from glenosim.model.load import load_model, shipped_model_path

SEED_11 = ("DELT_ANT", "DELT_MID", "DELT_POST", "SUPRA", "INFRA", "SUBSC", "TER_MIN", "TER_MAJ",
           "PEC_MAJ_STERN", "LAT_DORSI_LUMB", "CORACO")


def default_doc() -> dict:
    return tomllib.loads(shipped_model_path("default").read_text())


def write(tmp_path, doc, name="edited.toml"):
    path = tmp_path / name
    path.write_text(tomli_w.dumps(doc))
    return path


def test_shipped_models_load():
    default = load_model("default")
    assert default.muscle_names == SEED_11
    full = load_model("full")
    assert full.n_muscles == 15
    assert {"PEC_MAJ_CLAV", "PEC_MAJ_RIBS", "LAT_DORSI_THOR", "LAT_DORSI_ILIAC"} <= set(full.muscle_names)
    assert "Sarshari" in default.source["credit"]


def test_edited_copy_loads(tmp_path):
    doc = default_doc()
    doc["muscles"]["SUPRA"]["pcsa_m2"] /= 2
    doc["muscles"]["SUPRA"]["max_force_N"] /= 2
    del doc["muscles"]["CORACO"]
    model = load_model(write(tmp_path, doc))
    reference = load_model("default")
    assert model.n_muscles == 10 and "CORACO" not in model.muscle_names
    assert model.muscle("SUPRA").pcsa == pytest.approx(reference.muscle("SUPRA").pcsa / 2)
    assert model.sha256 != reference.sha256


def _mutations():
    """(description, mutate(doc), key path the message must name, words the message must contain)."""

    def setter(path, value):
        def mutate(doc):
            *head, last = path
            node = doc
            for k in head:
                node = node[k]
            if value is KeyError:
                del node[last]
            else:
                node[last] = value
        return mutate

    sup = ["muscles", "SUPRA"]
    part0 = ["muscles", "SUPRA", "obstacle", "parts", 0]
    return [
        ("unknown top key", setter(["colour"], "red"), "colour", "unknown key"),
        ("unknown muscle key", setter(sup + ["pcsa_cm2"], 20.8), "muscles.SUPRA.pcsa_cm2", "unknown key"),
        ("missing field", setter(sup + ["max_force_N"], KeyError), "muscles.SUPRA.max_force_N", "present"),
        ("wrong type", setter(sup + ["pcsa_m2"], "big"), "muscles.SUPRA.pcsa_m2", "a number"),
        ("wrong shape", setter(sup + ["origin", "position_m"], [0.1, 0.2]), "muscles.SUPRA.origin.position_m",
         "shape (3,)"),
        ("NaN", setter(sup + ["origin", "position_m"], [0.1, math.nan, 0.0]), "muscles.SUPRA.origin.position_m",
         "NaN"),
        ("mm instead of m", setter(sup + ["insertion", "position_m"], [25.7, 2.6, 5.9]),
         "muscles.SUPRA.insertion.position_m", "SI units"),
        ("cm^2 instead of m^2", setter(sup + ["pcsa_m2"], 20.84), "muscles.SUPRA.pcsa_m2", "SI units"),
        ("negative PCSA", setter(sup + ["pcsa_m2"], -0.002), "muscles.SUPRA.pcsa_m2", "positive"),
        ("unknown body", setter(sup + ["origin", "body"], "scapular"), "muscles.SUPRA.origin.body", "scapula"),
        ("zero radius", setter(part0 + ["radius_m"], 0.0), "muscles.SUPRA.obstacle.parts[0].radius_m", "non-zero"),
        ("zero axis", setter(part0 + ["axis"], [0.0, 0.0, 0.0]), "muscles.SUPRA.obstacle.parts[0].axis",
         "non-zero axis"),
        ("obstacle kind", setter(sup + ["obstacle", "kind"], "torus"), "muscles.SUPRA.obstacle.kind", "stub"),
        ("schema version", setter(["schema_version"], 2), "schema_version", "found 2"),
        ("asymmetric inertia", setter(["arm", "inertia_com_kg_m2"], [[0.1, 0.01, 0], [0, 0.1, 0], [0, 0, 0.01]]),
         "arm.inertia_com_kg_m2", "symmetric"),
        ("rhythm not increasing", setter(["rhythm", "elevation_rad", 5], 0.1), "rhythm.elevation_rad[5]",
         "strictly increasing"),
        ("gh option", setter(["gh_centre"], "floating"), "gh_centre", "fixed_in_thorax"),
        ("wrapping mode", setter(["wrapping"], "smooth"), "wrapping", "continuous"),
        ("a line's wrapping mode", setter(["muscles", "LAT_DORSI_LUMB", "wrapping"], "sided"),
         "muscles.LAT_DORSI_LUMB.wrapping", "source"),
        ("insertion not on humerus", setter(sup + ["insertion", "body"], "scapula"), "muscles.SUPRA.insertion.body",
         "humerus"),
    ]


@pytest.mark.parametrize("case", _mutations(), ids=lambda c: c[0])
def test_bad_model_file_names_file_and_key(tmp_path, case):
    _, mutate, key, words = case
    doc = copy.deepcopy(default_doc())
    mutate(doc)
    path = write(tmp_path, doc)
    with pytest.raises(ModelFileError) as info:
        load_model(path)
    message = str(info.value)
    assert str(path) in message and key in message and words in message, message
    assert "expected" in message and "found" in message


def test_duplicate_muscle_is_a_toml_error_naming_the_file(tmp_path):
    text = shipped_model_path("default").read_text()
    start = text.index("[muscles.CORACO]")
    path = tmp_path / "dup.toml"
    path.write_text(text + "\n" + text[start:].split("\n\n")[0] + "\n")
    with pytest.raises(ModelFileError, match="dup.toml.*TOML"):
        load_model(path)


def test_missing_file():
    with pytest.raises(ModelFileError, match="no such file"):
        load_model("/nonexistent/model.toml")


def test_axis_is_normalised(tmp_path):
    doc = default_doc()
    doc["muscles"]["SUPRA"]["obstacle"]["parts"][0]["axis"] = [0.0, 2.0, 0.0]
    model = load_model(write(tmp_path, doc))
    assert np.allclose(model.muscle("SUPRA").obstacle.parts[0].axis, [0.0, 1.0, 0.0])


def test_wrapping_key_selects_the_mode(tmp_path):
    assert load_model("default").wrapping == "continuous"  # the shipped files leave it to the default
    doc = default_doc()
    doc["wrapping"] = "source"
    model = load_model(write(tmp_path, doc))
    assert model.wrapping == "source" and set(model.arrays.wrapping.tolist()) == {0}
    again = model.with_wrapping("continuous")
    assert again.wrapping == "continuous" and set(again.arrays.wrapping.tolist()) == {1}
    assert model.with_wrapping(None) is model


def test_a_line_can_have_its_own_wrapping_mode(tmp_path):
    """A muscle's ``wrapping`` key is part of the model: it holds whatever mode the rest of the model (or
    ``--wrapping``) takes, and the label names it."""
    doc = default_doc()
    doc["muscles"]["LAT_DORSI_LUMB"]["wrapping"] = "source"
    model = load_model(write(tmp_path, doc))
    lat = model.muscle_names.index("LAT_DORSI_LUMB")
    codes = model.arrays.wrapping.tolist()
    assert codes[lat] == 0 and set(codes[:lat] + codes[lat + 1:]) == {1}
    assert model.wrapping_label == "continuous, LAT_DORSI_LUMB: source"
    everywhere = model.with_wrapping("source")
    assert set(everywhere.arrays.wrapping.tolist()) == {0} and everywhere.wrapping_label == "source"
