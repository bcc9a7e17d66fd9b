"""Transformations: rewriting rules on topological collections, as in MGS.

An ``<n, p>`` path transformation has rules ``pattern => replacement``: a pattern is
a sequence of elements matching a path of n-cells, consecutive ones p-neighbours,
never visiting a cell twice; the replacement gives one value per element. The
paper's token transformation::

    import topocoll as tc
    from topocoll import rules as R

    token = R.Transformation("token", n=3, p=2, rules=[
        R.rule(["'back", "'token", "'cell"], ["'cell", "'back", "'token"]),
        R.rule(["'back", "'token"], ["'token", "'back"]),
    ])
    s = tc.sheet(20, 2)
    ...                                  # a symbol field "value" on the volumes
    token.apply(s, iterations=10)

and Conway's Game of Life with a fold over the neighbours::

    c = R.var("c")
    alive = R.neighborsfold(c, init={"n": 0},
                            step=lambda acc, item: {"n": acc.n + R.if_(item.alive, 1, 0)})
    life = R.Transformation("life", n=2, p=0, rules=[
        R.rule([c], [c + {"alive": (alive.n == 3) | (c.alive & (alive.n == 2))}])])

Elements: ``R.var("x")`` (any cell, its value bound to x), ``R.var("e", type="Edge")``
(a record type), ``R.var("x", test=lambda x: x.u > 0)``, ``"'token"`` or
``R.sym("token")`` (the value field holds this symbol), ``R._`` (anything), and
``R.plus(x)``, ``R.star(x)``, ``R.repeat(x, lo, hi)`` for runs.

Expressions: ``x.u`` (a field of a matched element), ``R.self_[e.vi].px`` (a field of
the cell a cell field refers to: MGS's ``self.(e.vi).px``), ``R.cell(x)`` (the cell
itself), ``R.param("delta_t")``, numbers, ``+ - * /``, comparisons, ``&  |  ~``,
``R.if_(c, a, b)``, ``R.sqrt``, ``R.abs_``, ``R.minimum``, ``R.maximum``, and the
folds ``R.neighborsfold``, ``R.facesfold``, ``R.cofacesfold``. Built from these, a
right-hand side runs in C++ without calling back into Python; a Python function
``f(complex, cells) -> [dict, ...]`` is the flexible (slower) alternative.

Patch transformations (rewriting the topology itself: merge, split, remove,
contract cells) are :class:`Patch` (see :mod:`topocoll.patches`, re-exported here),
applied like transformations, also with :func:`apply`.

Errors in rules (a replacement of the wrong length, an unknown field or parameter,
a type mismatch, a fold over a dimension that does not exist, an invalid p) are
raised when the transformation is compiled, naming the rule and the element.
"""

from __future__ import annotations

import dataclasses
from collections.abc import Iterable, Mapping, Sequence
from typing import Any, Callable

import numpy as np

from . import _core
from .complex import Complex

__all__ = [
    "ApplyResult",
    "Clause",
    "CompiledPatch",
    "CompiledTransformation",
    "Created",
    "Expr",
    "Loop",
    "Patch",
    "Rule",
    "STRATEGIES",
    "Subdivision",
    "Transformation",
    "abs_",
    "apply",
    "cell",
    "cofacesfold",
    "cos",
    "exp",
    "facesfold",
    "if_",
    "incidentfold",
    "log",
    "maximum",
    "minimum",
    "models",
    "neighborsfold",
    "param",
    "plus",
    "repeat",
    "rule",
    "self_",
    "sin",
    "sqrt",
    "star",
    "sym",
    "to_float",
    "var",
]

#: The strategies of the scheduler.
STRATEGIES = ("maximal_parallel", "sequential", "gillespie")


# -- Expressions ---------------------------------------------------------------------


