"""The expression language of rules and patches: expressions over the fields of
matched cells, folds, and the pattern elements they read (see :mod:`topocoll.rules`).

Each expression object lowers itself to the engine's IR (``_core.Expr``) within a
:class:`_Scope`, which numbers the pattern elements of one rule or patch.
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from typing import Any, Callable

import numpy as np

from . import _core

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
    _make: Callable[[str], Expr]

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
    _name: str
    _symbol: str | None
    _type: str
    _test: Callable[[_Var], Any] | None
    _min: int
    _max: int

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


# -- Lowering ----------------------------------------------------------------------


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
