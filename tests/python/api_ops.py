"""Random calls on the Python API and the invariants they must keep, shared by the
property-based tests (test_properties.py, Hypothesis) and the fuzzing harness
(bench/fuzz_api.py, atheris).

Both drive the same operations; only where the choices come from differs: a
:class:`Chooser` is Hypothesis's ``data.draw`` in the tests and atheris's
``FuzzedDataProvider`` in the harness. Every call must return or raise one of the
exceptions docs/python.md documents (:data:`DOCUMENTED`); anything else propagates
and is a finding. After every mutation the complex must be valid, and a save must
load back exactly (or be refused with a documented exception).
"""

from __future__ import annotations

import math
import os
from collections.abc import Callable, Sequence
from typing import Any

import numpy as np
import topocoll as tc
from topocoll import rules as R

#: The exceptions bad input may raise (docs/python.md); FieldTypeError is a TypeError
#: and a ValueError, TopologyError a ValueError.
DOCUMENTED: tuple[type[BaseException], ...] = (
    ValueError,
    IndexError,
    KeyError,
    TypeError,
    OSError,
    tc.FieldTypeError,
    tc.TopologyError,
)


class CallbackError(Exception):
    """Raised by the Python guards and right-hand sides below: an apply must let it
    through as it is (not as a RuntimeError or a crash)."""


class Chooser:
    """Where the random choices come from."""

    def integer(self, lo: int, hi: int) -> int:
        raise NotImplementedError

    def boolean(self) -> bool:
        return self.integer(0, 1) == 1

    def choice(self, options: Sequence[Any]) -> Any:
        return options[self.integer(0, len(options) - 1)]

    def number(self) -> float:
        """A float, special values included."""
        return self.choice(FLOATS) if self.boolean() else self.integer(-1000, 1000) / 8


def attempt(fn: Callable[..., Any], *args: Any, **kwargs: Any) -> tuple[bool, Any]:
    """``(True, result)``, or ``(False, exception)`` for a documented exception with a
    message. Any other exception propagates: it is a finding."""
    try:
        return True, fn(*args, **kwargs)
    except DOCUMENTED as e:
        assert str(e), f"{type(e).__name__} without a message"
        return False, e


# -- Values of every kind, good and bad ---------------------------------------------------

FLOATS = (0.0, -0.0, 1.5, -2.25, 1e308, -1e308, 5e-324, math.inf, -math.inf, math.nan)
INTS = (0, 1, -1, 7, 2**31, 2**63 - 1, -(2**63), 2**63, -(2**63) - 1, 2**70)
SYMBOLS = ("cell", "token", "back", "wall", "")
FIELD_NAMES = ("u", "k", "flag", "s", "c", "v", "w", "px", "value", "dead", "divide", "collapse", "1bad", "", "a b")
GOOD_TYPES = (
    "float64",
    "int64",
    "bool",
    "symbol",
    "cell0",
    "cell1",
    "cell2",
    "cell3",
    "vec2",
    "vec3",
    "vec16",
)
BAD_TYPES = ("vec1", "vec17", "cell4", "float32", "", "int", "vec", "cell-1", "symbol ")


def a_float_array(choose: Chooser, length: int, width: int | None = None) -> np.ndarray:
    """A float64 array, sometimes non-contiguous (every other row of a larger one) or
    read-only."""
    shape: tuple[int, ...] = (length,) if width is None else (length, width)
    if choose.boolean():
        a = np.arange(2 * int(np.prod(shape)), dtype=np.float64).reshape((2 * length,) + shape[1:])[::2]
    else:
        a = np.full(shape, choose.number())
    if choose.boolean():
        a.setflags(write=False)
    return a


def a_value(c: tc.Complex, choose: Chooser) -> Any:
    """A value of any kind set_value, fuse, replace or a default may be given."""
    kind = choose.integer(0, 13)
    if kind == 0:
        return choose.number()
    if kind == 1:
        return choose.choice(INTS)
    if kind == 2:
        return choose.boolean()
    if kind == 3:
        return choose.choice((np.bool_(True), np.int32(3), np.float32(1.5), np.int64(-2), np.uint64(2**64 - 1)))
    if kind == 4:
        return tc.Symbol(choose.choice(SYMBOLS))
    if kind == 5:
        return choose.choice(SYMBOLS)
    if kind == 6:
        return tc.CellRef(choose.integer(0, 3), choose.integer(-2, 6))
    if kind == 7:
        return [choose.number() for _ in range(choose.integer(0, 17))]
    if kind == 8:
        return a_float_array(choose, choose.integer(0, 4))
    if kind == 9:
        return choose.choice(([1.0, "x"], [[1.0], [2.0]], (1.0, None), np.zeros((2, 2))))
    if kind == 10:
        return choose.choice((None, object(), b"bytes", {}, 1 + 2j))
    if kind == 11:
        return tc.CellRef(choose.integer(0, 3), choose.integer(-1, max(0, c.count(0) - 1)))
    return choose.integer(-3, 10)


def a_dim(c: tc.Complex, choose: Chooser) -> int:
    """A dimension, sometimes one the complex does not have."""
    return choose.integer(0, c.dimension) if choose.integer(0, 5) else choose.choice((-1, c.dimension + 1, 4, 7))


