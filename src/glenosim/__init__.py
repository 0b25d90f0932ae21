"""glenosim: forward-dynamics simulation of the human shoulder.

The model geometry shipped with the package is derived from the EPFL shoulder model data set
(Sarshari et al. 2021, Sci Rep 11:20806; Ingram 2015, EPFL thesis).
"""

__version__ = "0.1.0"
