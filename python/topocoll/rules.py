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

This module is the namespace of the language; its parts live in
:mod:`topocoll._expr` (expressions and pattern elements), ``_transformation``
(rules and transformations), :mod:`topocoll.patches`, :mod:`topocoll.schedule`
(apply, strategies, Loop) and :mod:`topocoll.models` (the model library).
"""

from ._expr import (
    Expr,
    abs_,
    cell,
    cofacesfold,
    cos,
    exp,
    facesfold,
    if_,
    incidentfold,
    log,
    maximum,
    minimum,
    neighborsfold,
    param,
    plus,
    repeat,
    self_,
    sin,
    sqrt,
    star,
    sym,
    to_float,
    var,
)
from ._expr import Fold as Fold
from ._expr import _ as _
from ._transformation import CompiledTransformation, Rule, Transformation, rule
from .models import models
from .patches import Clause, CompiledPatch, Created, Patch, Subdivision
from .schedule import STRATEGIES, ApplyResult, Loop, apply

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