class Expr:
    """An expression of a rule: built with operators, lowered to the engine's IR."""

    __slots__ = ()
    __hash__ = None  # type: ignore[assignment]  # == builds an expression

    def _lower(self, scope: _Scope) -> Any:
        raise NotImplementedError

    # Arithmetic
    def __add__(self, other: Any) -> Expr:
        return _Binary("add", self, other)

    def __radd__(self, other: Any) -> Expr:
        return _Binary("add", other, self)

    def __sub__(self, other: Any) -> Expr:
        return _Binary("sub", self, other)

    def __rsub__(self, other: Any) -> Expr:
        return _Binary("sub", other, self)

    def __mul__(self, other: Any) -> Expr:
        return _Binary("mul", self, other)

    def __rmul__(self, other: Any) -> Expr:
        return _Binary("mul", other, self)

    def __truediv__(self, other: Any) -> Expr:
        return _Binary("div", self, other)

    def __rtruediv__(self, other: Any) -> Expr:
        return _Binary("div", other, self)

    def __neg__(self) -> Expr:
        return _Unary("neg", self)

    # Comparisons and logic
    def __eq__(self, other: Any) -> Expr:  # type: ignore[override]
        return _Binary("eq", self, other)

    def __ne__(self, other: Any) -> Expr:  # type: ignore[override]
        return _Binary("ne", self, other)

    def __lt__(self, other: Any) -> Expr:
        return _Binary("lt", self, other)

    def __le__(self, other: Any) -> Expr:
        return _Binary("le", self, other)

    def __gt__(self, other: Any) -> Expr:
        return _Binary("gt", self, other)

    def __ge__(self, other: Any) -> Expr:
        return _Binary("ge", self, other)

    def __and__(self, other: Any) -> Expr:
        return _Binary("logical_and", self, other)

    def __rand__(self, other: Any) -> Expr:
        return _Binary("logical_and", other, self)

    def __or__(self, other: Any) -> Expr:
        return _Binary("logical_or", self, other)

    def __ror__(self, other: Any) -> Expr:
        return _Binary("logical_or", other, self)

    def __invert__(self) -> Expr:
        return _Unary("logical_not", self)

    def __bool__(self) -> bool:
        raise TypeError(
            "a rule expression has no truth value in Python: use & | ~ and R.if_(c, a, b), not and/or/not/if"
        )


def _as_expr(value: Any) -> Expr:
    if isinstance(value, Expr):
        return value
    if isinstance(value, _Var):
        raise TypeError(
            f"element {value._label()} used as a value: read one of its fields (x.u), or R.cell(x) for the cell"
        )
    if isinstance(value, str):
        if value.startswith("'") and len(value) > 1:
            return _Symbol(value[1:])
        raise TypeError(f'the string {value!r} is not an expression; a symbol is written "\'name"')
    if isinstance(value, _core.Symbol):
        return _Symbol(value.name)
    if isinstance(value, (bool, np.bool_)):
        return _Const(bool(value))
    if isinstance(value, (int, np.integer)):
        return _Const(int(value))
    if isinstance(value, (float, np.floating)):
        return _Const(float(value))
    if isinstance(value, _core.CellRef):
        return _Const(value)
    raise TypeError(f"cannot use a {type(value).__name__} in a rule expression")


class _Const(Expr):
    __slots__ = ("value",)

    def __init__(self, value: Any):
        self.value = value

    def _lower(self, scope: _Scope) -> Any:
        return _core.expr_constant(self.value)


class _Symbol(Expr):
    __slots__ = ("name",)

    def __init__(self, name: str):
        self.name = name

    def _lower(self, scope: _Scope) -> Any:
        return _core.expr_symbol(self.name)


class _Param(Expr):
    __slots__ = ("name",)

    def __init__(self, name: str):
        self.name = name

    def _lower(self, scope: _Scope) -> Any:
        return _core.expr_parameter(self.name)


class _Field(Expr):
    __slots__ = ("var", "name")

    def __init__(self, var: _Var, name: str):
        self.var = var
        self.name = name

    def _lower(self, scope: _Scope) -> Any:
        return _core.expr_field(scope.index(self.var), self.name)


class _CellOf(Expr):
    __slots__ = ("var",)

    def __init__(self, var: _Var):
        self.var = var

    def _lower(self, scope: _Scope) -> Any:
        return _core.expr_cell(scope.index(self.var))


class _CellField(Expr):
    __slots__ = ("ref", "name")

    def __init__(self, ref: Expr, name: str):
        self.ref = ref
        self.name = name

    def _lower(self, scope: _Scope) -> Any:
        return _core.expr_cell_field(scope.lower(self.ref), self.name)


