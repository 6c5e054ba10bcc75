"""Type aliases shared by the modules of the engine (not part of the public API)."""
from __future__ import annotations

from typing import Any

import numpy as np
import numpy.typing as npt

#: a float64 array (vectors and matrices of the engine)
FloatArray = npt.NDArray[np.float64]
#: an integer array (sparsity patterns, permutations)
IntArray = npt.NDArray[np.integer[Any]]
#: anything numpy converts to a float array
ArrayLike = npt.ArrayLike
#: a CasADi symbolic expression (``casadi.SX`` or ``casadi.MX``); typed loosely because the
#: engine builds the same graphs with either symbol type
Expression = Any
