"""Patch transformations: rules that rewrite the topology itself, as in MGS.

A patch's pattern is a set of *clauses*, each naming one cell with constraints (its
dimension, record type, a test, the cells on its boundary, incidences with other
clauses, closeness to another clause); its right-hand side is a sequence of
operations on the matched cells: merge (sewing), split an edge, a face or a volume,
partition a face, remove, contract, set values. The paper's surgery::

    import topocoll as tc
    from topocoll import rules as R

    p = R.Patch("surgery")
    a = p.vertices("a1", "a2", "a3", "a4", keep=True)      # ~a1 .. ~a4
    b = p.vertices("b1", "b2", "b3", "b4", keep=True)
    f1 = p.cell("f1", dim=2, vertices=a, on_boundary=True)
    f2 = p.cell("f2", dim=2, vertices=b, on_boundary=True)
    p.near(f1, f2, eps)
    p.where(*[(x.px - y.px) * (x.px - y.px) + (x.py - y.py) * (x.py - y.py)
              + (x.pz - y.pz) * (x.pz - y.pz) < eps * eps for x, y in zip(a, b)])
    p.merge(f1, f2)
    p.apply(curled_sheet)       # as R.models.surgery(3, eps).apply(curled_sheet)

Clauses are variables, as pattern elements are in transformations: ``a.px`` is the
field px of the cell clause ``a`` matched, and the expressions (``+ - * /``,
comparisons, ``& | ~``, ``R.if_``, ``R.sqrt``, ``R.cos``, folds, ``R.param``) are those
of :mod:`topocoll.rules`. In the right-hand side they read the matched cells as they
were before the patch.

``a < b`` (clause a is on the boundary of clause b, of a higher dimension; a face
when the dimensions differ by one) records the incidence in the patch, as does
``p.face_of(a, b)``; ``a < b < c`` records both. Clauses of the same dimension match
distinct cells; a clause declared with ``keep=True`` (MGS's ``~a``) is matched but
left as it is, so that several matches of a step may share it.

Errors (a name no clause binds, incompatible dimensions in ``<`` or in a list, list
lengths that disagree, a right-hand side whose lists are inconsistent, an unknown
field, a type mismatch) are raised when the patch is compiled, naming the patch and
the clause or operation.
"""

from __future__ import annotations

import functools
from collections.abc import Iterable, Mapping, Sequence
from typing import Any, Callable, Union

import numpy as np

from . import _core
from ._expr import Expr, _as_expr, _Scope, _Var
from ._transformation import Transformation, _Built
from .complex import Complex
from .schedule import ApplyResult, CompiledRewriting, Rewriting, _check_count, _check_strategy, _result

__all__ = ["Clause", "CompiledPatch", "Created", "Patch", "Subdivision"]

#: A reference to a cell of a patch: a clause, a cell its right-hand side makes, or a name.
CellName = Union["Clause", "Created", str]


