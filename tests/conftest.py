"""Test configuration: the ``slow`` marker (``pytest -m "not slow"`` runs the fast subset in under a minute)."""
from __future__ import annotations

import numpy as np


def pytest_configure(config):
    # floating-point warnings of intentional probes (singular states, NaN residuals) are tested
    # through results, not through NumPy's warnings
    np.seterr(all="warn")