def a_cell(c: tc.Complex, dim: int, choose: Chooser) -> int:
    """A cell id of dimension dim, sometimes out of range."""
    n = c.count(dim) if 0 <= dim <= c.dimension else 0
    if n and choose.integer(0, 5):
        return choose.integer(0, n - 1)
    return choose.choice((-1, n, n + 1, -(2**40), 2**62))


def a_field(c: tc.Complex, choose: Chooser) -> tuple[int, str] | None:
    """An existing field (dim, name), if there is one."""
    fields = [(d, n) for d in range(c.dimension + 1) for n in c.fields(d) if n != "uid"]  # uid: State's own
    return choose.choice(fields) if fields else None


# -- Snapshots: what an exact round trip keeps, what a failed call must not change ---------


def snapshot(c: tc.Complex) -> dict[str, Any]:
    """Everything a saved file holds, as comparable plain values (field values as
    bytes: NaN compares equal to itself, -0.0 differs from 0.0)."""
    dims = range(c.dimension + 1)
    return {
        "dimension": c.dimension,
        "counts": c.counts,
        "fields": [list(c.fields(d).items()) for d in dims],
        "values": {(d, n): _present_bytes(c, d, n) for d in dims for n in c.fields(d)},
        "policies": {(d, n): c.policy(d, n) for d in dims for n in c.fields(d)},
        "symbols": c.symbols,
        "records": c.record_types,
        "topology": _topology(c),
    }


def _present_bytes(c: tc.Complex, d: int, name: str) -> tuple[bytes, bytes]:
    """The presence mask and the values of the cells that have the field (what an
    absent cell holds is not part of its value)."""
    present = np.asarray(c.present(d, name), dtype=bool)
    return present.tobytes(), np.ascontiguousarray(c.field(d, name)[present]).tobytes()


def _topology(c: tc.Complex) -> list[bytes]:
    relations = [c.csr("faces", d) for d in range(1, c.dimension + 1)]
    if c.dimension >= 2:
        relations.append(c.csr("loops", 2))
    return [a.tobytes() for pair in relations for a in pair]


# -- Invariants ------------------------------------------------------------------------------

_DTYPES = {"float64": np.float64, "int64": np.int64, "bool": np.bool_, "symbol": np.int32}


def check_consistent(c: tc.Complex) -> None:
    """The map is valid and every field has one row per cell, with its documented dtype and shape."""
    assert c.is_valid(), c.validation_report()
    counts = c.counts
    assert len(counts) == c.dimension + 1 and all(n >= 0 for n in counts)
    for d in range(c.dimension + 1):
        for name, kind in c.fields(d).items():
            view = c.field(d, name)
            dtype = _DTYPES.get(kind, np.int64 if kind.startswith("cell") else np.float64)
            shape = (counts[d], int(kind[3:])) if kind.startswith("vec") else (counts[d],)
            assert view.dtype == dtype and view.shape == shape, (d, name, kind, view.dtype, view.shape)
            assert c.present(d, name).shape == (counts[d],)


#: Loads refused by the known bug below, counted (the harness reports them).
KNOWN_UNLOADABLE = {"count": 0, "reversed": 0}


def same_complex(a: tc.Complex, b: tc.Complex, glued: bool) -> bool:
    """The same snapshot; for a glued complex (or a file's), up to the rows of 2-cells
    without a direction (see check_round_trip's known bugs)."""
    mine, theirs = snapshot(a), snapshot(b)
    if theirs == mine:
        return True
    if not glued or {k for k in mine if mine[k] != theirs[k]} != {"topology"}:
        return False
    KNOWN_UNLOADABLE["reversed"] += 1
    return _only_undirected_2_cells_differ(a, b)


def _only_undirected_2_cells_differ(a: tc.Complex, b: tc.Complex) -> bool:
    """The relations agree but for rows of 2-cells without a direction (fewer than three
    distinct edges, or an edge twice), which hold the same edges and vertices."""
    if a.dimension < 2 or a.counts != b.counts:
        return False
    for d in range(1, a.dimension + 1):
        if d != 2 and any(x.tobytes() != y.tobytes() for x, y in zip(a.csr("faces", d), b.csr("faces", d))):
            return False
    for f in range(a.count(2)):
        edges, back = a.faces(2, f), b.faces(2, f)
        loop, loop_back = a.vertices_of(2, f), b.vertices_of(2, f)
        if np.array_equal(edges, back) and np.array_equal(loop, loop_back):
            continue
        undirected = len(set(edges.tolist())) < max(3, len(edges))
        same = sorted(edges.tolist()) == sorted(back.tolist()) and sorted(loop.tolist()) == sorted(loop_back.tolist())
        if not (undirected and same):
            return False
    return True