class _Unary(Expr):
    __slots__ = ("op", "a")

    def __init__(self, op: str, a: Any):
        self.op = op
        self.a = _as_expr(a)

    def _lower(self, scope: _Scope) -> Any:
        return _core.expr_unary(getattr(_core.Op, self.op), scope.lower(self.a))


class _Binary(Expr):
    __slots__ = ("op", "a", "b")

    def __init__(self, op: str, a: Any, b: Any):
        self.op = op
        self.a = _as_expr(a)
        self.b = _as_expr(b)

    def _lower(self, scope: _Scope) -> Any:
        return _core.expr_binary(getattr(_core.Op, self.op), scope.lower(self.a), scope.lower(self.b))


class _Select(Expr):
    __slots__ = ("c", "a", "b")

    def __init__(self, c: Any, a: Any, b: Any):
        self.c, self.a, self.b = _as_expr(c), _as_expr(a), _as_expr(b)

    def _lower(self, scope: _Scope) -> Any:
        return _core.expr_select(scope.lower(self.c), scope.lower(self.a), scope.lower(self.b))


class _Accumulator(Expr):
    __slots__ = ("name",)

    def __init__(self, name: str):
        self.name = name

    def _lower(self, scope: _Scope) -> Any:
        return _core.expr_accumulator(self.name)


class _ItemField(Expr):
    __slots__ = ("name",)

    def __init__(self, name: str):
        self.name = name

    def _lower(self, scope: _Scope) -> Any:
        return _core.expr_item_field(self.name)


class _ItemCell(Expr):
    __slots__ = ()

    def _lower(self, scope: _Scope) -> Any:
        return _core.expr_item_cell()


class _Proxy:
    """acc.name, item.name inside a fold's step."""

    __slots__ = ("_make",)

    def __init__(self, make: Callable[[str], Expr]):
        object.__setattr__(self, "_make", make)

    def __getattr__(self, name: str) -> Expr:
        if name.startswith("__"):
            raise AttributeError(name)
        return self._make(name)

    def __getitem__(self, name: str) -> Expr:
        return self._make(name)


class _Item(_Proxy):
    """The cell a fold visits: ``item.u`` is its field u; ``R.cell(item)`` the cell."""

    __slots__ = ()

    def __init__(self) -> None:
        super().__init__(_ItemField)


class Fold(Expr):
    """A fold over the neighbours, faces or cofaces of a matched element.

    ``fold.name`` is the final value of its accumulator field ``name``.
    """

    __slots__ = ("over", "var", "names", "init", "step", "_dim")

    def __init__(
        self,
        over: str,
        var: _Var,
        init: Mapping[str, Any],
        step: Callable[[Any, Any], Mapping[str, Any]],
        dim: int = -1,
    ):
        if not isinstance(var, _Var):
            raise TypeError("a fold runs over the cells incident to a pattern element (R.var)")
        if not init:
            raise ValueError("a fold needs at least one accumulator field in init")
        self.over = over
        self.var = var
        self._dim = int(dim)  # incident folds: the dimension visited
        self.names = list(init)
        self.init = [_as_expr(v) for v in init.values()]
        stepped = step(_Proxy(_Accumulator), _Item())
        if not isinstance(stepped, Mapping):
            raise TypeError("a fold's step returns a dict {accumulator field: expression}")
        missing = [n for n in self.names if n not in stepped]
        extra = [n for n in stepped if n not in self.names]
        if missing or extra:
            raise ValueError(
                f"a fold's step must give every accumulator field {self.names}; missing {missing}, unknown {extra}"
            )
        self.step = [_as_expr(stepped[n]) for n in self.names]

    def __getattr__(self, name: str) -> Expr:
        if name.startswith("__"):
            raise AttributeError(name)
        return _FoldResult(self, name)

    def _lower(self, scope: _Scope) -> Any:
        return scope.fold(self)


class _FoldResult(Expr):
    __slots__ = ("fold", "name")

    def __init__(self, fold: Fold, name: str):
        self.fold = fold
        self.name = name

    def _lower(self, scope: _Scope) -> Any:
        return _core.expr_fold_result(scope.lower(self.fold), self.name)


def neighborsfold(x: _Var, init: Mapping[str, Any], step: Callable[[Any, Any], Mapping[str, Any]]) -> Fold:
    """Folds the p-neighbours of element ``x`` (increasing id order).

    ``init`` maps accumulator fields to their initial values; ``step(acc, item)``
    returns their next values from ``acc.<field>`` and the visited cell's fields
    ``item.<field>``. Read the results as ``fold.<field>``.
    """
    return Fold("neighbors", x, init, step)