class Clause(_Var):
    """A clause of a :class:`Patch`: a variable naming one matched cell.

    Make them with :meth:`Patch.cell` (or :meth:`Patch.vertex`, :meth:`Patch.vertices`).
    ``c.u`` (or ``c["u"]``) is the field ``u`` of the matched cell, ``R.cell(c)`` the
    cell itself; ``a < b`` records that a is on the boundary of b.
    """

    __slots__ = ("_patch", "_dim", "_keep", "_on_boundary", "_faces", "_vertices", "_cofaces", "_clause_test")
    _patch: Patch
    _dim: int
    _keep: bool
    _on_boundary: bool
    _faces: list[str]
    _vertices: list[str]
    _cofaces: list[str]
    _clause_test: None | Expr | Callable[[Clause], Any]

    def __init__(
        self,
        patch: Patch,
        name: str,
        dim: int,
        *,
        type: str = "",
        keep: bool = False,
        on_boundary: bool = False,
        faces: Sequence[Any] = (),
        vertices: Sequence[Any] = (),
        cofaces: Sequence[Any] = (),
        test: Any = None,
    ):
        super().__init__(name, None, type)
        for slot, value in (
            ("_patch", patch),
            ("_dim", dim),
            ("_keep", keep),
            ("_on_boundary", on_boundary),
            ("_faces", list(faces)),
            ("_vertices", list(vertices)),
            ("_cofaces", list(cofaces)),
            ("_clause_test", test),
        ):
            object.__setattr__(self, slot, value)

    @property
    def clause_name(self) -> str:
        """The clause's name (``c.name`` would read the field ``name``)."""
        return self._name

    @property
    def clause_dim(self) -> int:
        """The dimension of the cells the clause matches."""
        return self._dim

    # a < b: incidence, recorded in the patch.
    def __lt__(self, other: Any) -> Incidence:
        return self._patch._incidence(self, other, "<")

    def __gt__(self, other: Any) -> Incidence:
        return self._patch._incidence(other, self, ">")

    def __le__(self, other: Any) -> Any:
        raise TypeError(f"clause {self._name!r}: incidence is written a < b (or p.face_of(a, b)), not <=")

    def __ge__(self, other: Any) -> Any:
        raise TypeError(f"clause {self._name!r}: incidence is written a > b (or p.face_of(b, a)), not >=")

    def __add__(self, fields: Any) -> Any:
        raise TypeError(
            f"clause {self._name!r}: a patch sets values with p.set({self._name}, {{...}}), not {self._name} + {{...}}"
        )

    def __invert__(self) -> Any:
        raise TypeError(f"clause {self._name!r}: declare a kept clause (MGS's ~{self._name}) with keep=True")

    def _label(self) -> str:
        return self._name

    def __repr__(self) -> str:
        flags = (", keep=True" if self._keep else "") + (", on_boundary=True" if self._on_boundary else "")
        return f"Clause({self._name!r}, dim={self._dim}{flags})"


class Incidence:
    """``lower < upper``, recorded in the patch when written. Truthy, so that
    ``a < b < c`` records a < b and b < c."""

    __slots__ = ("lower", "upper")

    def __init__(self, lower: str, upper: str):
        self.lower = lower
        self.upper = upper

    def __bool__(self) -> bool:
        return True

    def __repr__(self) -> str:
        return f"{self.lower} < {self.upper}"


class Created:
    """A cell the right-hand side of a patch makes (a new vertex, edge, face, part),
    by the name an operation gave it: later operations may name it. Its fields cannot
    be read: expressions read the matched cells as they were before the patch."""

    __slots__ = ("_patch", "_name", "_dim")
    _patch: Patch
    _name: str
    _dim: int

    def __init__(self, patch: Patch, name: str, dim: int):
        object.__setattr__(self, "_patch", patch)
        object.__setattr__(self, "_name", name)
        object.__setattr__(self, "_dim", dim)

    @property
    def cell_name(self) -> str:
        return self._name

    def __getattr__(self, name: str) -> Any:
        if name.startswith("__"):
            raise AttributeError(name)
        raise AttributeError(
            f"'{self._name}' is made by the right-hand side of patch '{self._patch.name}': "
            f"expressions read the matched clauses as they were before the patch, not the cells it makes"
        )

    def __setattr__(self, name: str, value: Any) -> None:
        raise AttributeError("cells made by a patch are immutable; give them values with values= or p.set")

    def __repr__(self) -> str:
        return f"Created({self._name!r}, dim={self._dim})"


class _PatchScope(_Scope):
    """Lowers the expressions of one patch: clauses by their index."""

    def index(self, v: _Var) -> int:
        for k, p in enumerate(self.pattern):
            if p is v:
                return k
        if isinstance(v, Clause):
            raise ValueError(f"{self.where}: clause {v._name!r} belongs to another patch ('{v._patch.name}')")
        raise ValueError(f"{self.where}: {v!r} is not a clause of this patch (declare cells with p.cell)")


class _Op:
    __slots__ = ("kind", "args", "values")

    def __init__(self, kind: str, args: dict[str, Any], values: Sequence[tuple[Any, Mapping[str, Any]]]):
        self.kind = kind
        self.args = args
        self.values = list(values)


