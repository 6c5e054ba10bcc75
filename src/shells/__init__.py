"""shells: the physics of droploons on capillaries.

Constitutive laws, reference geometry, analytical relations (paper Table 1, the
spherical-sector correction, the annex) and the shape equations in undeformed arclength s0
posed as a CasADi collocation boundary-value problem.
"""
from .laws import (  # noqa: F401
    Law,
    Gibbs,
    NeoHooke,
    CompressibleNeoHooke,
    Hooke,
    NonlinearHooke,
    law_from_name,
    LAW_NAMES,
)
from .geometry import ReferenceSector  # noqa: F401

__version__ = "0.1.0"
from .scene import Scene  # noqa: F401,E402
from .mesh import Discretisation  # noqa: F401,E402
from .solve import solve, solve_all, Solution, ConvergenceError, DEFAULT_DISCRETISATION  # noqa: F401,E402
from .branch import trace, Trace, BranchSettings  # noqa: F401,E402
from .critical import critical_state, CriticalState  # noqa: F401,E402
