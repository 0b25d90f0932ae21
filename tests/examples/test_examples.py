"""Every script in examples/ runs as a user would run it (a fresh interpreter, short settings) and says what it
promised: the API tour reads its run folder back bit for bit, the cuff-deficiency study writes its table, the
sweep example draws its figure."""

import json
import subprocess
import sys
from pathlib import Path

import pytest

EXAMPLES = Path(__file__).resolve().parents[2] / "examples"


def _run(script, *args, cwd):
    """Run an example with the glenosim this test imports (the installed one, as a user's would be: a copy from the
    source tree would be a second installation and compile its own kernels, four minutes on a fresh machine)."""
    done = subprocess.run([sys.executable, str(EXAMPLES / script), *args], cwd=cwd, capture_output=True, text=True,
                          timeout=900)
    assert done.returncode == 0, done.stderr[-3000:]
    return done.stdout


def test_every_example_script_is_exercised_here():
    scripts = {p.name for p in EXAMPLES.glob("*.py")} - {"shoulder_cases.py"}  # a module of the others
    tested = {"api_tour.py", "cuff_deficiency.py", "supraspinatus_strength.py"}
    assert scripts == tested


def test_api_tour(tmp_path):
    out = _run("api_tour.py", "--out", "tour", "--duration", "0.5", cwd=tmp_path)
    assert "read back bit for bit: True" in out
    assert (tmp_path / "tour" / "intact" / "joint_reaction.png").is_file()
    assert json.loads((tmp_path / "tour" / "loaded" / "summary.json").read_text())["scenario"] == "2 kg in the hand"


def test_cuff_deficiency(tmp_path):
    _run("cuff_deficiency.py", "--out", "cuff", "--max-elevation", "40", "--duration", "0.5", "--no-figures",
         cwd=tmp_path)
    table = json.loads((tmp_path / "cuff" / "cuff_deficiency.json").read_text())
    assert len(table) == 6  # three cuffs, stability condition off and on


@pytest.mark.slow
def test_supraspinatus_strength(tmp_path):
    _run("supraspinatus_strength.py", "--out", "sweep", "--workers", "1", cwd=tmp_path)
    assert (tmp_path / "sweep" / "supraspinatus_strength.png").is_file()