def _fields(values: Mapping[str, Any] | None, kwargs: Mapping[str, Any], where: str) -> dict[str, Any]:
    out: dict[str, Any] = {}
    if values is not None:
        if not isinstance(values, Mapping):
            raise TypeError(f"{where}: values is a dict {{field name: expression}}, not a {type(values).__name__}")
        out.update(values)
    out.update(kwargs)
    for k in out:
        if not isinstance(k, str):
            raise TypeError(f"{where}: field names are strings, not {k!r}")
    return out


class Patch(Rewriting):
    """A patch transformation: clauses (the pattern), relations, a predicate, and a
    right-hand side of operations, applied in order to each match.

    Parameters
    ----------
    name : str
        For messages and ``explain``.
    parameters : dict, optional
        Names with default values, read with ``R.param(name)``; override them per apply.
    rate : float
        The patch's rate for the gillespie strategy.

    Build the pattern with :meth:`cell` (and :meth:`vertex`, :meth:`vertices`),
    ``a < b`` or :meth:`face_of`, :meth:`near`, :meth:`where`; the right-hand side
    with :meth:`merge`, :meth:`split_edge`, :meth:`split_face`,
    :meth:`split_volume`, :meth:`partition`, :meth:`remove`, :meth:`contract`,
    :meth:`set`. Then :meth:`compile` and apply, or :meth:`apply` directly.
    """

    def __init__(self, name: str = "patch", *, parameters: Mapping[str, Any] | None = None, rate: float = 1.0):
        self.name = name
        self.parameters = dict(parameters or {})
        self.rate = float(rate)
        self._clauses: list[Clause] = []
        self._incidences: list[tuple[str, str]] = []
        self._near: list[tuple[str, str, float]] = []
        self._predicates: list[Expr] = []
        self._predicate_function: Callable[[Complex, np.ndarray], Any] | None = None
        self._ops: list[_Op] = []
        self._created: dict[str, Created] = {}

    # -- The pattern ----------------------------------------------------------------

    def cell(
        self,
        name: str,
        dim: int,
        *,
        vertices: Sequence[CellName] = (),
        faces: Sequence[CellName] = (),
        cofaces: Sequence[CellName] = (),
        keep: bool = False,
        on_boundary: bool = False,
        type: str = "",
        test: None | Expr | Callable[[Clause], Any] = None,
    ) -> Clause:
        """Declares a clause ``name:[dim=d, ...]`` and returns it (clause k is the k-th declared).

        ``vertices``: for a 2-cell, its vertices around it (any start, either
        direction; vertex k is where edge k starts when ``faces`` are listed too); for
        an edge, its two vertices (either order; the same as ``faces``).
        ``faces``: for an edge its two vertices, for a 2-cell its edges around it, for
        a 3-cell some of its 2-cells (any order). ``cofaces``: some of its cofaces.
        List entries are clauses, or clause names (a clause declared later).
        ``keep``: matched but left as it is (MGS's ``~name``): other matches of a step
        may share it. ``on_boundary``: only cells on the boundary of the complex.
        ``type``: a record type the cell's value has. ``test``: a bool expression over
        this clause's fields, or ``f(clause) -> expression`` (``lambda c: c.u > 0``).
        """
        if not isinstance(name, str) or not name:
            raise ValueError(f"patch '{self.name}': a clause needs a name (a non-empty string), not {name!r}")
        if int(dim) != dim:
            raise TypeError(f"patch '{self.name}', clause '{name}': dim = {dim!r} must be an integer")
        dim = int(dim)
        where = f"patch '{self.name}', clause '{name}'"
        vertices = self._names(vertices, f"{where}, vertices")
        faces = self._names(faces, f"{where}, faces")
        cofaces = self._names(cofaces, f"{where}, cofaces")
        if dim == 1 and vertices:
            if faces and faces != vertices:
                raise ValueError(f"{where}: an edge's faces are its vertices; give vertices or faces, not both")
            faces, vertices = vertices, []
        if test is not None and not isinstance(test, Expr) and not callable(test):
            raise TypeError(f"{where}: a test is an expression or a function(clause) -> expression")
        c = Clause(
            self,
            name,
            dim,
            type=type,
            keep=bool(keep),
            on_boundary=bool(on_boundary),
            faces=faces,
            vertices=vertices,
            cofaces=cofaces,
            test=test,
        )
        self._clauses.append(c)
        return c

    def vertex(self, name: str, **options: Any) -> Clause:
        """A 0-cell clause: ``cell(name, 0, **options)``."""
        return self.cell(name, 0, **options)

    def vertices(self, *names: str, **options: Any) -> tuple[Clause, ...]:
        """Several 0-cell clauses at once (``a1, a2 = p.vertices("a1", "a2", keep=True)``)."""
        return tuple(self.cell(n, 0, **options) for n in names)

    def face_of(self, lower: CellName, upper: CellName) -> Incidence:
        """``lower < upper``: the ``lower`` clause is on the boundary of ``upper``, which
        has a higher dimension (a face when the dimensions differ by one)."""
        return self._incidence(lower, upper, "<")

    def near(self, a: CellName, b: CellName, radius: float) -> None:
        """The centroids of clauses a and b (the means of their vertices' px, py[, pz])
        are within ``radius``: the matcher finds such pairs through a grid of buckets."""
        where = f"patch '{self.name}', near"
        self._near.append((self._name_of(a, where), self._name_of(b, where), float(radius)))

    def where(self, *conditions: Expr | Callable[[Complex, np.ndarray], Any]) -> Patch:
        """Adds predicates: bool expressions over any clauses' fields (all must hold),
        and at most one Python function ``f(complex, cells) -> bool`` called per match
        with the matched cells (int64 array of shape (clauses,), in clause order; it
        makes the matcher run on one thread). Returns the patch."""
        for c in conditions:
            if isinstance(c, Expr):
                self._predicates.append(c)
            elif isinstance(c, _Var):
                raise TypeError(f"patch '{self.name}': where() takes a bool expression (a.u > 0), not the clause {c!r}")
            elif callable(c):
                if self._predicate_function is not None:
                    raise ValueError(f"patch '{self.name}': one predicate function only")
                self._predicate_function = c
            else:
                raise TypeError(
                    f"patch '{self.name}': a predicate is an expression or a function(complex, cells) -> bool"
                )
        return self

    # -- The right-hand side ------------------------------------------------------------

    def merge(self, a: CellName, b: CellName, *, values: Mapping[CellName, Mapping[str, Any]] | None = None) -> None:
        """Identifies two boundary (D-1)-cells (sewing): their vertices (listed in both
        clauses) are paired position by position. ``values`` gives fields of the
        merged cells by the names of the first side (``{a1: {"px": (a1.px + b1.px) /
        2}}``); fields not given merge by the complex's policies (average by default)."""
        where = self._where("merge")
        targets = []
        for target, fields in (values or {}).items():
            targets.append((target, _fields(fields, {}, where)))
        self._ops.append(_Op("merge", {"a": self._name_of(a, where), "b": self._name_of(b, where)}, targets))

    def split_edge(
        self,
        edge: CellName,
        vertex: str,
        *,
        new_edge: str = "",
        values: Mapping[str, Any] | None = None,
        **fields: Any,
    ) -> Created:
        """Inserts a vertex named ``vertex`` in the edge; ``new_edge`` names the new
        half (the part without the edge's first handle). ``values`` (or keyword
        arguments) are fields of the new vertex. Returns the new vertex."""
        where = self._where("split_edge")
        v = self._create(vertex, 0, where)
        self._create(new_edge, 1, where)
        self._ops.append(
            _Op(
                "split_edge",
                {"edge": self._name_of(edge, where), "vertex": vertex, "new_edge": new_edge},
                self._own(vertex, _fields(values, fields, where)),
            )
        )
        assert v is not None
        return v

    def split_face(
        self,
        face: CellName,
        from_: CellName,
        to: CellName,
        edge: str,
        *,
        new_face: str = "",
        values: Mapping[str, Any] | None = None,
        **fields: Any,
    ) -> Created:
        """Inserts an edge named ``edge`` from vertex ``from_`` to vertex ``to`` across
        the 2-cell ``face``; ``new_face`` names the new part. ``values``: fields of the
        new edge. Returns the new edge."""
        where = self._where("split_face")
        e = self._create(edge, 1, where)
        self._create(new_face, 2, where)
        self._ops.append(
            _Op(
                "split_face",
                {
                    "face": self._name_of(face, where),
                    "from_": self._name_of(from_, where),
                    "to": self._name_of(to, where),
                    "edge": edge,
                    "new_face": new_face,
                },
                self._own(edge, _fields(values, fields, where)),
            )
        )
        assert e is not None
        return e

    def split_volume(
        self,
        volume: CellName,
        loop: Sequence[CellName],
        face: str,
        *,
        new_volume: str = "",
        values: Mapping[str, Any] | None = None,
        **fields: Any,
    ) -> Created:
        """Inserts a 2-cell named ``face`` in the 3-cell ``volume`` along the loop of
        vertices ``loop`` (at least 3); ``new_volume`` names the new part.
        ``values``: fields of the new 2-cell. Returns the new 2-cell."""
        where = self._where("split_volume")
        f = self._create(face, 2, where)
        self._create(new_volume, 3, where)
        self._ops.append(
            _Op(
                "split_volume",
                {
                    "volume": self._name_of(volume, where),
                    "loop": self._names(loop, where),
                    "face": face,
                    "new_volume": new_volume,
                },
                self._own(face, _fields(values, fields, where)),
            )
        )
        assert f is not None
        return f

    def partition(
        self,
        face: CellName,
        polygons: Sequence[Sequence[CellName]],
        *,
        pieces: Sequence[str] = (),
        inner: str = "",
        values: Mapping[str, Any] | None = None,
        **fields: Any,
    ) -> Created | None:
        """Cuts the 2-cell ``face`` into ``polygons``, each a list of the face's
        vertices (and of ``inner``, a new vertex inside it, if named); the parts no
        polygon lists are removed. ``pieces`` names the polygons' 2-cells.
        ``values``: fields of the inner vertex. Returns the inner vertex (None
        without one)."""
        where = self._where("partition")
        v = self._create(inner, 0, where)
        if pieces and len(pieces) != len(polygons):
            raise ValueError(f"{where}: {len(pieces)} piece names for {len(polygons)} polygons")
        for n in pieces:
            self._create(n, 2, where)
        polys = [self._names(poly, f"{where}, polygon {q}") for q, poly in enumerate(polygons)]
        given = _fields(values, fields, where)
        if given and not inner:
            raise ValueError(f"{where}: values are for the inner vertex; name it with inner=")
        self._ops.append(
            _Op(
                "partition",
                {"face": self._name_of(face, where), "polygons": polys, "pieces": list(pieces), "inner": inner},
                self._own(inner, given) if inner else [],
            )
        )
        return v

    def remove(self, cell: CellName) -> None:
        """Removes the cell (and the faces no other cell needs)."""
        where = self._where("remove")
        self._ops.append(_Op("remove", {"cell": self._name_of(cell, where)}, []))

    def contract(self, edge: CellName) -> None:
        """Contracts the edge: its two vertices merge into one (values by policy)."""
        where = self._where("contract")
        self._ops.append(_Op("contract", {"edge": self._name_of(edge, where)}, []))

    def set(self, cell: CellName, values: Mapping[str, Any] | None = None, **fields: Any) -> None:
        """Sets fields of a matched cell or of a cell the patch made:
        ``p.set(c, {"u": c.u + 1})`` or ``p.set(c, u=c.u + 1)``."""
        where = self._where("set")
        name = self._name_of(cell, where)
        given = _fields(values, fields, where)
        if not given:
            raise ValueError(f"{where}: no field to set")
        self._ops.append(_Op("set", {"cell": name}, [(name, given)]))

    # -- Names ------------------------------------------------------------------------

    def __getitem__(self, name: str) -> Clause | Created:
        """The clause or made cell of this name."""
        for c in self._clauses:
            if c._name == name:
                return c
        if name in self._created:
            return self._created[name]
        raise KeyError(f"patch '{self.name}': no clause or made cell named {name!r}")

    @property
    def clauses(self) -> list[Clause]:
        """The clauses, in order (match column k is clause k)."""
        return list(self._clauses)

    @property
    def clause_names(self) -> list[str]:
        return [c._name for c in self._clauses]

    def _where(self, op: str) -> str:
        return f"patch '{self.name}', operation {len(self._ops) + 1} ({op})"

    def _name_of(self, x: Any, where: str) -> str:
        if isinstance(x, (Clause, Created)):
            if x._patch is not self:
                raise ValueError(f"{where}: {x._name!r} belongs to patch '{x._patch.name}', not to this one")
            return x._name
        if isinstance(x, str):
            return x
        if isinstance(x, Expr):
            raise TypeError(
                f"{where}: an expression where a cell is expected (name the clause itself, not one of its fields)"
            )
        raise TypeError(f"{where}: a cell is a clause, a made cell or a name, not a {type(x).__name__}")

    def _names(self, xs: Iterable[Any], where: str) -> list[str]:
        if isinstance(xs, (str, Clause, Created)):
            raise TypeError(f"{where}: a list of cells, not a single {xs!r}")
        return [self._name_of(x, where) for x in xs]

    def _create(self, name: str, dim: int, where: str) -> Created | None:
        if not name:
            return None
        if not isinstance(name, str):
            raise TypeError(f"{where}: the name of a made cell is a string, not {name!r}")
        c = Created(self, name, dim)
        self._created[name] = c  # a name bound twice is an error of the compiler, naming it
        return c

    @staticmethod
    def _own(name: str, fields: Mapping[str, Any]) -> list[tuple[Any, Mapping[str, Any]]]:
        return [(name, fields)] if fields else []

    def _incidence(self, lower: Any, upper: Any, how: str) -> Incidence:
        where = f"patch '{self.name}', incidence"
        for x in (lower, upper):
            if not isinstance(x, (Clause, str)):
                raise TypeError(
                    f"{where}: {lower!r} {how} {upper!r} compares clauses (a < b: a on the boundary of b); "
                    f"compare fields for values (a.u < b.u)"
                )
        i = Incidence(self._name_of(lower, where), self._name_of(upper, where))
        self._incidences.append((i.lower, i.upper))
        return i

    # -- Lowering, compiling, applying ---------------------------------------------------

    def _lower(self) -> _core.Patch:
        scope = _PatchScope(self._clauses, f"patch '{self.name}'")
        core = _core.Patch()
        core.name = self.name
        core.rate = self.rate
        core.set_parameters(self.parameters)
        core.clauses = [self._lower_clause(c) for c in self._clauses]
        core.incidences = [_core.Incidence(a, b) for a, b in self._incidences]
        core.near = [_core.Near(a, b, r) for a, b, r in self._near]
        if self._predicates:
            core.predicate = scope.lower(functools.reduce(lambda x, y: x & y, self._predicates))
        if self._predicate_function is not None:
            user = self._predicate_function
            core.set_predicate_function(lambda c, cells: bool(user(Complex(c), cells)))
        core.rhs = [self._lower_op(k, op) for k, op in enumerate(self._ops)]
        return core

    def _lower_clause(self, c: Clause) -> _core.Clause:
        cc = _core.Clause()
        cc.name = c._name
        cc.dim = c._dim
        cc.record_type = c._type
        cc.keep = c._keep
        cc.on_boundary = c._on_boundary
        cc.faces = c._faces
        cc.vertices = c._vertices
        cc.cofaces = c._cofaces
        if c._clause_test is not None:
            t = c._clause_test if isinstance(c._clause_test, Expr) else c._clause_test(c)
            scope = _PatchScope(self._clauses, f"patch '{self.name}', clause '{c._name}', test")
            cc.test = scope.lower(_as_expr(t))
        return cc

    @staticmethod
    def _lower_operation(op: _Op) -> _core.PatchOp:
        a = op.args
        if op.kind == "merge":
            return _core.patch_merge(a["a"], a["b"])
        if op.kind == "split_edge":
            return _core.patch_split_edge(a["edge"], a["vertex"], a["new_edge"])
        if op.kind == "split_face":
            return _core.patch_split_face(a["face"], a["from_"], a["to"], a["edge"], a["new_face"])
        if op.kind == "split_volume":
            return _core.patch_split_volume(a["volume"], a["loop"], a["face"], a["new_volume"])
        if op.kind == "partition":
            return _core.patch_partition(a["face"], a["polygons"], a["pieces"], a["inner"])
        if op.kind == "remove":
            return _core.patch_remove(a["cell"])
        if op.kind == "contract":
            return _core.patch_contract(a["edge"])
        return _core.patch_set(a["cell"], [])

    def _lower_op(self, k: int, op: _Op) -> _core.PatchOp:
        where = f"patch '{self.name}', operation {k + 1} ({op.kind})"
        o = self._lower_operation(op)
        values = []
        for target, fields in op.values:
            name = self._name_of(target, where)
            lowered = []
            for field, e in fields.items():
                s = _PatchScope(self._clauses, f"{where}, values of '{name}', field {field}")
                lowered.append((field, s.lower(_as_expr(e))))
            values.append((name, lowered))
        o.values = values
        return o

    def compile(self, complex: Complex) -> CompiledPatch:
        """Compiles against the complex: names resolved, dimensions and lists
        checked, expressions typed; adds the fields the values create (absent until
        written). Errors raise here (ValueError, KeyError, FieldTypeError), naming
        the patch and the clause or operation."""
        return CompiledPatch(self, _core.CompiledPatch(self._lower(), complex._c))

    def explain(self, complex: Complex) -> str:
        """The clauses, the search plan for the complex as it is now, the operations."""
        return self.compile(complex).explain(complex)

    def matches(self, complex: Complex, **options: Any) -> np.ndarray:
        """Compiles and matches; see :meth:`CompiledPatch.matches`."""
        return self.compile(complex).matches(complex, **options)

    match = matches

    def apply(self, complex: Complex, iterations: int = 1, **options: Any) -> ApplyResult:
        """Compiles and applies; see :meth:`CompiledPatch.apply`. To apply step after
        step, compile once and apply the compiled patch."""
        return self.compile(complex).apply(complex, iterations, **options)

    def __repr__(self) -> str:
        return f"Patch({self.name!r}, clauses={self.clause_names}, operations={len(self._ops)})"