def facesfold(x: _Var, init: Mapping[str, Any], step: Callable[[Any, Any], Mapping[str, Any]]) -> Fold:
    """Folds the faces of element ``x``; see :func:`neighborsfold`."""
    return Fold("faces", x, init, step)


def cofacesfold(x: _Var, init: Mapping[str, Any], step: Callable[[Any, Any], Mapping[str, Any]]) -> Fold:
    """Folds the cofaces of element ``x`` (the paper's integration); see :func:`neighborsfold`."""
    return Fold("cofaces", x, init, step)


def incidentfold(x: _Var, dim: int, init: Mapping[str, Any], step: Callable[[Any, Any], Mapping[str, Any]]) -> Fold:
    """Folds the cells of dimension ``dim`` incident to element ``x`` (for a vertex and
    ``dim = 2``: the 2-cells around it; for a 2-cell and ``dim = 0``: its vertices),
    in increasing id order; see :func:`neighborsfold`."""
    return Fold("incident", x, init, step, dim)


class _SelfCells:
    """``R.self_[ref].name``: the field ``name`` of the cell ``ref`` refers to (MGS's self.(ref).name)."""

    def __getitem__(self, ref: Any) -> _Proxy:
        r = _as_expr(ref)
        return _Proxy(lambda name: _CellField(r, name))


#: MGS's ``self``: ``R.self_[e.vi].px`` reads px of the vertex e.vi refers to.
self_ = _SelfCells()


def cell(x: Any) -> Expr:
    """The cell of a matched element (or of a fold's visited cell), as a cell reference."""
    if isinstance(x, _Var):
        return _CellOf(x)
    if isinstance(x, _Item):
        return _ItemCell()
    raise TypeError("R.cell takes a pattern element or a fold's item")


def param(name: str) -> Expr:
    """A parameter of the transformation (declared in ``parameters=``)."""
    return _Param(name)


def if_(condition: Any, then: Any, otherwise: Any) -> Expr:
    """``if condition then a else b``, row by row."""
    return _Select(condition, then, otherwise)


def sqrt(x: Any) -> Expr:
    return _Unary("sqrt", x)


def abs_(x: Any) -> Expr:
    return _Unary("abs", x)


def to_float(x: Any) -> Expr:
    return _Unary("to_float", x)


def cos(x: Any) -> Expr:
    """cos (float64)."""
    return _Unary("cos", x)


def sin(x: Any) -> Expr:
    """sin (float64)."""
    return _Unary("sin", x)


def exp(x: Any) -> Expr:
    """exp (float64)."""
    return _Unary("exp", x)


def log(x: Any) -> Expr:
    """Natural logarithm (float64)."""
    return _Unary("log", x)


def minimum(a: Any, b: Any) -> Expr:
    return _Binary("min", a, b)


def maximum(a: Any, b: Any) -> Expr:
    return _Binary("max", a, b)


# -- Pattern elements ----------------------------------------------------------------


class _Var:
    """A pattern element; attribute access reads its fields (``x.u``)."""

    __slots__ = ("_name", "_symbol", "_type", "_test", "_min", "_max")

    def __init__(
        self,
        name: str = "",
        symbol: str | None = None,
        type: str = "",
        test: Callable[[_Var], Any] | None = None,
        min_repeat: int = 1,
        max_repeat: int = 1,
    ):
        object.__setattr__(self, "_name", name)
        object.__setattr__(self, "_symbol", symbol)
        object.__setattr__(self, "_type", type)
        object.__setattr__(self, "_test", test)
        object.__setattr__(self, "_min", min_repeat)
        object.__setattr__(self, "_max", max_repeat)

    def __getattr__(self, name: str) -> Expr:
        if name.startswith("__"):
            raise AttributeError(name)
        return _Field(self, name)

    def __getitem__(self, name: str) -> Expr:
        return _Field(self, name)

    def __setattr__(self, name: str, value: Any) -> None:
        raise AttributeError("pattern elements are immutable; write fields in the replacement")

    def __add__(self, fields: Mapping[str, Any]) -> _Fusion:
        if not isinstance(fields, Mapping):
            raise TypeError("x + {...}: fusion with a dict of fields")
        return _Fusion(self, fields)

    def _label(self) -> str:
        return self._name or (f"'{self._symbol}" if self._symbol else "_")

    def __repr__(self) -> str:
        return f"var({self._label()!r})"


