"""Test configuration: the ``slow`` marker (``pytest -m "not slow"`` runs the fast subset in under a minute)."""
from __future__ import annotations

import os
import shutil
import tempfile

import numpy as np

# generated C kernels (DROPLOON_CODEGEN) are cached in a directory of this session, never the user's
_CACHE = tempfile.mkdtemp(prefix="droploon-test-cache-")
os.environ["DROPLOON_CACHE_DIR"] = _CACHE


def pytest_configure(config):
    # floating-point warnings of intentional probes (singular states, NaN residuals) are tested
    # through results, not through NumPy's warnings
    np.seterr(all="warn")


def pytest_unconfigure(config):
    shutil.rmtree(_CACHE, ignore_errors=True)
