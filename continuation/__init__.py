"""continuation: a generic pseudo-arclength continuation engine for F(u, p[, theta]) = 0.

The engine knows nothing about the physics.  A residual is given as a CasADi ``Function``;
:class:`Problem` builds its derivatives once (sparse J_u, F_p, second derivatives for fold
location).  :func:`continuation` traces a branch with a tangent predictor, a bordered
Newton corrector and adaptive steps, and locates folds (w.r.t. p and w.r.t. monitors),
branch points, user events, targets and parameter bounds.  The result is a :class:`Branch`
that always carries a :class:`StopReason`.

Public contract
---------------
Everything in ``__all__`` is the public API (what ``shells`` and users may rely on);
anything else, including the submodules' other names, may change without notice.

Running
    :func:`continuation`, :func:`steps` (the same run as an iterator of points, a
    :class:`ContinuationRun`), :func:`natural_continuation`, :func:`natural_steps`;
    hooks are keyword arguments (``point_callback``, ``adapt``, ``needs_adaptation``, types
    :data:`PointCallback`, :data:`AdaptHook`, :data:`AdaptationTest`) and may raise
    :class:`StopContinuation`.
Problem and options
    :class:`Problem`, :class:`ContinuationOptions` (numbers and flags only, frozen and
    validated) with nested Newton settings: ``options.newton`` (:class:`NewtonSettings`, the
    corrector) and ``options.locate`` (:class:`LocateSettings`, the location of special
    points).
Results
    :class:`Branch`, :class:`BranchPoint` (``point.special`` is a :class:`SpecialLabel`
    or None; ``point.label`` its display string), :class:`SpecialPoint`,
    :class:`SpecialKind`, :class:`StopReason`.
Linear algebra for structured solvers
    the factorisation protocol (:class:`LinearSolver` factories returning a
    :class:`Factorization`, optionally a :class:`TransposableFactorization`), the SuperLU
    helpers (:func:`superlu_factorize`, :func:`superlu_solve`, :func:`lu_determinant_sign`,
    :func:`permutation_parity`), :class:`BorderedAssembler` / :class:`BorderedLU`, and
    :func:`sparse_jacobian` (CasADi Jacobians with a few dense rows).
Errors
    :class:`DroploonError` (base of all), :class:`SingularMatrixError` (a RuntimeError),
    :class:`InvalidInputError` and :class:`InvalidOptionError` (ValueErrors).
Logging
    the ``continuation`` logger hierarchy (``continuation.palc``, ``continuation.natural``):
    DEBUG for every step and retry, INFO for special points, adaptations and branch ends.

Modules
-------
problem      Problem (CasADi AD once per problem), Linearization
options      ContinuationOptions, NewtonSettings, LocateSettings (validated)
hooks        Hooks and the types of the run's callables
errors       DroploonError and the engine's errors
linalg       factorisation protocol, sparse LU, determinant sign, bordered assembly
sparse_ad    sparse_jacobian
metric       weighted arclength inner product
newton       natural and bordered Newton solvers
predictor    tangent and predictor
stepcontrol  step growth/shrink and branch-jump guard
constraints  scalar constraints closing {F = 0, g = 0}
fold         minimally augmented fold test functions
events       test functions, detection, location
run          BranchRecorder, ContinuationRun (the stepping iterator)
palc         the main loop, :func:`steps`, :func:`continuation`
natural      :func:`natural_steps`, :func:`natural_continuation`
results      Branch, BranchPoint, SpecialPoint, SpecialLabel, SpecialKind, StopReason
"""
from .errors import DroploonError, InvalidInputError, InvalidOptionError, SingularMatrixError
from .external import ExternalProblem
from .hooks import AdaptationTest, AdaptHook, PointCallback, PolishHook
from .linalg import (
    BorderedAssembler,
    BorderedLU,
    Factorization,
    LinearSolver,
    TransposableFactorization,
    lu_determinant_sign,
    permutation_parity,
    superlu_factorize,
    superlu_solve,
)
from .natural import natural_continuation, natural_steps
from .options import ContinuationOptions, LocateSettings, NewtonSettings
from .palc import continuation, steps
from .problem import Problem
from .results import (
    Branch,
    BranchPoint,
    RejectSpecialPoint,
    SpecialKind,
    SpecialLabel,
    SpecialPoint,
    StopContinuation,
    StopReason,
)
from .run import ContinuationRun
from .sparse_ad import sparse_jacobian

__all__ = [
    # running
    "continuation",
    "steps",
    "natural_continuation",
    "natural_steps",
    "ContinuationRun",
    "RejectSpecialPoint",
    "StopContinuation",
    "PointCallback",
    "PolishHook",
    "AdaptHook",
    "AdaptationTest",
    # problem and options
    "Problem",
    "ExternalProblem",
    "ContinuationOptions",
    "NewtonSettings",
    "LocateSettings",
    # results
    "Branch",
    "BranchPoint",
    "SpecialPoint",
    "SpecialLabel",
    "SpecialKind",
    "StopReason",
    # linear algebra for structured solvers
    "Factorization",
    "TransposableFactorization",
    "LinearSolver",
    "BorderedAssembler",
    "BorderedLU",
    "superlu_factorize",
    "superlu_solve",
    "lu_determinant_sign",
    "permutation_parity",
    "sparse_jacobian",
    # errors
    "DroploonError",
    "SingularMatrixError",
    "InvalidInputError",
    "InvalidOptionError",
]