class _Fusion:
    __slots__ = ("var", "fields")

    def __init__(self, var: _Var, fields: Mapping[str, Any]):
        self.var = var
        self.fields = dict(fields)


def var(name: str = "", *, type: str = "", test: Callable[[Any], Any] | None = None) -> _Var:
    """A pattern element matching any cell (of record ``type`` if given, passing
    ``test(x)`` if given), its value bound to ``name``."""
    return _Var(name, None, type, test)


def sym(symbol: str, name: str = "") -> _Var:
    """An element whose value field holds the symbol (MGS's ``'symbol``)."""
    return _Var(name, symbol.lstrip("'"))


#: The wildcard ``_``.
_ = _Var("")


def repeat(x: _Var, min_repeat: int, max_repeat: int | None = None) -> _Var:
    """A run of ``min_repeat`` to ``max_repeat`` (unbounded: None) consecutive cells
    each matching ``x``, taken greedily (smallest-id neighbour first)."""
    return _Var(
        x._name, x._symbol, x._type, x._test, int(min_repeat), 2**31 - 1 if max_repeat is None else int(max_repeat)
    )


def plus(x: _Var) -> _Var:
    """MGS's ``x+``: a run of one or more cells matching x."""
    return repeat(x, 1)


def star(x: _Var) -> _Var:
    """MGS's ``x*``: a run of zero or more cells matching x."""
    return repeat(x, 0)


# -- Rules and transformations -------------------------------------------------------


class _Scope:
    """Lowers the expressions of one rule: elements by their index in the pattern."""

    def __init__(self, pattern: Sequence[_Var], where: str):
        self.pattern = list(pattern)
        self.where = where
        self.folds: dict[int, Any] = {}
        self.done: dict[int, Any] = {}

    def index(self, v: _Var) -> int:
        for k, p in enumerate(self.pattern):
            if p is v:
                return k
        raise ValueError(f"{self.where}: element {v._label()} is not in the pattern")

    def lower(self, e: Expr) -> Any:
        # A subexpression used twice lowers to one node (evaluated once).
        key = id(e)
        if key not in self.done:
            self.done[key] = (e._lower(self), e)  # keep e alive while its id is a key
        return self.done[key][0]

    def fold(self, f: Fold) -> Any:
        if f.over == "incident":
            return _core.expr_incident_fold(
                self.index(f.var), f._dim, f.names, [self.lower(e) for e in f.init], [self.lower(e) for e in f.step]
            )
        over = getattr(_core.FoldOver, f.over)
        return _core.expr_fold(
            over, self.index(f.var), f.names, [self.lower(e) for e in f.init], [self.lower(e) for e in f.step]
        )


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

    def _lower(self, position: int) -> Any:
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


@dataclasses.dataclass
class ApplyResult:
    """What an apply did."""

    steps: int  #: steps taken
    fixpoint: bool  #: the last step found no match
    applied: list[int]  #: matches rewritten, per rule
    time: float  #: gillespie: the simulated time elapsed


def _check_strategy(strategy: str) -> str:
    if strategy not in STRATEGIES:
        raise ValueError(f"unknown strategy {strategy!r} (one of {', '.join(STRATEGIES)})")
    return strategy


class CompiledTransformation:
    """A transformation compiled against a complex's fields: plans made, types checked.

    It applies to any complex with the fields it reads.
    """

    def __init__(self, source: Transformation, core: Any):
        self.source = source
        self._t = core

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
        if int(iterations) != iterations or iterations < 0:
            raise ValueError(f"iterations = {iterations} must be a non-negative integer")
        r = _core.apply(
            complex._c,
            self._t,
            _check_strategy(strategy),
            int(iterations),
            bool(until_fixpoint),
            int(seed),
            int(first_step),
            int(threads),
            dict(parameters or {}),
            progress,
            int(every),
        )
        return ApplyResult(r["steps"], r["fixpoint"], list(r["applied"]), r["time"])