def check_round_trip(c: tc.Complex, path: str, glued: bool = False) -> tc.Complex | None:
    """Saves and loads back: the same complex, or a documented refusal that leaves no file.

    Known bugs, not fixed here (reported; the file format is another module's):

    - ``sew`` and edge collapses can glue a cell to itself (a 3-cell meeting itself
      along an edge, a 2-cell whose loop folds), which the map holds but the file's
      incidence lists cannot: save writes it, load refuses it in from_incidence. That
      refusal is tolerated for complexes a sew or a collapse made (``glued``).
    - A 2-cell of one or two edges, or one that lists an edge twice, has no direction
      in the file (its edge list reads the same both ways round): a component of
      such cells only loads with them reversed, and a copy of a glued one may list
      them the other way round. Those rows may differ, as the same edges in another
      order.
    """
    if os.path.exists(path):
        os.remove(path)
    ok, _ = attempt(tc.save, c, path)
    if not ok:
        assert not os.path.exists(path), "a refused save left a file"
        return None
    try:
        back = tc.load(path)  # a file just saved must load
    except OSError as e:
        if glued and "/cells: from_incidence:" in str(e):
            KNOWN_UNLOADABLE["count"] += 1
            return None
        raise
    assert same_complex(c, back, True)
    check_consistent(back)
    assert back.betti() == c.betti()
    return back


# -- The state the operations work on ----------------------------------------------------------


class State:
    """A complex under test, the cells named on it, and a directory for its files."""

    def __init__(self, complex: tc.Complex, directory: str):
        self.c = complex
        self.directory = directory
        self.saves = 0
        #: (Cell, dimension, the uid its cell had when taken): a Cell follows its cell.
        self.cells: list[tuple[tc.Cell, int, int]] = []
        self.gone: list[tc.Cell] = []
        #: A sew made this complex (see check_round_trip's known bug).
        self.glued = False

    def replace_complex(self, complex: tc.Complex, glued: bool = False) -> None:
        self.c = complex
        self.cells.clear()
        self.gone.clear()
        self.glued = glued

    def check(self) -> None:
        check_consistent(self.c)
        self.check_cells()

    def check_cells(self) -> None:
        """A live Cell names a cell in range that still has the uid it had; a gone Cell
        raises IndexError and never comes back."""
        still = []
        for cell, d, uid in self.cells:
            if cell.alive:
                i = cell.id
                assert 0 <= i < self.c.count(d)
                if self.c.present(d, "uid")[i]:
                    assert self.c.field(d, "uid")[i] == uid, (d, i, uid)
                still.append((cell, d, uid))
            else:
                self.gone.append(cell)
        self.cells = still
        for cell in self.gone:
            assert not cell.alive
            ok, err = attempt(lambda x=cell: x.id)
            assert not ok and isinstance(err, IndexError), err


# -- Building ------------------------------------------------------------------------------------


def a_builder_call(choose: Chooser) -> tuple[Callable[..., tc.Complex], tuple[Any, ...]]:
    """A builder and arguments, small and sometimes bad."""
    size = (-1, 0, 1, 2, 3, 4, 2**31)
    length = (1.0, 0.5, 0.0, -1.0, math.nan, math.inf, 1e300)
    kind = choose.integer(0, 9)
    if kind == 0:
        return tc.sheet, (choose.choice(size[:5]), choose.choice(size[:4]), choose.choice(length))
    if kind == 1:
        return tc.grid, (choose.choice(size), choose.choice(size[:5]), choose.choice(length))
    if kind == 2:
        return tc.ring, (choose.choice((2, 3, 4, 6, 0)), choose.choice(length))
    if kind == 3:
        return tc.line, (choose.choice((0, 1, 2, 5)), choose.choice(length))
    if kind == 4:
        return tc.closed_ring_of_cubes, (choose.choice((2, 3, 4)), choose.choice((0, 1, 2)), 1.0)
    if kind == 5:
        return tc.icosahedron, ()
    if kind == 6:
        return tc.cube_surface, (choose.choice(length),)
    if kind == 7:
        return tc.triangle, (choose.choice(length),)
    if kind == 8:
        return tc.from_arrays, a_mesh(choose)
    return tc.from_polygons, a_polygon_mesh(choose)


def a_mesh(choose: Chooser) -> tuple[Any, Any]:
    """Points and cells for from_arrays: a strip of triangles or quads, sometimes with bad ids,
    float or bool ids, the wrong shapes, non-contiguous or read-only arrays."""
    n = choose.integer(1, 4)
    k = choose.choice((3, 4, 4, 8, 2, 5))
    width = choose.choice((2, 3, 3, 1, 4))
    points = a_float_array(choose, 2 * (n + 1) + 8, width)
    if choose.boolean():
        points = np.random.default_rng(choose.integer(0, 99)).random((2 * (n + 1) + 8, width))
    if k == 3:
        cells = np.array([[2 * i, 2 * i + 1, 2 * i + 2] for i in range(n)])
    elif k == 4:
        cells = np.array([[2 * i, 2 * i + 1, 2 * i + 3, 2 * i + 2] for i in range(n)])
    else:
        cells = np.arange(k * n).reshape(n, k)
    cells = _damage_ids(choose, cells)
    return points, cells


def a_polygon_mesh(choose: Chooser) -> tuple[Any, Any, Any]:
    sizes = [choose.choice((3, 4, 5, 2)) for _ in range(choose.integer(0, 3))]
    offsets = np.concatenate([[0], np.cumsum(sizes)]).astype(np.int64)
    vertices = np.concatenate([np.arange(s) + 2 * p for p, s in enumerate(sizes)] or [np.zeros(0)]).astype(np.int64)
    points = np.random.default_rng(choose.integer(0, 99)).random((int(vertices.max(initial=0)) + 1, 2))
    if choose.boolean():
        offsets = _damage_ids(choose, offsets)
    else:
        vertices = _damage_ids(choose, vertices)
    return points, offsets, vertices


