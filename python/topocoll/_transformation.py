"""Path transformations: rules ``pattern => replacement`` over paths of n-cells
(see :mod:`topocoll.rules`, which re-exports them)."""

from __future__ import annotations

from collections.abc import Iterable, Mapping, Sequence
from typing import Any, Callable

import numpy as np

from . import _core
from ._expr import Expr, _as_expr, _Fusion, _Scope, _Var, sym
from .complex import Complex
from .schedule import ApplyResult, CompiledRewriting, Rewriting, _check_count, _check_strategy, _result

__all__ = ["CompiledTransformation", "Rule", "Transformation", "rule"]


def _pattern_element(p: Any, where: str) -> _Var:
    if isinstance(p, _Var):
        return p
    if isinstance(p, str) and p.startswith("'") and len(p) > 1:
        return sym(p[1:])
    raise TypeError(f'{where}: {p!r} is not a pattern element (R.var(...), "\'symbol", R._)')


class Rule:
    """A rule ``pattern => replacement`` (see :func:`rule`)."""

    def __init__(
        self,
        pattern: Sequence[Any],
        replacement: Sequence[Any] | Callable[..., Any],
        *,
        guard: None | Expr | Callable[..., bool] = None,
        rate: float = 1.0,
        name: str = "",
    ):
        self.name = name
        self.pattern = [_pattern_element(p, f"rule {name or '?'}") for p in pattern]
        self.replacement = replacement
        self.guard = guard
        self.rate = float(rate)

    def _lower(self, position: int) -> _core.Rule:
        where = f"rule '{self.name}'" if self.name else f"rule {position + 1}"
        scope = _Scope(self.pattern, where)
        r = _core.Rule()
        r.name = self.name
        r.rate = self.rate
        elements = []
        for _k, v in enumerate(self.pattern):
            e = _core.Element()
            e.name = v._name
            e.symbol = v._symbol
            e.record_type = v._type
            e.min_repeat, e.max_repeat = v._min, v._max
            if v._test is not None:
                e.test = scope.lower(_as_expr(v._test(v)))
            elements.append(e)
        r.pattern = elements
        if self.guard is not None:
            if isinstance(self.guard, Expr):
                r.guard = scope.lower(self.guard)
            elif callable(self.guard):
                user_guard = self.guard
                r.set_guard_function(lambda core, cells: bool(user_guard(Complex(core), cells)))
            else:
                raise TypeError(f"{where}: a guard is an expression or a function(complex, cells) -> bool")
        if callable(self.replacement) and not isinstance(self.replacement, (list, tuple)):
            fn = self.replacement

            def call(core: Any, cells: np.ndarray) -> list[dict[str, Any]]:
                out = fn(Complex(core), cells)
                return [{k: _symbol_value(v) for k, v in dict(d).items()} for d in out]

            r.set_function(call)
        else:
            r.replacement = [self._replacement(k, item, scope, where) for k, item in enumerate(self.replacement)]
        return r

    def _replacement(self, k: int, item: Any, scope: _Scope, where: str) -> Any:
        if isinstance(item, _Fusion):
            if k >= len(self.pattern) or item.var is not self.pattern[k]:
                raise ValueError(
                    f"{where}, replacement {k}: {item.var._label()} + {{...}} fuses into another "
                    f"element than the one at position {k}"
                )
            return _core.Replacement.fuse([(n, scope.lower(_as_expr(v))) for n, v in item.fields.items()])
        if isinstance(item, _Var):
            if k < len(self.pattern) and item is self.pattern[k]:
                return _core.Replacement.keep()
            return _core.Replacement.copy(scope.index(item))
        if isinstance(item, Mapping):
            return _core.Replacement.record([(n, scope.lower(_as_expr(v))) for n, v in item.items()])
        return _core.Replacement.value(scope.lower(_as_expr(item)))


def _symbol_value(v: Any) -> Any:
    if isinstance(v, str) and v.startswith("'") and len(v) > 1:
        return _core.Symbol(v[1:])
    return v


def rule(
    pattern: Sequence[Any],
    replacement: Sequence[Any] | Callable[..., Any],
    *,
    guard: None | Expr | Callable[..., bool] = None,
    rate: float = 1.0,
    name: str = "",
) -> Rule:
    """``pattern => replacement``.

    ``replacement`` has one entry per pattern element: the element itself (its value
    kept), ``x + {"f": expr}`` (fusion), ``{"f": expr}`` (a new record), another
    element (its value copied), or a value (a symbol ``"'cell"``, a number, an
    expression) written to the value field. Or a function ``f(complex, cells)``
    returning one dict per matched cell (``cells``: int64 array in path order).
    ``guard``: an expression over the elements, or ``f(complex, cells) -> bool``.
    ``rate``: the rule's rate for the gillespie strategy.
    """
    return Rule(pattern, replacement, guard=guard, rate=rate, name=name)