class Transformation:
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

    def _lower(self) -> Any:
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

    def __init__(self, core: Any):
        super().__init__(core.name, core.n, core.p)
        self._core = core

    def _lower(self) -> Any:
        return self._core


class Loop:
    """Several transformations, each with its own strategy, and Python actions, in
    one simulation loop: every step runs each entry whose period divides the step
    number, in the order they were added.
    """

    def __init__(self, complex: Complex):
        self.complex = complex
        self.step = 0
        self.time = 0.0
        self._entries: list[tuple[Any, dict[str, Any], int]] = []

    def add(
        self,
        what: Transformation | CompiledTransformation | Patch | CompiledPatch | Callable[[Complex, int], Any],
        *,
        period: int = 1,
        **options: Any,
    ) -> Loop:
        """Adds a transformation or a patch (with apply options: strategy, seed,
        parameters, threads) or an action ``f(complex, step)``, run every ``period``
        steps."""
        if int(period) != period or period < 1:
            raise ValueError(f"period = {period} must be an integer >= 1")
        if isinstance(what, (Transformation, Patch)):
            what = what.compile(self.complex)
        if isinstance(what, (CompiledTransformation, CompiledPatch)):
            bad = set(options) - {"strategy", "seed", "parameters", "threads"}
            if bad:
                raise TypeError(f"Loop.add: unknown options {sorted(bad)}")
            if "strategy" in options:
                _check_strategy(options["strategy"])
        elif not callable(what):
            raise TypeError("Loop.add takes a transformation, a patch or a function(complex, step)")
        self._entries.append((what, options, int(period)))
        return self

    def run(self, steps: int, progress: Callable[[int], Any] | None = None) -> list[int]:
        """Runs ``steps`` steps; returns the matches rewritten per entry (0 for actions).
        ``progress(1)`` is called after every step."""
        if int(steps) != steps or steps < 0:
            raise ValueError(f"steps = {steps} must be a non-negative integer")
        applied = [0] * len(self._entries)
        for _ in range(int(steps)):
            for k, (what, options, period) in enumerate(self._entries):
                if self.step % period:
                    continue
                if isinstance(what, (CompiledTransformation, CompiledPatch)):
                    r = what.apply(self.complex, 1, first_step=self.step, **options)
                    applied[k] += sum(r.applied)
                    self.time += r.time
                else:
                    what(self.complex, self.step)
            self.step += 1
            if progress is not None:
                progress(1)
        return applied


