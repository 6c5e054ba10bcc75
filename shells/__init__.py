"""shells: the physics of droploons on capillaries.

Constitutive laws, reference geometry, analytical relations (paper Table 1, the
spherical-sector correction, the annex) and the shape equations in undeformed arclength s0
posed as a CasADi collocation boundary-value problem.
"""
from ._version import __version__  # noqa: F401,E402
from .branch import BranchSettings, Trace, trace  # noqa: F401,E402
from .critical import CriticalState, critical_state  # noqa: F401,E402
from .geometry import ReferenceSector  # noqa: F401
from .laws import (  # noqa: F401
    LAW_NAMES,
    CompressibleNeoHooke,
    Gibbs,
    Hooke,
    Law,
    NeoHooke,
    NonlinearHooke,
    law_from_name,
)
from .mesh import Discretisation  # noqa: F401,E402
from .scene import Scene  # noqa: F401,E402
from .solve import DEFAULT_DISCRETISATION, ConvergenceError, Solution, solve, solve_all  # noqa: F401,E402