class _BuiltPatch(Patch):
    """A patch of the engine's model library (already in IR form): read-only."""

    def __init__(self, core: _core.Patch):
        super().__init__(core.name, rate=core.rate)
        self._core = core
        for c in core.clauses:
            self._clauses.append(
                Clause(
                    self,
                    c.name,
                    c.dim,
                    type=c.record_type,
                    keep=c.keep,
                    on_boundary=c.on_boundary,
                    faces=c.faces,
                    vertices=c.vertices,
                    cofaces=c.cofaces,
                )
            )

    def _lower(self) -> _core.Patch:
        return self._core

    def _frozen(self, *args: Any, **kwargs: Any) -> Any:
        raise TypeError(f"patch '{self.name}' comes from the model library and cannot be extended; write a Patch")

    cell = vertex = vertices = face_of = near = where = _incidence = _frozen
    merge = split_edge = split_face = split_volume = partition = remove = contract = set = _frozen


class CompiledPatch(CompiledRewriting):
    """A patch compiled against a complex's fields: names resolved, lists checked,
    expressions typed. It applies to any complex of the same dimension with the
    fields it reads."""

    def __init__(self, source: Patch, core: _core.CompiledPatch):
        self.source = source
        self._p = core
        self._engine = core

    @property
    def clauses(self) -> list[str]:
        """The clause names: column k of :meth:`matches` is clause k."""
        return self.source.clause_names

    def explain(self, complex: Complex) -> str:
        """The clauses, the search plan (for ``complex`` as it is now: the plan is
        chosen again at each step from the candidates' counts), the operations."""
        return self._p.explain(complex._c)

    def matches(self, complex: Complex, *, parameters: Mapping[str, Any] | None = None, threads: int = 0) -> np.ndarray:
        """Every match, in a deterministic order (by anchor cell; the same for any
        ``threads``): int64 array of shape (matches, clauses), row m binding clause k
        to the cell id ``[m, k]`` (of the clause's dimension)."""
        if int(threads) != threads or threads < 0:
            raise ValueError(f"threads = {threads} must be a non-negative integer")
        return self._p.match(complex._c, dict(parameters or {}), int(threads))

    match = matches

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
        max_cells: int = 0,
        max_bytes: int = 0,
    ) -> ApplyResult:
        """Applies the patch ``iterations`` times (with ``until_fixpoint``, at most that
        many, stopping after the first step that finds no match).

        A step that would grow the complex past ``max_cells`` cells (all dimensions;
        0: no cap) or ``max_bytes`` bytes (0: half the machine's memory,
        ``_core.default_max_bytes()``) raises MemoryError and leaves the complex as
        it was before that step.

        A step matches, chooses (``maximal_parallel``: a maximal set of matches that
        share no cell of a clause not kept, ties broken by ``seed``; ``sequential``:
        one match, chosen by ``seed``; ``gillespie``: one, with the patch's rate, and
        ``ApplyResult.time`` advances), evaluates every value on the collection as it
        was, then rewrites; a step that fails leaves the complex as it was. Cell ids
        are renumbered by the topology change (field views taken before it are
        detached). Results do not depend on ``threads`` (0: every core).
        ``progress(n)`` is called every ``every`` steps and at the end with the steps
        done since its last call (tqdm's ``update``); Ctrl-C stops the run there with
        KeyboardInterrupt. ``ApplyResult.applied`` has one entry: matches rewritten.
        """
        r = _core.apply_patch(
            complex._c,
            self._p,
            _check_strategy(strategy),
            _check_count("iterations", iterations),
            bool(until_fixpoint),
            int(seed),
            int(first_step),
            int(threads),
            dict(parameters or {}),
            progress,
            int(every),
            _check_count("max_cells", max_cells),
            _check_count("max_bytes", max_bytes),
        )
        return _result(r)