class models:
    """The seed paper's transformations and classic workloads, ready to apply."""

    @staticmethod
    def token(n: int = 3, p: int = 2) -> Transformation:
        """``'back, 'token, 'cell => 'cell, 'back, 'token; 'back, 'token => 'token, 'back``."""
        return _Built(_core.model_token(n, p))

    @staticmethod
    def init_vertices(embedding: int = 3) -> Transformation:
        """``v => v + {m = 1.0, vx = 0.0, ..., az = 0.0}`` (the paper's init_0)."""
        return _Built(_core.model_init_vertices(embedding))

    @staticmethod
    def init_edges(embedding: int = 3) -> Transformation:
        """``e => e + {vi, vj, k, mu, L0 = |e|, vL = 0}`` with parameters k, mu."""
        return _Built(_core.model_init_edges(embedding))

    @staticmethod
    def update_spring(embedding: int = 3) -> Transformation:
        """The paper's update_spring over ``e:Edge`` (forces fx, fy[, fz] per edge)."""
        return _Built(_core.model_update_spring(embedding))

    @staticmethod
    def integration(embedding: int = 3) -> Transformation:
        """The paper's integration over ``vi:Vertex`` with a cofacesfold, physical sign."""
        return _Built(_core.model_integration(embedding))

    @staticmethod
    def game_of_life(field: str = "alive") -> Transformation:
        """Conway's Life on the 2-cells, counting the living cells that share a vertex."""
        return _Built(_core.model_game_of_life(field))

    @staticmethod
    def diffusion(n: int, p: int, field: str = "u") -> Transformation:
        """``u += rate * sum(u_nb - u)`` over the p-neighbours, parameter ``rate``."""
        return _Built(_core.model_diffusion(n, p, field))

    @staticmethod
    def declare_mechanics_records(complex: Complex, embedding: int = 3) -> None:
        """Declares the paper's record types Vertex and Edge on the complex."""
        _core.declare_mechanics_records(complex._c, embedding)

    # -- Patches ----------------------------------------------------------------------

    @staticmethod
    def surgery(dimension: int = 3, epsilon: float = 1e-3, corners: int = 0) -> Patch:
        """The paper's surgery: two boundary (D-1)-cells whose vertices pair up closer
        than ``epsilon`` are merged (sewn), their values averaged by policy.

        ``f1:[dim=D-1, on the boundary, vertices (~a1..~ak)], f2:[... (~b1..~bk)],
        near(f1, f2, epsilon), |a_i - b_i| < epsilon => merge(f1, f2)``. ``corners``
        (k): 4 for the quads of a sheet of cubes, 2 for the edges of a 2D ring; 0:
        4 in 3D, 2 in 2D.
        """
        return _BuiltPatch(_core.model_surgery(int(dimension), float(epsilon), int(corners)))

    @staticmethod
    def division(flag: str = "divide") -> Patch:
        """Cell division: every hexahedral 3-cell whose bool field ``flag`` is true is
        cut in two by a new 2-cell through the midpoints of four parallel edges (new
        vertices at the midpoints; both parts get ``flag = false``). Which mid-plane
        follows the scheduler's seeded choice."""
        return _BuiltPatch(_core.model_division(flag))

    @staticmethod
    def death(dimension: int, flag: str = "dead") -> Patch:
        """Cell death: every ``dimension``-cell whose bool field ``flag`` is true is
        removed, with its faces that no other cell needs."""
        return _BuiltPatch(_core.model_death(int(dimension), flag))

    @staticmethod
    def collapse(flag: str = "collapse") -> Patch:
        """Edge collapse: every edge whose bool field ``flag`` is true is contracted,
        its two vertices merging into one (values by the fields' merge policies)."""
        return _BuiltPatch(_core.model_collapse(flag))

    @staticmethod
    def loop_subdivision() -> Subdivision:
        """Loop subdivision of a closed triangle surface (px, py, pz): every triangle
        into 4; per level V -> V + E, E -> 2E + 3F, F -> 4F."""
        return Subdivision(_core.model_loop_subdivision())

    @staticmethod
    def catmull_clark() -> Subdivision:
        """Catmull-Clark subdivision of a closed quad surface (px, py, pz): every quad
        into 4 around its face point; per level V -> V + E + F, E -> 2E + 4F, F -> 4F."""
        return Subdivision(_core.model_catmull_clark())

    @staticmethod
    def sierpinski(embedding: int = 2) -> Subdivision:
        """The Sierpinski triangle: every triangle into its three corner triangles
        (the middle one removed); positions px, py (embedding 2) or px, py, pz."""
        return Subdivision(_core.model_sierpinski(int(embedding)))

    @staticmethod
    def refine(complex: Complex, scheme: Subdivision, levels: int = 1, threads: int = 0) -> None:
        """Applies ``levels`` levels of a subdivision scheme (maximal-parallel, each
        patch once per level) in place; releases the GIL. Declares the scheme's
        record types and the bool vertex field ``edge_point`` (true on the vertices
        the last level made)."""
        if not isinstance(scheme, Subdivision):
            raise TypeError(
                "models.refine takes a scheme from models.loop_subdivision(), catmull_clark() or sierpinski()"
            )
        if int(levels) != levels or levels < 0:
            raise ValueError(f"levels = {levels} must be a non-negative integer")
        _core.model_refine(complex._c, scheme._core, int(levels), int(threads))


def apply(
    complex: Complex,
    what: Transformation | CompiledTransformation | Patch | CompiledPatch,
    iterations: int = 1,
    **options: Any,
) -> ApplyResult:
    """Applies a transformation or a patch (compiled or not) to ``complex``:
    ``what.apply(complex, iterations, **options)``, with the options of
    :meth:`CompiledTransformation.apply` (strategy, seed, threads, until_fixpoint,
    parameters, progress, every, first_step)."""
    if not isinstance(what, (Transformation, CompiledTransformation, Patch, CompiledPatch)):
        raise TypeError(f"apply takes a transformation or a patch, not a {type(what).__name__}")
    return what.apply(complex, iterations, **options)


from .patches import Clause, CompiledPatch, Created, Patch, Subdivision, _BuiltPatch  # noqa: E402  (uses the above)
