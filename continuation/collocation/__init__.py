"""Generic orthogonal collocation for declared boundary-value problems (knows no physics).

A :class:`BVPModel` declares the unknowns, dynamics, boundary conditions, integrals and
observables by name; :func:`compiled_bvp` turns it into CasADi functions (residual, sparse
Jacobian, outputs) for a scheme, degree and number of intervals, built once and reused for
every mesh and parameter value.  Around them: static condensation of the Jacobian
(:class:`CondensedSolver`), one damped Newton (:func:`newton`, :class:`NewtonResult`),
evaluation and transfer of solutions between meshes (:func:`evaluate_states`,
:func:`prolongate`) and de Boor mesh adaptation (:func:`adapted_nodes`).

Modules
-------
model         BVPModel, StageView, EndView
compiled      CompiledBVP, Layout, ParameterLayout, compiled_bvp
scheme        CollocationScheme (Gauss-Legendre, Radau IIA)
mesh          uniform_mesh, equidistribute, check_mesh
condensation  CondensedSolver and its factorisations
newton        newton, NewtonResult, SparseEvaluator, factorize_jacobian
interpolate   evaluate_states, evaluate_algebraic, prolongate
adapt         derivative_jumps, monitor_density, adapted_nodes
codegen       optional generated-C kernels with a disk cache (DROPLOON_CODEGEN; never required)
"""
from .adapt import adapted_nodes, derivative_jumps, monitor_density
from .compiled import CompiledBVP, Layout, ParameterLayout, compiled_bvp
from .condensation import CondensedSolver
from .interpolate import evaluate_algebraic, evaluate_states, locate, prolongate
from .mesh import check_mesh, equidistribute, uniform_mesh
from .model import BVPModel, EndView, StageView
from .newton import NewtonResult, SparseEvaluator, factorize_jacobian, newton
from .scheme import SCHEMES, CollocationScheme, scheme

__all__ = [
    "BVPModel", "StageView", "EndView",
    "CompiledBVP", "Layout", "ParameterLayout", "compiled_bvp",
    "CollocationScheme", "SCHEMES", "scheme",
    "uniform_mesh", "equidistribute", "check_mesh",
    "CondensedSolver",
    "newton", "NewtonResult", "SparseEvaluator", "factorize_jacobian",
    "evaluate_states", "evaluate_algebraic", "locate", "prolongate",
    "derivative_jumps", "monitor_density", "adapted_nodes",
]
