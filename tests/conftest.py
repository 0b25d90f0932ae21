"""pytest configuration: the ``--runslow`` flag, and a second process that compiles part of the numerical core
while the session starts (``tests/warm_compile.py``; shared paths and helpers live in ``tests/support.py``)."""

import os
import subprocess
import sys
from pathlib import Path

import pytest

WARM_COMPILE = Path(__file__).with_name("warm_compile.py")


def pytest_addoption(parser):
    parser.addoption("--runslow", action="store_true", default=False, help="also run tests marked slow")


def pytest_collection_modifyitems(config, items):
    if config.getoption("--runslow"):
        return
    skip_slow = pytest.mark.skip(reason="slow: run with --runslow")
    for item in items:
        if "slow" in item.keywords:
            item.add_marker(skip_slow)


def pytest_sessionstart(session):
    if os.environ.get("GLENOSIM_WARM_COMPILE", "1") == "0":
        return
    session.config.warm_compile = subprocess.Popen([sys.executable, str(WARM_COMPILE)], stdout=subprocess.DEVNULL,
                                                   stderr=subprocess.DEVNULL)


def pytest_sessionfinish(session):
    warm = getattr(session.config, "warm_compile", None)
    if warm is not None and warm.poll() is None:
        warm.kill()  # SIGTERM waits for the compilation under way; numba writes each cache file whole (rename)
        warm.wait()