class CompiledTransformation(CompiledRewriting):
    """A transformation compiled against a complex's fields: plans made, types checked.

    It applies to any complex with the fields it reads.
    """

    def __init__(self, source: Transformation, core: _core.CompiledTransformation):
        self.source = source
        self._t = core
        self._engine = core

    def explain(self) -> str:
        """The plan of every rule: the anchor and why, the extension, the tests."""
        return self._t.explain()

    @property
    def created_fields(self) -> list[tuple[str, str]]:
        """The fields the replacements add (name, type), on the n-cells."""
        return self._t.created_fields()

    def matches(
        self, complex: Complex, rule: int = 0, *, parameters: Mapping[str, Any] | None = None, threads: int = 0
    ) -> list[np.ndarray]:
        """The matches of one rule, each an int64 array of cells in path order."""
        return self._t.match(complex._c, rule, dict(parameters or {}), threads)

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
        """Applies the transformation ``iterations`` times (with ``until_fixpoint``, at
        most that many, stopping after the first step that finds no match).

        ``strategy``: ``maximal_parallel`` (a maximal set of non-overlapping matches
        per step, rules in order, ties broken by ``seed``), ``sequential`` (one
        match per step, chosen by ``seed``) or ``gillespie`` (exact stochastic
        simulation with the rules' rates; ``ApplyResult.time`` is the time elapsed).
        Results do not depend on ``threads`` (0: every core). ``progress(n)`` is
        called every ``every`` steps with the steps done since its last call
        (tqdm's ``update``); Ctrl-C stops the run there with KeyboardInterrupt.
        """
        r = _core.apply(
            complex._c,
            self._t,
            _check_strategy(strategy),
            _check_count("iterations", iterations),
            bool(until_fixpoint),
            int(seed),
            int(first_step),
            int(threads),
            dict(parameters or {}),
            progress,
            int(every),
        )
        return _result(r)


class Transformation(Rewriting):
    """An ``<n, p>`` path transformation: its rules are tried in order.

    Parameters
    ----------
    name : str
        For messages.
    n : int
        The dimension of the matched cells.
    p : int, optional
        The neighbourhood: consecutive cells of a path share a p-cell (p < n) or
        bound a common p-cell (p > n). Default: n - 1 (n + 1 for vertices).
    rules : sequence of Rule
    parameters : dict, optional
        Names with default values, read with ``R.param(name)`` (the paper's
        ``[delta_t = 0.01]``); override them per apply.
    value_field : str
        Where symbol tests read, and bare values write (default ``"value"``).
    """

    def __init__(
        self,
        name: str,
        n: int,
        p: int | None = None,
        rules: Iterable[Rule] = (),
        *,
        parameters: Mapping[str, Any] | None = None,
        value_field: str = "value",
    ):
        self.name = name
        self.n = int(n)
        self.p = (self.n - 1 if self.n > 0 else 1) if p is None else int(p)
        self.rules = list(rules)
        self.parameters = dict(parameters or {})
        self.value_field = value_field

    def _lower(self) -> _core.Transformation:
        t = _core.Transformation()
        t.name = self.name
        t.n = self.n
        t.p = self.p
        t.value_field = self.value_field
        t.set_parameters(self.parameters)
        t.rules = [r._lower(k) for k, r in enumerate(self.rules)]
        return t

    def compile(self, complex: Complex) -> CompiledTransformation:
        """Compiles against the fields ``complex`` has, adding those the replacements
        create (absent until written). Rule errors raise here."""
        return CompiledTransformation(self, _core.CompiledTransformation(self._lower(), complex._c))

    def explain(self, complex: Complex) -> str:
        return self.compile(complex).explain()

    def apply(self, complex: Complex, iterations: int = 1, **options: Any) -> ApplyResult:
        """Compiles and applies; see :meth:`CompiledTransformation.apply`. To apply
        step after step, compile once and apply the compiled transformation."""
        return self.compile(complex).apply(complex, iterations, **options)


class _Built(Transformation):
    """A transformation of the engine's model library (already in IR form)."""

    def __init__(self, core: _core.Transformation):
        super().__init__(core.name, core.n, core.p)
        self._core = core

    def _lower(self) -> _core.Transformation:
        return self._core