def _damage_ids(choose: Chooser, ids: np.ndarray) -> Any:
    how = choose.integer(0, 9)
    if how == 1 and ids.size:
        ids = ids.copy()
        ids.flat[choose.integer(0, ids.size - 1)] = choose.choice((-1, 10**6, 2**62))
    elif how == 2:
        ids = ids + 0.5
    elif how == 3:
        ids = ids.astype(np.float64)  # integral floats are ids
    elif how == 4:
        ids = ids.astype(bool)
    elif how == 5:
        ids = ids.reshape(-1)
    elif how == 6:
        ids = np.repeat(ids, 2, axis=0)[::2]  # non-contiguous
    elif how == 7:
        ids = ids.copy()
        ids.setflags(write=False)
    elif how == 8:
        ids = ids.tolist()
    return ids


def build(choose: Chooser) -> tc.Complex | None:
    """Calls a random builder: a valid complex with its documented counts, or a documented exception."""
    fn, args = a_builder_call(choose)
    ok, c = attempt(fn, *args)
    if not ok:
        return None
    assert c.is_valid(), (fn.__name__, args, c.validation_report())
    check_consistent(c)
    if fn is tc.sheet:
        nx, ny = args[0], args[1]
        assert c.counts == (
            2 * (nx + 1) * (ny + 1),
            2 * nx * (ny + 1) + 2 * (nx + 1) * ny + (nx + 1) * (ny + 1),
            2 * nx * ny + nx * (ny + 1) + (nx + 1) * ny,
            nx * ny,
        )
    if fn is tc.grid:
        nx, ny = args[0], args[1]
        assert c.counts == ((nx + 1) * (ny + 1), nx * (ny + 1) + (nx + 1) * ny, nx * ny)
    return c


# -- Fields and values -----------------------------------------------------------------------------


def op_add_field(s: State, choose: Chooser) -> None:
    """add_field of every dtype, good and bad, with or without a default: on failure
    nothing is added."""
    c = s.c
    d, name = a_dim(c, choose), choose.choice(FIELD_NAMES)
    kind = choose.choice(GOOD_TYPES) if choose.integer(0, 4) else choose.choice(BAD_TYPES)
    default = a_value(c, choose) if choose.boolean() else None
    before = snapshot(c)
    ok, view = attempt(c.add_field, d, name, kind, default, present=choose.boolean())
    if ok:
        assert c.fields(d)[name] == tc._core.parse_field_type(kind)
        assert np.shares_memory(view, c.field(d, name)) or view.size == 0
    else:
        after = snapshot(c)
        before["symbols"] = after["symbols"]  # a failed call may have interned the symbol it named
        assert after == before, [(k, before[k], after[k]) for k in after if after[k] != before[k]]


def op_remove_field(s: State, choose: Chooser) -> None:
    d, name = a_dim(s.c, choose), choose.choice(FIELD_NAMES)
    had = 0 <= d <= s.c.dimension and name in s.c.fields(d)
    ok, _ = attempt(s.c.remove_field, d, name)
    assert ok == (had and not (d == 0 and name in ("px", "py", "pz")[: s.c.embedding_dimension]))
    if ok:
        assert name not in s.c.fields(d)


def an_array_for(view: np.ndarray, choose: Chooser) -> Any:
    """What to write into a field view: the right shape or not, any dtype, sometimes
    non-contiguous or read-only."""
    n = view.shape[0] + choose.choice((0, 0, 0, 1, -1))
    n = max(n, 0)
    shape = (n,) + view.shape[1:]
    if len(shape) == 2 and choose.integer(0, 4) == 0:
        shape = (n, shape[1] + choose.choice((1, -1)))
    dtype = choose.choice((np.float64, np.float32, np.int64, np.int32, np.uint8, np.bool_, np.complex128, object, str))
    rng = np.random.default_rng(choose.integer(0, 2**16))
    if dtype is str:
        a: Any = np.full(shape, choose.choice(("1", "x", "")))
    elif dtype is object:
        a = np.full(shape, choose.choice((None, 1.5, "x")), dtype=object)
    else:
        a = (rng.integers(-3, 10, size=shape)).astype(dtype)
    if choose.boolean() and a.ndim >= 1 and a.size:
        a = np.repeat(a, 2, axis=0)[::2]  # non-contiguous, same shape
    if choose.boolean():
        a.setflags(write=False)
    if choose.integer(0, 5) == 0:
        return choose.choice((choose.number(), choose.choice(INTS), tc.Symbol("cell"), None, "x"))
    return a


def op_write_view(s: State, choose: Chooser) -> None:
    """Writes a field through its numpy view; the engine then reads what numpy stored."""
    f = a_field(s.c, choose)
    if f is None:
        return
    d, name = f
    view = s.c.field(d, name)
    if choose.integer(0, 3) == 0 and view.shape[0]:
        rows: Any = choose.integer(0, view.shape[0] - 1)
    else:
        rows = Ellipsis
    with np.errstate(all="ignore"):
        ok, _ = _numpy_write(view, rows, an_array_for(view, choose))
    if ok and choose.boolean():
        s.c.present(d, name)[...] = choose.boolean()
    _check_engine_reads_view(s.c, d, name, choose)


