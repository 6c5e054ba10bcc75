"""droploon: continuation and bifurcation analysis of elasto-capillary drops (droploons) on capillaries.

The import packages are ``shells`` (physics and the collocation BVP), ``continuation``
(a generic pseudo-arclength engine), ``analysis`` (post-processing) and ``figures``
(the paper's figures).  This package holds the command-line interface.
"""
from importlib.metadata import PackageNotFoundError, version

try:
    __version__ = version("droploon")
except PackageNotFoundError:  # pragma: no cover - running from a checkout without install
    __version__ = "0.0.0+unknown"
