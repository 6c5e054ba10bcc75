"""The callables of a run: a point callback and mesh (problem) adaptation.

They are keyword arguments of :func:`continuation.continuation`, :func:`continuation.steps`
and (``point_callback`` only) of the natural-parameter functions, not fields of the
options; :class:`Hooks` groups and validates them.  Any of them may raise
:class:`continuation.StopContinuation` to end the branch with ``StopReason.CALLBACK``.
"""
from __future__ import annotations

from dataclasses import dataclass
from typing import TYPE_CHECKING, Any, Callable, Mapping, Optional, Tuple

from ._typing import ArrayLike, FloatArray
from .errors import InvalidOptionError

if TYPE_CHECKING:
    from .options import ContinuationOptions
    from .problem import Problem
    from .results import BranchPoint

__all__ = ["Hooks", "PointCallback", "PolishHook", "AdaptHook", "AdaptationTest", "AdaptationResult"]

#: ``point_callback(u, p, theta) -> mapping str -> float or array, or None``: values recorded with
#: the point (scalars in ``BranchPoint.callback_values``, arrays in ``BranchPoint.arrays``);
#: called for every point, special points included
PointCallback = Callable[[FloatArray, float, FloatArray], Optional[Mapping[str, Any]]]
#: ``polish(point) -> None``: called for every special point once it is recorded (after the
#: point callback); may improve the recorded point in place (u, p, theta, monitors, tangent,
#: callback values, arrays), e.g. re-solve it on a finer discretisation.  The run continues
#: from the engine's own state, not from the polished copy.
PolishHook = Callable[["BranchPoint"], None]
#: what ``adapt`` returns to replace the problem: ``(problem, u, tangent_u or None, theta)``
AdaptationResult = Tuple["Problem", ArrayLike, Optional[ArrayLike], ArrayLike]
#: ``adapt(u, p, tangent, theta) -> AdaptationResult or None`` (``tangent`` of length n + 1);
#: the engine re-converges at fixed p on the returned problem and continues
AdaptHook = Callable[[FloatArray, float, FloatArray, FloatArray], Optional[AdaptationResult]]
#: ``needs_adaptation(u, p, theta) -> bool``: True after an accepted step calls ``adapt``
AdaptationTest = Callable[[FloatArray, float, FloatArray], bool]


def _check_callable(name: str, value: Any) -> None:
    if value is not None and not callable(value):
        raise InvalidOptionError(f"{name} must be callable or None, got {value!r}")


@dataclass(frozen=True)
class Hooks:
    """The callables of one run (validated).

    Attributes
    ----------
    point_callback : PointCallback or None
        ``point_callback(u, p, theta) -> dict[str, float] | None`` recorded with every point.
    adapt : AdaptHook or None
        ``adapt(u, p, tangent, theta)`` returns ``None`` or ``(problem, u, tangent_u, theta)``
        (``tangent_u`` may be ``None``); called every ``options.adapt_every`` accepted steps
        and whenever ``needs_adaptation`` returns True.
    needs_adaptation : AdaptationTest or None
        ``needs_adaptation(u, p, theta) -> bool``, asked after every accepted step.
    polish : PolishHook or None
        ``polish(point)`` for every recorded special point (see :data:`PolishHook`).
    """

    point_callback: Optional[PointCallback] = None
    adapt: Optional[AdaptHook] = None
    needs_adaptation: Optional[AdaptationTest] = None
    polish: Optional[PolishHook] = None

    def __post_init__(self) -> None:
        _check_callable("point_callback", self.point_callback)
        _check_callable("polish", self.polish)
        _check_callable("adapt", self.adapt)
        _check_callable("needs_adaptation", self.needs_adaptation)

    def check(self, options: ContinuationOptions) -> None:
        """Raise InvalidOptionError when the options ask for an adaptation hook that is missing."""
        if self.adapt is None and (options.adapt_every > 0 or self.needs_adaptation is not None):
            raise InvalidOptionError(
                f"adapt must be given when ContinuationOptions.adapt_every > 0 (got {options.adapt_every}) "
                "or needs_adaptation is set")
