"""droploon: continuation and bifurcation analysis of elasto-capillary drops (droploons) on capillaries.

The import packages are ``shells`` (physics and the collocation BVP), ``continuation``
(a generic pseudo-arclength engine), ``analysis`` (post-processing) and ``figures``
(the paper's figures).  This package holds the command-line interface.
"""
from shells._version import __version__  # noqa: F401
