"""continuation: a generic pseudo-arclength continuation engine for F(u, p[, theta]) = 0.

The engine knows nothing about the physics.  A residual is given as a CasADi ``Function``;
:class:`Problem` builds its derivatives once (sparse J_u, F_p, second derivatives for fold
location).  :func:`continuation` traces a branch with a tangent predictor, a bordered
Newton corrector and adaptive steps, and locates folds (w.r.t. p and w.r.t. monitors),
branch points, user events, targets and parameter bounds.  The result is a :class:`Branch`
that always carries a :class:`StopReason`.

Modules
-------
problem      Problem (CasADi AD once per problem), Linearization
options      ContinuationOptions (validated)
linalg       sparse LU, determinant sign, bordered assembly
metric       weighted arclength inner product
newton       natural and bordered Newton solvers
predictor    tangent and predictor
stepcontrol  step growth/shrink and branch-jump guard
constraints  scalar constraints closing {F = 0, g = 0}
fold         minimally augmented fold test functions
events       test functions, detection, location
palc         the main loop, :func:`continuation`
natural      :func:`natural_continuation`
results      Branch, BranchPoint, SpecialPoint, StopReason
"""
from .natural import natural_continuation
from .options import ContinuationOptions
from .palc import continuation
from .problem import Problem
from .results import Branch, BranchPoint, SpecialPoint, StopContinuation, StopReason

__all__ = [
    "Problem",
    "ContinuationOptions",
    "continuation",
    "natural_continuation",
    "Branch",
    "BranchPoint",
    "SpecialPoint",
    "StopReason",
    "StopContinuation",
]