def _numpy_write(view: np.ndarray, rows: Any, value: Any) -> tuple[bool, Any]:
    import warnings

    with warnings.catch_warnings():
        warnings.simplefilter("ignore")  # ComplexWarning: the imaginary part dropped
        try:
            return attempt(view.__setitem__, rows, value)
        except OverflowError as e:  # numpy's own error for a Python int beyond the dtype
            return False, e


def _check_engine_reads_view(c: tc.Complex, d: int, name: str, choose: Chooser) -> None:
    """get_value at a row reads what the view holds (zero copy), or raises a documented
    exception (a symbol id written that names no symbol: IndexError)."""
    view = c.field(d, name)
    if not view.shape[0]:
        return
    i = choose.integer(0, view.shape[0] - 1)
    ok, value = attempt(c.get_value, d, i, name)
    if not c.present(d, name)[i]:
        assert not ok and isinstance(value, KeyError)
        return
    kind = c.fields(d)[name]
    if kind == "symbol":
        if ok:
            assert c.symbol(value.name) == view[i]
        else:
            assert isinstance(value, IndexError)
        return
    assert ok, value
    if kind.startswith("cell"):
        assert value == tc.CellRef(int(kind[4:]), int(view[i]))
    elif kind.startswith("vec"):
        assert np.array(value).tobytes() == view[i].tobytes()
    else:
        assert np.array(value, dtype=view.dtype).tobytes() == view[i : i + 1].tobytes()


def op_set_value(s: State, choose: Chooser) -> None:
    """set_value of any value into any field of any cell: written, or nothing changed."""
    c = s.c
    f = a_field(c, choose)
    d, name = f if f and choose.integer(0, 4) else (a_dim(c, choose), choose.choice(FIELD_NAMES))
    i = a_cell(c, d, choose)
    value = a_value(c, choose)
    before = snapshot(c)
    ok, _ = attempt(c.set_value, d, i, name, value)
    if not ok:
        after = snapshot(c)
        before["symbols"] = after["symbols"]
        assert after == before
        return
    assert c.present(d, name)[i]
    _check_engine_reads_view(c, d, name, choose)


def op_fuse_or_replace(s: State, choose: Chooser) -> None:
    """fuse and replace a record of random fields: "the whole record is checked before
    anything is written"."""
    c = s.c
    d = a_dim(c, choose)
    i = a_cell(c, d, choose)
    record = {choose.choice(FIELD_NAMES): a_value(c, choose) for _ in range(choose.integer(0, 3))}
    how = c.fuse if choose.boolean() else c.replace
    before = snapshot(c)
    ok, _ = attempt(how, d, i, record)
    if not ok:
        after = snapshot(c)
        before["symbols"] = after["symbols"]
        assert after == before
        return
    readable, got = attempt(c.record, d, i)  # IndexError if a view wrote a symbol id that names nothing
    if readable:
        assert set(record) <= set(got) if how == c.fuse else set(record) == set(got)


def op_read(s: State, choose: Chooser) -> None:
    """Reads of every kind with any arguments: results of the documented dtype and range."""
    c = s.c
    d = a_dim(c, choose)
    i = a_cell(c, d, choose)
    q = choose.integer(0, 9)
    if q == 0:
        attempt(c.record, d, i)
    elif q == 1:
        attempt(c.get_value, d, i, choose.choice(FIELD_NAMES))
    elif q <= 5:
        fn = (c.faces, c.cofaces, c.vertices_of)[q - 2] if q < 5 else c.neighbors
        args = (d, i) if q < 5 else (d, i, a_dim(c, choose))
        ok, ids = attempt(fn, *args)
        if ok:
            assert ids.dtype == np.int64 and ids.ndim == 1
    elif q == 6:
        target = a_dim(c, choose)
        ok, ids = attempt(c.incident, d, i, target)
        if ok:
            assert ids.dtype == np.int64 and (ids.size == 0 or 0 <= ids.min() <= ids.max() < c.count(target))
    elif q == 7:
        ok, ids = attempt(c.boundary, d)
        if ok:
            assert ids.dtype == np.int64
    elif q == 8:
        relation = choose.choice(("faces", "cofaces", "loops", "incident", "neighbors", "nope"))
        ok, csr = attempt(c.csr, relation, d, a_dim(c, choose))
        if ok:
            offsets, indices = csr
            assert offsets.dtype == np.int64 and indices.dtype == np.int32 and offsets[-1] == indices.size
    else:
        attempt(c.symbol_name, choose.integer(-2, len(c.symbols) + 1))
        attempt(c.policy, d, choose.choice(FIELD_NAMES))
        attempt(c.is_a, d, i, choose.choice(("Vertex", "R", "")))


def op_policies_and_records(s: State, choose: Chooser) -> None:
    c = s.c
    d = a_dim(c, choose)
    if choose.boolean():
        merge = choose.choice(("average", "sum", "min", "max", "keep", "median"))
        split = choose.choice(("copy", "divide", "absent", "half"))
        ok, _ = attempt(c.set_policy, d, choose.choice(FIELD_NAMES), merge, split)
    else:
        fields = {
            choose.choice(FIELD_NAMES): choose.choice(GOOD_TYPES + BAD_TYPES) for _ in range(choose.integer(0, 3))
        }
        attempt(c.declare_record, choose.choice(("Vertex", "R", "", "1x")), fields)


