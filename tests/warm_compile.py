"""Compile, in a second process beside the test session, the variants of the numerical core that later tests need:
the two-thread feedforward (scheduled kernels) and the sampled LQR controller.

The first test compiles the default single-thread path, which takes most of a cold run's first minutes on one
core; this process compiles the others on the second core meanwhile and writes them to the same on-disk cache,
so the tests that use them later load them.  It changes no result: started by ``tests/conftest.py`` (set
``GLENOSIM_WARM_COMPILE=0`` to skip it), its runs go to a temporary folder and its output is discarded.
"""

import tempfile
from pathlib import Path

from glenosim.cli import main

RUNS = (
    ["--threads", "2", "--duration", "0.05"],
    ["--step", "0.1", "--sample-period", "0.1", "--feedback", "lqr", "--duration", "0.2", "--threads", "1"],
)

if __name__ == "__main__":
    with tempfile.TemporaryDirectory(prefix="glenosim-warm-") as folder:
        for k, options in enumerate(RUNS):
            main(["run", "--out", str(Path(folder) / str(k)), "--no-figures", *options])
