"""The Complex class: a topological collection (a cellular complex with values)."""

from __future__ import annotations

from collections.abc import Iterable, Mapping, Sequence
from contextlib import AbstractContextManager
from typing import Any

import numpy as np
import numpy.typing as npt

from . import _core

#: Cell ids, given to and returned by the Python API: int64 arrays (the engine's
#: CellId). The one exception is :meth:`Complex.csr`'s indices, a zero-copy int32
#: view of the engine's snapshot.
CellIds = npt.NDArray[np.int64]

#: What a topology change did to the ids: per dimension d (0..3), the new id of
#: every d-cell of the complex as it was before (-1: removed; merged cells share
#: their survivor's id).
Renumbering = tuple[CellIds, ...]

#: How each field type appears in numpy. Views share memory with the engine.
FIELD_DTYPES: dict[str, str] = {
    "float64": "float64, shape (n,)",
    "int64": "int64, shape (n,)",
    "bool": "bool, shape (n,)",
    "symbol": "int32 symbol ids, shape (n,) (see Complex.symbol)",
    "cell0..cell3": "int64 cell ids (-1: none), shape (n,)",
    "vec2..vec16": "float64, shape (n, k)",
}


class Complex:
    """A cellular complex (dimension 1, 2 or 3) whose cells carry typed values.

    Cells are numbered densely per dimension, ``0 .. count(d) - 1``; ids are
    ``int64`` wherever the API takes or returns them (:data:`CellIds`; the one
    exception is :meth:`csr`'s int32 indices). A topology change (``sew``, a
    patch) gives new cells the next ids and moves the cells with the highest ids
    into the ids of the cells that went; every other cell keeps its id. ``sew`` and
    ``ApplyResult.renamed`` return the :data:`Renumbering`, so that a cell can be
    followed across it. To keep naming a cell across changes, take a
    :class:`Cell` with :meth:`cell`: it follows its cell to its new id and raises
    ``IndexError`` once the cell is gone.

    Build one with the builders (:func:`topocoll.sheet`, :func:`topocoll.grid`,
    :func:`topocoll.from_arrays`, ...) or :func:`topocoll.load`.

    Values are *fields*: per dimension, named typed columns (``float64``,
    ``int64``, ``bool``, ``symbol``, ``cell0``..``cell3``, ``vec2``..``vec16``),
    each with a presence mask. :meth:`field` returns a numpy view without copy.
    """

    __slots__ = ("_c",)

    def __init__(self, core: _core.Complex):
        if not isinstance(core, _core.Complex):
            raise TypeError("build a Complex with topocoll.sheet, grid, from_arrays, load, ...")
        self._c = core

    # -- Shape ------------------------------------------------------------------
    @property
    def dimension(self) -> int:
        """Dimension of the complex: 1, 2 or 3."""
        return self._c.dimension

    @property
    def embedding_dimension(self) -> int:
        """Number of position fields (px, py, pz) the vertices carry."""
        return self._c.embedding_dimension

    @property
    def counts(self) -> tuple[int, ...]:
        """Cell counts per dimension, ``(n_0, ..., n_D)``."""
        return tuple(self._c.counts())

    def count(self, dim: int) -> int:
        """Number of cells of dimension ``dim``."""
        return self._c.count(dim)

    @property
    def topology_version(self) -> int:
        """Incremented by every topology change (ids may move then)."""
        return self._c.topology_version

    def cell(self, dim: int, cell: int) -> Cell:
        """A :class:`Cell` naming the cell ``(dim, cell)`` across topology changes.

        Raises ``IndexError`` when the id is out of range.
        """
        return Cell(self, self._c.handle(dim, cell))

    # -- Incidence ----------------------------------------------------------------
    def faces(self, dim: int, cell: int) -> np.ndarray:
        """The (dim-1)-cells on the boundary of a cell, int64 of shape (k,).

        Edges list their two vertices (smaller id first); 2-cells their edges in
        cyclic order from the smallest; 3-cells their 2-cells by increasing id.
        """
        return self._c.faces(dim, cell)

    def cofaces(self, dim: int, cell: int) -> np.ndarray:
        """The (dim+1)-cells that have the cell as a face, int64 of shape (k,), sorted."""
        return self._c.cofaces(dim, cell)

    def incident(self, dim: int, cell: int, target: int) -> np.ndarray:
        """All cells of dimension ``target`` incident to the cell, int64, sorted."""
        return self._c.incident(dim, cell, target)

    def neighbors(self, dim: int, cell: int, p: int) -> np.ndarray:
        """The p-neighbours of a ``dim``-cell, as MGS defines them, int64, sorted.

        For ``p > dim``: the ``dim``-cells on the boundary of a common p-cell; for
        ``p < dim``: the ``dim``-cells sharing a p-cell on their boundary.
        """
        return self._c.neighbors(dim, cell, p)

    def vertices_of(self, dim: int, cell: int) -> np.ndarray:
        """The vertices of a cell; for a 2-cell, in loop order."""
        if dim == 2:
            # The engine's range check: slicing the CSR rows would take -1 for the last
            # row and return [] beyond the end.
            self._c.handle(dim, cell)
            offsets, loops = self._c.csr("loops", 2)
            return loops[offsets[cell] : offsets[cell + 1]].astype(np.int64)
        if dim == 0:
            return np.array([cell], dtype=np.int64)
        return self._c.incident(dim, cell, 0)

    def csr(self, relation: str, dim: int, target: int = -1) -> tuple[np.ndarray, np.ndarray]:
        """A whole relation as read-only CSR arrays ``(offsets int64 (n+1,), indices int32)``.

        ``relation`` is ``"faces"``, ``"cofaces"``, ``"loops"`` (vertices of the
        2-cells in loop order), ``"incident"`` or ``"neighbors"`` (these two take
        ``target``: the other dimension, or p). Row i is
        ``indices[offsets[i]:offsets[i+1]]``. The arrays share the engine's snapshot.
        """
        return self._c.csr(relation, dim, target)

    def face_diagonals(self) -> tuple[np.ndarray, np.ndarray]:
        """The two diagonal fibers of every quadrilateral 2-cell.

        Returns ``(ends, face)``: int64 arrays of shapes (m, 2) and (m,). Fibers are
        springs of the mechanics, not cells: fiber 2q+k of the q-th quad joins its
        loop vertices (0, 2) for k = 0 and (1, 3) for k = 1.
        """
        return self._c.face_diagonals()

    # -- Topology ---------------------------------------------------------------
    def boundary(self, dim: int) -> np.ndarray:
        """The ``dim``-cells on the boundary of the complex, int64, sorted."""
        return self._c.boundary(dim)

    def components(self) -> tuple[int, np.ndarray]:
        """``(count, label)``: connected components and an int32 label per vertex."""
        return self._c.components()

    def euler_characteristic(self) -> int:
        """The alternating sum of the cell counts."""
        return self._c.euler_characteristic()

    def betti(self) -> tuple[int, ...]:
        """Betti numbers over GF(2), ``(b_0, ..., b_D)``."""
        return tuple(self._c.betti())

    def is_valid(self) -> bool:
        """CGAL's map check, the attributes of every dart, and dense ids."""
        return self._c.is_valid()

    def validation_report(self) -> str:
        """Why the complex is invalid, or ``""``."""
        return self._c.validation_report()

    def sew(self, a: int, b: int, vertex_a: int, vertex_b: int) -> Renumbering:
        """Identify two boundary (D-1)-cells, pairing ``vertex_a`` of ``a`` with ``vertex_b`` of ``b``.

        The other vertices follow around the two cells in opposite directions.
        Merged cells combine their values by the merge policies; the last cells then
        move into the freed ids. Returns the renumbering: ``renamed[d][i]`` is the new id of the
        old d-cell ``i`` (int64; merged cells share their survivor's id). Raises
        :class:`topocoll.TopologyError` (complex unchanged) if the result cannot be
        held by a combinatorial map.
        """
        return self.sew_many([(a, b, vertex_a, vertex_b)])

    def sew_many(self, pairs: Iterable[Sequence[int]]) -> Renumbering:
        """Several sews as one edit: ``pairs`` of ``(a, b, vertex_a, vertex_b)``, ids before the edit.
        Returns the renumbering, as :meth:`sew`."""
        return tuple(self._c.sew([tuple(int(x) for x in p) for p in pairs]))

    def copy(self) -> Complex:
        """A deep copy (topology and values)."""
        return Complex(self._c.copy())

    @property
    def memory_bytes(self) -> int:
        """Bytes held by the map and the values."""
        return self._c.memory_bytes()

    # -- Values -------------------------------------------------------------------
    def field(self, dim: int, name: str) -> np.ndarray:
        """A numpy view of a field, sharing memory with the engine.

        dtype and shape: float64 (n,), int64 (n,), bool (n,), symbol: int32 ids
        (n,), cell<k>: int64 ids (n,), vec<k>: float64 (n, k). Writes go to the
        engine. A topology change moves the field to new storage: views taken
        before it keep the old values (they stay valid, but detached).
        Raises KeyError for an unknown field.
        """
        return self._c.field(dim, name)

    def present(self, dim: int, name: str) -> np.ndarray:
        """The presence mask of a field: bool view of shape (n,), writable."""
        return self._c.present(dim, name)

    def fields(self, dim: int) -> dict[str, str]:
        """The fields of a dimension: ``{name: type}`` in declaration order."""
        return {n: self._c.field_type(dim, n) for n in self._c.field_names(dim)}

    def add_field(self, dim: int, name: str, dtype: str, default: Any = None, *, present: bool = True) -> np.ndarray:
        """Add a field and return its view.

        ``dtype`` is one of float64, int64, bool, symbol, cell0..cell3, vec2..vec16.
        With ``present`` (the default) the field is on every cell, zero or
        ``default``; otherwise it is absent everywhere until written. ``default`` is
        checked against the type (FieldTypeError: a symbol or its name for symbol
        fields, an int for int64, a bool for bool, a cell id or CellRef of the right
        dimension for cell<k> (IndexError out of range), numbers for float64 and
        vec<k>); a default that does not fit adds no field.
        """
        # Adding a field that exists with the same type returns it (the engine's add).
        existed = isinstance(dim, int) and 0 <= dim <= self.dimension and name in self._c.field_names(dim)
        view = self._c.add_field(dim, name, dtype, present)
        if default is not None:
            try:
                view[...] = self._default_value(name, self._c.field_type(dim, name), default)
            except BaseException:
                # A default that does not fit leaves no new field behind: the call has no effect.
                if not existed:
                    self._c.remove_field(dim, name)
                raise
        return view

    def _default_value(self, name: str, kind: str, default: Any) -> Any:
        """What ``add_field`` writes for ``default`` into a field of type ``kind``: the
        value numpy stores, checked as :meth:`set_value` checks (numpy itself would
        truncate a float into an int64 field, or store a symbol id as a number)."""
        where = f"field {name!r} ({kind}): default {default!r}"
        is_symbol = isinstance(default, (_core.Symbol, str))
        if kind == "symbol":
            if not is_symbol:
                raise _core.FieldTypeError(f"{where} is not a symbol (topocoll.Symbol or its name)")
            return self.symbol(default.name if isinstance(default, _core.Symbol) else default)
        if is_symbol or isinstance(default, _core.CellRef) and not kind.startswith("cell"):
            raise _core.FieldTypeError(f"{where} does not fit the field")
        if kind.startswith("cell"):
            return self._default_cell(where, int(kind[4:]), default)
        if kind == "bool":
            if not isinstance(default, (bool, np.bool_)):
                raise _core.FieldTypeError(f"{where} is not a bool")
            return default
        if kind == "int64":
            if isinstance(default, (bool, np.bool_)) or not isinstance(default, (int, np.integer)):
                raise _core.FieldTypeError(f"{where} is not an int")
            if not -(2**63) <= default < 2**63:
                raise ValueError(f"{where} is outside the int64 range")
            return default
        return np.asarray(default, dtype=np.float64)

    def _default_cell(self, where: str, dim: int, default: Any) -> int:
        if isinstance(default, _core.CellRef):
            if default.dim != dim:
                raise _core.FieldTypeError(f"{where} refers to a {default.dim}-cell, not a {dim}-cell")
            default = default.id
        if isinstance(default, (bool, np.bool_)) or not isinstance(default, (int, np.integer)):
            raise _core.FieldTypeError(f"{where} is not a cell id")
        if not -1 <= default < self.count(dim):
            raise IndexError(f"{where}: cell id out of range (-1 or 0..{self.count(dim) - 1})")
        return int(default)

    def remove_field(self, dim: int, name: str) -> None:
        """Remove a field (KeyError if there is none)."""
        self._c.remove_field(dim, name)

    def record(self, dim: int, cell: int) -> dict[str, Any]:
        """The value of a cell: its present fields as a dict.

        Symbols come back as :class:`topocoll.Symbol`, cell references as
        :class:`topocoll.CellRef`, vectors as tuples.
        """
        return self._c.record(dim, cell)

    def fuse(self, dim: int, cell: int, record: Mapping[str, Any]) -> None:
        """Asymmetric fusion into the cell: ``value <- value + record`` (MGS ``r + r'``).

        Fields the dimension lacks are added (absent on the other cells). The
        whole record is checked before anything is written.
        """
        self._c.fuse(dim, cell, dict(record))

    def replace(self, dim: int, cell: int, record: Mapping[str, Any]) -> None:
        """``value <- record``: fields not in the record become absent on the cell."""
        self._c.replace(dim, cell, dict(record))

    def set_value(self, dim: int, cell: int, name: str, value: Any) -> None:
        """Write one field of one cell (FieldTypeError on a type mismatch)."""
        self._c.set_value(dim, cell, name, value)

    def get_value(self, dim: int, cell: int, name: str) -> Any:
        """Read one field of one cell (KeyError if absent on that cell)."""
        return self._c.get_value(dim, cell, name)

    def symbol(self, name: str) -> int:
        """The id of a symbol (interning it), as stored in symbol fields."""
        return self._c.symbol(name)

    def symbol_name(self, id: int) -> str:
        """The name of a symbol id."""
        return self._c.symbol_name(id)

    @property
    def symbols(self) -> list[str]:
        """All interned symbols, in id order."""
        return self._c.symbols()

    def declare_record(self, name: str, fields: Mapping[str, str]) -> None:
        """Declare a record type, e.g. ``declare_record("Vertex", {"px": "float64", "m": "float64"})``."""
        self._c.declare_record(name, list(fields.items()))

    @property
    def record_types(self) -> dict[str, list[tuple[str, str]]]:
        """The declared record types."""
        return self._c.record_types()

    def is_a(self, dim: int, cell: int, type_name: str) -> bool:
        """True if the cell holds every field of the record type, with its type."""
        return self._c.is_a(dim, cell, type_name)

    def set_policy(self, dim: int, name: str, merge: str = "average", split: str = "copy") -> None:
        """What a field becomes when cells merge (average, sum, min, max, keep) or split (copy, divide, absent)."""
        self._c.set_policy(dim, name, merge, split)

    def policy(self, dim: int, name: str) -> tuple[str, str]:
        """The ``(merge, split)`` policy of a field."""
        return self._c.policy(dim, name)

    def points(self) -> np.ndarray:
        """Vertex positions as a new float64 array of shape (n, embedding_dimension) (a copy)."""
        names = ["px", "py", "pz"][: self.embedding_dimension]
        with self.lock():
            return np.stack([self.field(0, n) for n in names], axis=1) if names else np.zeros((self.count(0), 0))

    def lock(self) -> AbstractContextManager[None]:
        """Holds the complex for a block of calls made by this thread::

            with c.lock():
                n = c.count(0)
                x = c.field(0, "px").copy()  # n rows: no other thread's edit in between

        Every call on a complex holds it already, for that call: calls from other
        threads on it (directly, or through a Mechanics, a scene or a transformation
        applied to it) wait, and calls on other complexes do not. The lock is
        re-entrant for this thread; the block must end on the thread that began it."""
        return self._c.lock()

    def save(self, path: str) -> None:
        """Save to HDF5 (see :func:`topocoll.save`)."""
        _core.save(self._c, str(path))

    def __repr__(self) -> str:
        fields = {d: list(self.fields(d)) for d in range(self.dimension + 1) if self.fields(d)}
        return f"Complex(dimension={self.dimension}, counts={self.counts}, fields={fields})"

    def _repr_png_(self) -> bytes | None:
        """A 640 x 400 picture of the complex, for Jupyter (None where no off-screen
        GL is available, so that the text repr shows instead)."""
        from .render import RenderError, png_bytes, render

        if self.count(0) == 0 or "px" not in self.fields(0):
            return None
        try:
            return png_bytes(render(self, size=(640, 400)))
        except RenderError:
            return None