def op_symbols(s: State, choose: Chooser) -> None:
    name = choose.choice(SYMBOLS)
    ok, sid = attempt(s.c.symbol, name)
    assert ok == (name != ""), sid  # a symbol needs a name
    if ok:
        assert s.c.symbol_name(sid) == name and s.c.symbols[sid] == name


# -- Cells named across edits --------------------------------------------------------------------------


def op_take_cell(s: State, choose: Chooser) -> None:
    """Names a cell with a Cell, and gives its dimension a uid field (an int64 that
    follows the cells: merges keep the survivor's, splits copy it) if it has none."""
    c = s.c
    d = a_dim(c, choose)
    i = a_cell(c, d, choose)
    ok, cell = attempt(c.cell, d, i)
    if not ok:
        assert isinstance(cell, IndexError)
        return
    fields = c.fields(d)
    if "uid" not in fields:
        c.add_field(d, "uid", "int64")[:] = np.arange(c.count(d))
        c.set_policy(d, "uid", merge="keep", split="copy")
    if len(s.cells) < 16:
        uid = int(c.field(d, "uid")[i])
        s.cells.append((cell, d, uid))


# -- Topology edits --------------------------------------------------------------------------------------


def op_sew(s: State, choose: Chooser) -> None:
    """Sews random cell and vertex ids: a valid complex, or a documented error and the complex unchanged."""
    c = s.c
    top = c.dimension - 1
    pairs = [
        (a_cell(c, top, choose), a_cell(c, top, choose), a_cell(c, 0, choose), a_cell(c, 0, choose))
        for _ in range(choose.integer(1, 2))
    ]
    before = snapshot(c)
    old = c.counts
    ok, renamed = attempt(c.sew_many, pairs)
    if not ok:
        assert snapshot(c) == before
        return
    s.glued = True
    _check_renumbering(renamed, old, c.counts)


def _check_renumbering(renamed: Sequence[np.ndarray], old: Sequence[int], new: Sequence[int]) -> None:
    for d, table in enumerate(renamed[: len(old)]):
        assert table.dtype == np.int64 and table.shape == (old[d],)
        assert table.size == 0 or (-1 <= table.min() and table.max() < new[d])


def _flag(c: tc.Complex, d: int, name: str, choose: Chooser) -> np.ndarray:
    if name not in c.fields(d):
        c.add_field(d, name, "bool")
    elif c.fields(d)[name] != "bool":
        c.remove_field(d, name)
        c.add_field(d, name, "bool")
    flags = c.field(d, name)
    c.present(d, name)[:] = True
    rng = np.random.default_rng(choose.integer(0, 2**16))
    flags[:] = rng.random(flags.shape[0]) < choose.choice((0.0, 0.2, 0.5, 1.0))
    return flags.copy()


def a_patch(s: State, choose: Chooser) -> tuple[Any, str] | None:
    """A patch of the model library, its flags set at random, or a user patch."""
    c = s.c
    kind = choose.integer(0, 4)
    if kind == 0:
        _flag(c, c.dimension, "dead", choose)
        return R.models.death(c.dimension if choose.integer(0, 5) else choose.integer(0, 4)), "death"
    if kind == 1:
        _flag(c, 3 if c.dimension == 3 else c.dimension, "divide", choose)
        return R.models.division(), "division"
    if kind == 2 and c.dimension >= 1:
        _flag(c, 1, "collapse", choose)
        return R.models.collapse(), "collapse"
    if kind == 3:
        return a_split_patch(choose), "split"
    return R.models.surgery(choose.integer(1, 4), choose.choice((1e-3, 0.5, -1.0, math.nan))), "surgery"


def a_split_patch(choose: Chooser) -> R.Patch:
    """Every edge whose ends pass a test gets a vertex at parameter t (the tests' split)."""
    p = R.Patch("split", parameters={"t": choose.choice((0.5, 0.25, -1.0, math.nan))})
    a, b = p.vertices("a", "b", keep=True)
    e = p.cell("e", 1, vertices=(a, b))
    p.where(a.px < b.px if choose.boolean() else a.px + b.px > choose.number())
    p.split_edge(e, "m", px=a.px + R.param("t") * (b.px - a.px))
    return p


def an_apply_options(choose: Chooser) -> dict[str, Any]:
    """Apply options, sometimes bad (threads are chosen by the caller: results must not depend on them)."""
    o: dict[str, Any] = {}
    if choose.boolean():
        o["strategy"] = choose.choice(tc.rules.STRATEGIES + ("nope",)) if choose.integer(0, 5) else "nope"
    if choose.boolean():
        o["seed"] = choose.choice((0, 1, 7, 2**63, 2**64 - 1, -1, 2**64))
    if choose.boolean():
        o["until_fixpoint"] = choose.boolean()
    if choose.integer(0, 3) == 0:
        o["parameters"] = choose.choice(
            ({"rate": 0.25}, {"t": 0.5}, {"nope": 1.0}, {"rate": "x"}, {1: 2.0}, {"rate": 2**70})
        )
    if choose.integer(0, 4) == 0:
        o["every"] = choose.choice((1, 0, -1))
    return o