class Subdivision:
    """A subdivision scheme of the model library: one level is the ``before``
    transformations (new positions of the old vertices into qx, qy[, qz]), the
    ``edges`` patch (a vertex in every edge), the ``faces`` patch (every 2-cell cut),
    then the ``after`` transformations (old vertices moved). Apply it with
    :meth:`refine` (or ``R.models.refine``)."""

    def __init__(self, core: _core.Subdivision):
        self._core = core
        self.name: str = core.name
        self.before: list[Transformation] = [_Built(t) for t in core.before]
        self.edges: Patch = _BuiltPatch(core.edges)
        self.faces: Patch = _BuiltPatch(core.faces)
        self.after: list[Transformation] = [_Built(t) for t in core.after]
        #: Record types declared on the complex first: (name, [(field, type), ...]).
        self.records: list[tuple[str, list[tuple[str, str]]]] = [(n, list(f)) for n, f in core.records]

    def refine(self, complex: Complex, levels: int = 1, threads: int = 0) -> None:
        """Applies ``levels`` levels of the scheme (maximal-parallel, each patch once
        per level) in place; releases the GIL. Declares the scheme's record types and
        the bool vertex field ``edge_point`` (true on the vertices the last level
        made)."""
        _core.model_refine(complex._c, self._core, _check_count("levels", levels), int(threads))

    def __repr__(self) -> str:
        return f"Subdivision({self.name!r})"
