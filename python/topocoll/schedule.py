"""The scheduler: applying transformations and patches, and loops that mix them.

The strategies (``STRATEGIES``) and the loop are the engine's (``topocoll::apply``,
``topocoll::Loop``); this module gives them their Python shape. Transformations
and patches plug in through :class:`Rewriting` (what compiles against a complex)
and :class:`CompiledRewriting` (what applies), so that the scheduler needs neither
module (they are re-exported by :mod:`topocoll.rules`).
"""

from __future__ import annotations

import dataclasses
from collections.abc import Mapping
from typing import Any, Callable

import numpy as np
import numpy.typing as npt

from . import _core
from .complex import Complex

__all__ = ["STRATEGIES", "ApplyResult", "CompiledRewriting", "Loop", "Rewriting", "apply"]

#: The strategies of the scheduler, as the engine names them.
STRATEGIES: tuple[str, ...] = tuple(_core.strategies())

#: Cell ids given to and returned by the Python API are int64 (the engine's CellId).
CellIds = npt.NDArray[np.int64]


@dataclasses.dataclass(eq=False)
class ApplyResult:
    """What an apply did."""

    steps: int  #: steps taken
    fixpoint: bool  #: the last step found no match
    applied: list[int]  #: matches rewritten, per rule
    time: float  #: gillespie: the simulated time elapsed
    #: Per dimension d (0..3), the new id of every d-cell of the complex as it was
    #: before the last step that changed the topology (-1: removed; merged cells share
    #: their survivor's id), as int64 arrays. Empty if no step changed the topology
    #: (transformations never do).
    renamed: tuple[CellIds, ...] = ()

    def __eq__(self, other: object) -> bool:
        # The dataclass's == would compare the arrays of ``renamed`` elementwise.
        if not isinstance(other, ApplyResult):
            return NotImplemented
        return (
            (self.steps, self.fixpoint, self.applied, self.time)
            == (
                other.steps,
                other.fixpoint,
                other.applied,
                other.time,
            )
            and len(self.renamed) == len(other.renamed)
            and all(np.array_equal(a, b) for a, b in zip(self.renamed, other.renamed))
        )


def _result(r: dict[str, Any]) -> ApplyResult:
    renamed = tuple(np.asarray(ids, dtype=np.int64) for ids in r["renamed"])
    return ApplyResult(int(r["steps"]), bool(r["fixpoint"]), [int(a) for a in r["applied"]], float(r["time"]), renamed)


def _check_strategy(strategy: str) -> str:
    if strategy not in STRATEGIES:
        raise ValueError(f"unknown strategy {strategy!r} (one of {', '.join(STRATEGIES)})")
    return strategy


def _check_count(name: str, value: int) -> int:
    # Not int(value) first: int(inf) raises OverflowError, int("3") accepts a string.
    if isinstance(value, (bool, np.bool_)) or not isinstance(value, (int, np.integer, float, np.floating)):
        raise TypeError(f"{name} = {value!r} must be a non-negative integer")
    if not np.isfinite(value) or int(value) != value or value < 0:
        raise ValueError(f"{name} = {value} must be a non-negative integer")
    return int(value)


class CompiledRewriting:
    """A transformation or a patch compiled against a complex's fields: what the
    scheduler applies. ``_engine`` is the engine's compiled object."""

    _engine: Any

    def apply(
        self,
        complex: Complex,
        iterations: int = 1,
        *,
        strategy: str = "maximal_parallel",
        seed: int = 0,
        threads: int = 0,
        until_fixpoint: bool = False,
        parameters: Mapping[str, Any] | None = None,
        progress: Callable[[int], Any] | None = None,
        every: int = 100,
        first_step: int = 0,
    ) -> ApplyResult:
        raise NotImplementedError


class Rewriting:
    """A transformation or a patch as written: it compiles against a complex."""

    def compile(self, complex: Complex) -> CompiledRewriting:
        raise NotImplementedError

    def apply(self, complex: Complex, iterations: int = 1, **options: Any) -> ApplyResult:
        raise NotImplementedError


#: An action of a loop: ``f(complex, step)``.
Action = Callable[[Complex, int], Any]

_LOOP_OPTIONS = {"strategy", "seed", "parameters", "threads"}


class Loop:
    """Several transformations, each with its own strategy, and Python actions, in
    one simulation loop: every step runs each entry whose period divides the step
    number, in the order they were added (the engine's ``topocoll::Loop``).
    """

    def __init__(self, complex: Complex):
        self.complex = complex
        self._loop = _core.Loop(complex._c)
        self._entries: list[Any] = []  # the compiled objects and actions the engine's loop refers to

    @property
    def step(self) -> int:
        """The number of the next step (steps run so far)."""
        return int(self._loop.step)

    @property
    def time(self) -> float:
        """The simulated time the gillespie entries advanced."""
        return float(self._loop.time)

    def add(self, what: Rewriting | CompiledRewriting | Action, *, period: int = 1, **options: Any) -> Loop:
        """Adds a transformation or a patch (with apply options: strategy, seed,
        parameters, threads) or an action ``f(complex, step)``, run every ``period``
        steps."""
        if int(period) != period or period < 1:
            raise ValueError(f"period = {period} must be an integer >= 1")
        if isinstance(what, Rewriting):
            what = what.compile(self.complex)
        if isinstance(what, CompiledRewriting):
            self._add_compiled(what, int(period), options)
        elif callable(what):
            action = what
            self._loop.add_action(lambda _c, step: action(self.complex, step), int(period))
        else:
            raise TypeError("Loop.add takes a transformation, a patch or a function(complex, step)")
        self._entries.append(what)
        return self

    def _add_compiled(self, what: CompiledRewriting, period: int, options: Mapping[str, Any]) -> None:
        bad = set(options) - _LOOP_OPTIONS
        if bad:
            raise TypeError(f"Loop.add: unknown options {sorted(bad)}")
        self._loop.add(
            what._engine,
            strategy=_check_strategy(options.get("strategy", "maximal_parallel")),
            seed=int(options.get("seed", 0)),
            threads=int(options.get("threads", 0)),
            parameters=dict(options.get("parameters") or {}),
            period=period,
        )

    def run(self, steps: int, progress: Callable[[int], Any] | None = None) -> list[int]:
        """Runs ``steps`` steps; returns the matches rewritten per entry (0 for actions).
        ``progress(1)`` is called after every step."""
        steps = _check_count("steps", steps)
        if progress is None:
            return [int(a) for a in self._loop.run(steps)]
        applied = [0] * len(self._entries)
        for _ in range(steps):
            applied = [a + int(b) for a, b in zip(applied, self._loop.run(1))]
            progress(1)
        return applied


def apply(complex: Complex, what: Rewriting | CompiledRewriting, iterations: int = 1, **options: Any) -> ApplyResult:
    """Applies a transformation or a patch (compiled or not) to ``complex``:
    ``what.apply(complex, iterations, **options)``, with the options of
    :meth:`CompiledTransformation.apply` (strategy, seed, threads, until_fixpoint,
    parameters, progress, every, first_step)."""
    if not isinstance(what, (Rewriting, CompiledRewriting)):
        raise TypeError(f"apply takes a transformation or a patch, not a {type(what).__name__}")
    return what.apply(complex, iterations, **options)