def an_iterations(choose: Chooser) -> Any:
    return choose.choice((0, 1, 1, 2, 3)) if choose.integer(0, 6) else choose.choice((-1, 1.5, math.nan, math.inf, "2"))


def apply_twice(s: State, what: Any, choose: Chooser) -> tuple[bool, Any]:
    """Applies to the complex and to a copy, with different thread counts: the same
    result, the same complex, or the same exception."""
    c = s.c
    twin = c.copy()
    before = snapshot(c)
    iterations = an_iterations(choose)
    options = an_apply_options(choose)
    threads = choose.choice(((1, 2), (0, 1), (2, 3), (1, 1)))
    ok, r = attempt(R.apply, c, what, iterations, threads=threads[0], **options)
    ok2, r2 = attempt(R.apply, twin, what, iterations, threads=threads[1], **options)
    context = (iterations, options, threads, r, r2)
    assert ok == ok2, context
    if not ok:
        assert type(r) is type(r2), context
        if iterations in (0, 1):
            # A failed step leaves the complex as it was; compiling may have added the
            # fields the rule creates (absent everywhere), as documented.
            assert _without_fields_added(snapshot(c), before) == before, context
        return False, r
    assert r == r2, context
    assert same_complex(c, twin, s.glued), ("the result depends on the thread count",) + context
    return True, r


def _without_fields_added(after: dict[str, Any], before: dict[str, Any]) -> dict[str, Any]:
    """``after`` without the fields ``before`` lacks that no cell has."""
    out = dict(after)
    old = {(d, n) for d, fields in enumerate(before["fields"]) for n, _ in fields}
    added = {k for k, (mask, _) in after["values"].items() if k not in old and not any(mask)}
    out["fields"] = [[(n, t) for n, t in fields if (d, n) not in added] for d, fields in enumerate(after["fields"])]
    out["values"] = {k: v for k, v in after["values"].items() if k not in added}
    out["policies"] = {k: v for k, v in after["policies"].items() if k not in added}
    return out


#: Patches that split cells double a complex per call: beyond this, none is tried
#: (a fuzzer input of 20 splits would otherwise run for minutes).
MAX_CELLS = 3000


def op_patch(s: State, choose: Chooser) -> None:
    """A patch of the model library or a user patch, with random flags and options."""
    c = s.c
    if sum(c.counts) > MAX_CELLS:
        return
    made_ok, made = attempt(a_patch, s, choose)
    if not made_ok or made is None:
        return
    patch, kind = made
    old_counts, old_chi, old_betti = c.counts, c.euler_characteristic(), c.betti()
    ok, r = apply_twice(s, patch, choose)
    if not ok:
        return
    s.glued = s.glued or (kind == "collapse" and r.applied != [0])
    if r.renamed and r.steps == 1:  # renamed is about the last step's complex
        _check_renumbering(r.renamed, old_counts, c.counts)
    if kind in ("division", "split") and r.renamed:
        # Subdivisions keep the topology: same Euler characteristic and Betti numbers.
        assert c.euler_characteristic() == old_chi and c.betti() == old_betti
        assert all(n >= o for n, o in zip(c.counts, old_counts))
    if kind == "death" and r.renamed:
        assert c.count(c.dimension) < old_counts[c.dimension]


def op_refine(s: State, choose: Chooser) -> None:
    """A subdivision scheme on any complex: a documented error where it does not apply."""
    c = s.c
    if c.count(c.dimension) > 60:
        return
    scheme = choose.choice((R.models.loop_subdivision, R.models.catmull_clark, lambda: R.models.sierpinski(2)))()
    old_chi = c.euler_characteristic()
    ok, _ = attempt(R.models.refine, c, scheme, choose.choice((0, 1, 1, -1)), choose.choice((0, 1, 2)))
    if ok and scheme.name != "sierpinski":
        assert c.euler_characteristic() == old_chi


# -- Transformations with random expressions ----------------------------------------------------------------


def an_expr(c: R.Expr | Any, choose: Chooser, depth: int) -> Any:
    """A random expression over element c: its fields, constants (huge ints and
    non-finite floats included), a parameter, operators, folds."""
    if depth <= 0 or choose.integer(0, 3) == 0:
        leaf = choose.integer(0, 5)
        if leaf == 0:
            return choose.number()
        if leaf == 1:
            return choose.choice(INTS)
        if leaf == 2:
            return choose.boolean()
        if leaf == 3:
            return R.param(choose.choice(("rate", "nope")))
        return getattr(c, choose.choice(FIELD_NAMES[:10]))
    op = choose.integer(0, 7)
    x = an_expr(c, choose, depth - 1)
    if op == 0:
        return R.if_(an_expr(c, choose, depth - 1) > 0, x, an_expr(c, choose, depth - 1))
    if op == 1:
        fn = choose.choice((R.sqrt, R.abs_, R.exp, R.log, R.cos, R.to_float, lambda v: -v))
        return _safe(lambda: fn(x))
    if op == 2:
        return _safe(lambda: ~(x > 1))
    if op == 3:
        fold = choose.choice((R.neighborsfold, R.facesfold, R.cofacesfold))
        name = choose.choice(FIELD_NAMES[:6])
        return fold(c, {"acc": 0.0}, lambda acc, item: {"acc": acc.acc + R.to_float(item[name])}).acc
    y = an_expr(c, choose, depth - 1)
    binary = choose.choice(
        (
            lambda a, b: a + b,
            lambda a, b: a - b,
            lambda a, b: a * b,
            lambda a, b: a / b,
            lambda a, b: R.minimum(a, b),
            lambda a, b: R.maximum(a, b),
            lambda a, b: (a < b) | (a == b),
        )
    )
    return _safe(lambda: binary(x, y))