class Cell:
    """A cell of a :class:`Complex`, named so that the name outlives topology changes.

    Ids are positions: an edit that removes cells moves others into their ids. A
    ``Cell`` (from :meth:`Complex.cell`) follows its cell instead: :attr:`id` is
    its id now. Once an edit removed the cell, or merged it into another (a sew:
    the edit's renumbering says which), every use raises ``IndexError``; it never
    names the cell that took its id. Cells are equal when they name the same cell
    of the same complex. Saved files do not keep them.
    """

    __slots__ = ("_complex", "_handle")

    def __init__(self, complex: Complex, handle: _core.CellHandle):
        self._complex = complex
        self._handle = handle

    @property
    def complex(self) -> Complex:
        """The complex the cell was taken from."""
        return self._complex

    @property
    def dim(self) -> int:
        """The cell's dimension."""
        return self._handle.dim

    @property
    def id(self) -> int:
        """The cell's id now (``IndexError`` once the cell is gone)."""
        return self._complex._c.id_of(self._handle)

    @property
    def alive(self) -> bool:
        """False once an edit removed the cell or merged it into another."""
        return self._complex._c.alive(self._handle)

    def record(self) -> dict[str, Any]:
        """The cell's value (see :meth:`Complex.record`)."""
        return self._complex.record(self.dim, self.id)

    def __getitem__(self, name: str) -> Any:
        """One field of the cell (``KeyError`` if absent on it)."""
        return self._complex.get_value(self.dim, self.id, name)

    def __setitem__(self, name: str, value: Any) -> None:
        self._complex.set_value(self.dim, self.id, name, value)

    def faces(self) -> np.ndarray:
        """The ids of the (dim-1)-cells on its boundary, int64 of shape (k,)."""
        return self._complex.faces(self.dim, self.id)

    def cofaces(self) -> np.ndarray:
        """The ids of the (dim+1)-cells it bounds, int64 of shape (k,)."""
        return self._complex.cofaces(self.dim, self.id)

    def __eq__(self, other: object) -> bool:
        return isinstance(other, Cell) and self._complex is other._complex and self._handle == other._handle

    def __hash__(self) -> int:
        return hash(self._handle)

    def __repr__(self) -> str:
        if self.alive:
            return f"Cell(dim={self.dim}, id={self.id})"
        return f"Cell(dim={self.dim}, gone; taken as id {self._handle.taken_as})"
