"""glenosim: forward-dynamics simulation of the human shoulder.

The scripting story (docs/api.md)::

    import glenosim as gs

    model = gs.load_model("default")                 # or a model file path
    result = gs.simulate(model, gs.paper_motion(), gs.Settings(step=0.01))
    table = result.to_pandas()                       # every series, SI units in the column labels
    result.plot("figures")                           # the run's figures
    result.write("out")                              # the run folder glenosim run writes
    again = gs.Result.read("out")                    # the same arrays, bit for bit

The model geometry shipped with the package is derived from the EPFL shoulder model data set
(Sarshari et al. 2021, Sci Rep 11:20806; Ingram 2015, EPFL thesis).

Importing glenosim points numba's compiled cache at a per-user folder (:mod:`glenosim._native.cache`) unless
``NUMBA_CACHE_DIR`` is set, and has numba compile at optimization level 1 unless ``NUMBA_OPT`` is set.  The names
below load on first use, so that ``import glenosim`` stays quick.
"""

from typing import TYPE_CHECKING

from glenosim._native.cache import configure_cache, configure_optimization
from glenosim._version import __version__ as __version__

configure_optimization()  # first: the cache folder's key names the level
configure_cache()

_API = {
    "load_model": "glenosim.model.load",
    "Model": "glenosim.model.spec",
    "Reference": "glenosim.motion.reference",
    "paper_motion": "glenosim.motion.library",
    "read_motion": "glenosim.motion.files",
    "Settings": "glenosim.simulation.settings",
    "simulate": "glenosim.simulation.simulate",
    "Result": "glenosim.results.result",
    "InputError": "glenosim.errors",
}
"""Public name -> the module that defines it."""

__all__ = ["InputError", "Model", "Reference", "Result", "Settings", "__version__", "load_model", "paper_motion",
           "read_motion", "simulate"]

if TYPE_CHECKING:
    from glenosim.errors import InputError
    from glenosim.model.load import load_model
    from glenosim.model.spec import Model
    from glenosim.motion.files import read_motion
    from glenosim.motion.library import paper_motion
    from glenosim.motion.reference import Reference
    from glenosim.results.result import Result
    from glenosim.simulation.settings import Settings
    from glenosim.simulation.simulate import simulate


def __getattr__(name):
    if name not in _API:
        raise AttributeError(f"module 'glenosim' has no attribute {name!r}")
    import importlib

    value = getattr(importlib.import_module(_API[name]), name)
    globals()[name] = value
    return value


def __dir__():
    return sorted(set(globals()) | set(_API))