def _safe(make: Callable[[], Any]) -> Any:
    """Operators on plain Python constants compute in Python (1 / 0 raises there):
    such a subexpression becomes a constant."""
    try:
        return make()
    except (ZeroDivisionError, OverflowError, TypeError, ValueError):
        return 1.0


def a_transformation(c: tc.Complex, choose: Chooser) -> R.Transformation:
    x = R.var("x")
    n = a_dim(c, choose)
    p = choose.choice((None, None, n - 1, n + 1, n, -1, 5))
    target = choose.choice(FIELD_NAMES[:10])
    if choose.integer(0, 4):
        replacement: Any = [x + {target: an_expr(x, choose, 3)}]
    else:
        replacement = a_python_rhs(choose, target)
    guard = None
    if choose.integer(0, 3) == 0:
        guard = an_expr(x, choose, 2) > 0 if choose.boolean() else a_python_guard(choose)
    rule = R.rule([x], replacement, guard=guard, rate=choose.choice((1.0, 0.5, 0.0, -1.0, math.nan)))
    return R.Transformation("random", n=n, p=p, rules=[rule], parameters={"rate": 0.25})


def a_python_guard(choose: Chooser) -> Callable[..., Any]:
    how = choose.integer(0, 3)
    if how == 0:
        return lambda complex, cells: int(cells[0]) % 2 == 0
    if how == 1:

        def boom(complex: tc.Complex, cells: np.ndarray) -> bool:
            raise CallbackError("guard")

        return boom
    if how == 2:
        return lambda complex, cells: np.array([1, 2])  # no truth value: ValueError
    return lambda complex, cells: complex.count(0) > 0


def a_python_rhs(choose: Chooser, target: str) -> Callable[..., Any]:
    value = choose.choice((1.5, 2, True, "'cell", "x", 2**70, None, [1.0, 2.0]))
    how = choose.integer(0, 3)
    if how == 0:
        return lambda complex, cells: [{target: value} for _ in cells]
    if how == 1:
        return lambda complex, cells: []  # the wrong length

    if how == 2:

        def boom(complex: tc.Complex, cells: np.ndarray) -> list[dict[str, Any]]:
            raise CallbackError("rhs")

        return boom
    return lambda complex, cells: [5 for _ in cells]  # not a dict


def op_transformation(s: State, choose: Chooser) -> None:
    """A random rule compiled and applied with random options: never changes the
    topology, the same for any thread count."""
    c = s.c
    t = a_transformation(c, choose)
    old = snapshot(c)["topology"], c.counts
    with np.errstate(all="ignore"):
        try:
            ok, r = apply_twice(s, t, choose)
        except CallbackError:
            return  # the callback's own exception, let through as it is
    assert (snapshot(c)["topology"], c.counts) == old
    if ok:
        assert r.renamed == ()


def op_model_transformation(s: State, choose: Chooser) -> None:
    c = s.c
    kind = choose.integer(0, 3)
    if kind == 0:
        made = attempt(R.models.diffusion, a_dim(c, choose), a_dim(c, choose), choose.choice(FIELD_NAMES[:6]))
    elif kind == 1:
        made = attempt(R.models.game_of_life, choose.choice(("flag", "u", "alive")))
    elif kind == 2:
        made = attempt(R.models.token, a_dim(c, choose), a_dim(c, choose))
    else:
        made = attempt(R.models.init_vertices, choose.choice((1, 2, 3, 0, 4)))
    ok, t = made
    if not ok:
        return
    with np.errstate(all="ignore"):
        apply_twice(s, t, choose)


# -- Files ------------------------------------------------------------------------------------------------


def op_round_trip(s: State, choose: Chooser) -> None:
    """Saves and loads back exactly; sometimes carries on with the loaded complex."""
    s.saves += 1
    back = check_round_trip(s.c, os.path.join(s.directory, f"state{s.saves % 4}.h5"), s.glued)
    if back is not None and choose.integer(0, 3) == 0:
        s.replace_complex(back, s.glued)


def op_copy(s: State, choose: Chooser) -> None:
    copy = s.c.copy()
    assert same_complex(copy, s.c, s.glued)
    if choose.boolean():
        s.replace_complex(copy, s.glued)


def op_build(s: State, choose: Chooser) -> None:
    """A builder with random arguments; a small complex it built replaces the state's."""
    c = build(choose)
    if c is not None and sum(c.counts) < 400:
        s.replace_complex(c)


#: The operations the machine and the fuzzer choose among.
OPERATIONS: tuple[Callable[[State, Chooser], None], ...] = (
    op_build,
    op_add_field,
    op_remove_field,
    op_write_view,
    op_set_value,
    op_fuse_or_replace,
    op_read,
    op_policies_and_records,
    op_symbols,
    op_take_cell,
    op_sew,
    op_patch,
    op_refine,
    op_transformation,
    op_model_transformation,
    op_round_trip,
    op_copy,
)
