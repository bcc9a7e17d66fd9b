"""The mutations of bench/fuzz_files.py: each takes a seed file, a seeded RNG and an
output path, and writes one malformed (or merely unusual) file there.

Byte mutations work on the bytes; structural ones edit a copy with h5py (a dataset
of the wrong dtype or shape, incidence that is not a complex, absurd counts, ...) and
so reach the checks behind libhdf5's own; text mutations edit .obj/.off meshes.
Structural edits keep the rest of the file consistent (fields resized with the cells)
so that the check they aim at is the first one the file fails, where possible.
"""

from __future__ import annotations

import random
import shutil
from collections.abc import Callable
from pathlib import Path
from typing import Any

import h5py
import numpy as np

ABSURD_COUNTS = [2**63 - 1, 2**62, 2**32, 2**31, 2**31 - 1, 2**31 - 2, -1, -(2**63)]
BAD_FLOATS = [np.nan, np.inf, -np.inf]


# -- bytes ---------------------------------------------------------------------


def _truncate(rng: random.Random, data: bytes) -> bytes:
    # One cut per size class: nothing, the signature, the superblock, a few blocks, near the end.
    size_class = rng.choice(["empty", "tiny", "superblock", "blocks", "half", "tail"])
    n = len(data)
    cut = {
        "empty": 0,
        "tiny": rng.randint(1, 8),
        "superblock": rng.randint(9, 96),
        "blocks": rng.randint(97, max(97, min(n - 1, 4096))),
        "half": rng.randint(n // 4, 3 * n // 4),
        "tail": n - rng.randint(1, 64),
    }[size_class]
    return data[: max(0, min(cut, n - 1))]


def _flip_bits(rng: random.Random, data: bytes) -> bytes:
    out = bytearray(data)
    for _ in range(rng.choice([1, 1, 2, 4, 16, 64])):
        out[rng.randrange(len(out))] ^= 1 << rng.randrange(8)
    return bytes(out)


def _overwrite(rng: random.Random, data: bytes) -> bytes:
    out = bytearray(data)
    at = rng.randrange(len(out))
    length = min(len(out) - at, rng.choice([1, 2, 4, 8, 64, 512]))
    fill = rng.choice(["zero", "ones", "random"])
    for i in range(at, at + length):
        out[i] = 0 if fill == "zero" else 0xFF if fill == "ones" else rng.randrange(256)
    return bytes(out)


def _splice(rng: random.Random, data: bytes) -> bytes:
    # A block of the file copied over another place (metadata moved, not destroyed).
    n = len(data)
    length = rng.choice([8, 32, 256, 1024])
    src, dst = rng.randrange(max(1, n - length)), rng.randrange(max(1, n - length))
    out = bytearray(data)
    out[dst : dst + length] = data[src : src + length]
    return bytes(out[:n])


BYTE_MUTATIONS: dict[str, Callable[[random.Random, bytes], bytes]] = {
    "truncate": _truncate,
    "bitflip": _flip_bits,
    "overwrite": _overwrite,
    "splice": _splice,
}


# -- h5py helpers ----------------------------------------------------------------


def _datasets(f: h5py.File) -> list[str]:
    names: list[str] = []
    f.visititems(lambda name, obj: names.append("/" + name) if isinstance(obj, h5py.Dataset) else None)
    return sorted(names)


def _groups(f: h5py.File) -> list[str]:
    names = ["/"]
    f.visititems(lambda name, obj: names.append("/" + name) if isinstance(obj, h5py.Group) else None)
    return sorted(names)


def _rewrite(f: h5py.File, path: str, data: Any, **kwargs: Any) -> None:
    """Replaces a dataset by `data`, keeping its attributes."""
    attrs = {k: f[path].attrs[k] for k in f[path].attrs}
    del f[path]
    f.create_dataset(path, data=data, **kwargs)
    for k, v in attrs.items():
        f[path].attrs[k] = v


def _dim(f: h5py.File) -> int:
    return int(f.attrs["dimension"])


def _count(f: h5py.File, d: int) -> int:
    if d == 0:
        return int(f["cells/0/count"][()])
    return int(f[f"cells/{d}/faces_offsets"].shape[0]) - 1


def _rows(f: h5py.File, d: int) -> list[list[int]]:
    offsets, faces = f[f"cells/{d}/faces_offsets"][:], f[f"cells/{d}/faces"][:]
    return [list(faces[offsets[i] : offsets[i + 1]]) for i in range(len(offsets) - 1)]


def _write_rows(f: h5py.File, d: int, rows: list[list[int]]) -> None:
    offsets = np.concatenate([[0], np.cumsum([len(r) for r in rows])]).astype(np.int64)
    faces = np.array([x for r in rows for x in r], dtype=np.int64)
    _rewrite(f, f"cells/{d}/faces_offsets", offsets)
    _rewrite(f, f"cells/{d}/faces", faces)


def _resize_values(f: h5py.File, d: int, rows: list[int]) -> None:
    """The fields and masks of dimension d, taken at `rows` (a new row count, or a reordering)."""
    for group in (f"fields/{d}", f"presence/{d}"):
        if group not in f:
            continue
        for name in list(f[group]):
            if isinstance(f[group][name], h5py.Dataset) and f[group][name].ndim >= 1:
                _rewrite(f, f"{group}/{name}", f[group][name][:][rows] if rows else f[group][name][:0])


def _set_rows(f: h5py.File, d: int, rows: list[list[int]], taken_from: list[int]) -> None:
    """New d-cells (row k a copy of cell taken_from[k]'s values), the fields following."""
    _write_rows(f, d, rows)
    _resize_values(f, d, taken_from)


def _fixed(text: str | bytes) -> np.bytes_:
    return np.bytes_(text.encode() if isinstance(text, str) else text)


# -- structural mutations (each edits an open h5py file; returns a short detail) --


def _wrong_dtype(rng: random.Random, f: h5py.File) -> str:
    path = rng.choice(_datasets(f))
    data = f[path][()]
    dtype = rng.choice(["f4", "f8", "i1", "i4", "u4", "u8", "i8", "u1", "c16", "S8", "bool", "compound", "vlen"])
    if dtype == "S8":
        _rewrite(f, path, np.asarray(data).astype("S8"))
    elif dtype == "compound":
        arr = np.asarray(data)
        rec = np.zeros(arr.shape, dtype=[("a", "i8"), ("b", "f8")])
        _rewrite(f, path, rec)
    elif dtype == "vlen":
        arr = np.asarray(data).reshape(-1)
        _rewrite(f, path, np.array([str(x) for x in arr], dtype=object), dtype=h5py.string_dtype())
    else:
        try:
            _rewrite(f, path, np.asarray(data).astype(dtype))
        except (TypeError, ValueError):
            _rewrite(f, path, np.zeros(np.shape(data), dtype=dtype))
    return f"{path} as {dtype}"


def _wrong_shape(rng: random.Random, f: h5py.File) -> str:
    path = rng.choice(_datasets(f))
    data = np.asarray(f[path][()])
    flat = data.reshape(-1)
    shape = rng.choice(["scalar", "empty", "one_more", "one_less", "2d", "transposed", "3d", "huge_empty"])
    if shape == "scalar":
        new = flat[0] if flat.size else np.int64(0)
    elif shape == "empty":
        new = flat[:0]
    elif shape == "one_more":
        new = np.concatenate([data, data[-1:]]) if data.ndim and data.shape[0] else np.zeros(1, data.dtype)
    elif shape == "one_less":
        new = data[:-1] if data.ndim else flat[:0]
    elif shape == "2d":
        new = flat.reshape(-1, 1)
    elif shape == "transposed":
        new = data.T.copy() if data.ndim == 2 else flat.reshape(1, -1)
    elif shape == "3d":
        new = flat.reshape(1, 1, -1)
    else:
        # A dataset declaring 2^40 elements with no data written (read as fill values).
        attrs = {k: f[path].attrs[k] for k in f[path].attrs}
        del f[path]
        f.create_dataset(path, shape=(2**40,), dtype=data.dtype if data.dtype.kind != "O" else "i8", chunks=(1024,))
        for k, v in attrs.items():
            f[path].attrs[k] = v
        return f"{path} as 2^40 unwritten elements"
    _rewrite(f, path, new)
    return f"{path} {shape}"


def _delete_dataset(rng: random.Random, f: h5py.File) -> str:
    path = rng.choice(_datasets(f) + [g for g in _groups(f) if g != "/"])
    del f[path]
    return path


def _extra_dataset(rng: random.Random, f: h5py.File) -> str:
    D = _dim(f)
    choice = rng.choice(["field_no_type", "field_typed", "cells_beyond", "presence_orphan", "group_as_field", "root"])
    if choice == "field_no_type":
        path = f"fields/{rng.randint(0, D)}/extra"
        f[path] = np.zeros(_count(f, int(path.split("/")[1])))
    elif choice == "field_typed":
        d = rng.randint(0, D)
        path = f"fields/{d}/extra"
        f[path] = np.arange(_count(f, d), dtype=np.int64)
        f[path].attrs["type"] = _fixed("int64")
    elif choice == "cells_beyond":
        path = f"cells/{D + 1}/faces_offsets"
        f[path] = np.array([0, 1], dtype=np.int64)
        f[f"cells/{D + 1}/faces"] = np.array([0], dtype=np.int64)
    elif choice == "presence_orphan":
        path = f"presence/0/{rng.choice(['nothing', 'px'])}"
        if path in f:
            del f[path]
        f[path] = np.ones(_count(f, 0), dtype=np.uint8)
    elif choice == "group_as_field":
        path = f"fields/{rng.randint(0, D)}/a_group"
        f.create_group(path).attrs["type"] = _fixed("float64")
    else:
        path = "unrelated"
        f[path] = np.arange(10)
    return path


def _attributes(f: h5py.File) -> list[tuple[str, str]]:
    out = [("/", k) for k in f.attrs]
    for path in _datasets(f):
        out += [(path, k) for k in f[path].attrs]
    return out


def _attribute(rng: random.Random, f: h5py.File) -> str:
    obj, name = rng.choice(_attributes(f))
    how = rng.choice(["delete", "float", "array", "vlen", "empty", "int_for_string", "string_for_int", "huge_string"])
    attrs = f[obj].attrs
    old = attrs[name]
    del attrs[name]
    if how == "float":
        attrs[name] = np.float64(2.5)
    elif how == "array":
        attrs[name] = np.array([old] * rng.choice([2, 3, 1000]))
    elif how == "vlen":
        attrs[name] = old.decode() if isinstance(old, bytes) else str(old)
    elif how == "empty":
        attrs[name] = h5py.Empty("i8" if not isinstance(old, bytes) else "S1")
    elif how == "int_for_string":
        attrs[name] = np.int64(7)
    elif how == "string_for_int":
        attrs[name] = _fixed(str(old))
    elif how == "huge_string":
        attrs[name] = np.bytes_(b"x" * 70000)
    return f"{obj}@{name} {how}"


def _extra_attribute(rng: random.Random, f: h5py.File) -> str:
    obj = rng.choice(_datasets(f) + _groups(f))
    f[obj].attrs[rng.choice(["note", "units", "format", "type"])] = rng.choice(
        [_fixed("hello"), np.int64(3), np.arange(4)]
    )
    return obj


def _header(rng: random.Random, f: h5py.File) -> str:
    name = rng.choice(["format_version", "format", "dimension", "embedding_dimension"])
    if name == "format_version":
        value: Any = np.int64(rng.choice([99, 3, 0, -1, 1, 2**62, -(2**63)]))
    elif name == "format":
        value = _fixed(rng.choice(["topocoll-series", "", "TOPOCOLL", "topocoll\x00x", "topocollX"]))
    else:
        value = np.int64(rng.choice([0, 1, 2, 3, 4, -1, 2**40]))
    f.attrs[name] = value
    return f"{name}={value!r}"


def _absurd_count(rng: random.Random, f: h5py.File) -> str:
    value = rng.choice(ABSURD_COUNTS + [_count(f, 0) + 1, _count(f, 0) - 1, 0])
    _rewrite(f, "cells/0/count", np.int64(value))
    if rng.random() < 0.3:
        # Without positions nothing but the count says how many vertices there are.
        f.attrs["embedding_dimension"] = np.int64(0)
        return f"count={value}, embedding_dimension=0"
    return f"count={value}"


def _absurd_offsets(rng: random.Random, f: h5py.File) -> str:
    d = rng.randint(1, _dim(f))
    offsets = f[f"cells/{d}/faces_offsets"][:]
    i = rng.randrange(len(offsets))
    offsets[i] = rng.choice(ABSURD_COUNTS + [offsets[i] + 1, offsets[i] - 1])
    _rewrite(f, f"cells/{d}/faces_offsets", offsets)
    return f"cells/{d}/faces_offsets[{i}]={offsets[i]}"


def _nonfinite_position(rng: random.Random, f: h5py.File) -> str:
    names = [p for p in ("px", "py", "pz") if f"fields/0/{p}" in f]
    if not names:
        return "no positions"
    path = f"fields/0/{rng.choice(names)}"
    data = f[path][:]
    data[rng.randrange(len(data))] = rng.choice(BAD_FLOATS)
    _rewrite(f, path, data)
    return path


def _incidence_entry(rng: random.Random, f: h5py.File) -> str:
    """One id of a cell's faces changed: out of range, another cell's, a repeat."""
    d = rng.randint(1, _dim(f))
    rows = _rows(f, d)
    r = rng.randrange(len(rows))
    if not rows[r]:
        return "empty row"
    i = rng.randrange(len(rows[r]))
    below = _count(f, d - 1)
    how = rng.choice(["missing", "negative", "huge", "other", "repeat"])
    rows[r][i] = {
        "missing": below,
        "negative": -1,
        "huge": 2**62,
        "other": rng.randrange(max(1, below)),
        "repeat": rows[r][(i + 1) % len(rows[r])],
    }[how]
    _write_rows(f, d, rows)
    return f"{d}-cell {r} {how}"


def _incidence_row(rng: random.Random, f: h5py.File) -> str:
    """A cell's list reversed, rotated (both load), shortened, lengthened or emptied."""
    d = rng.randint(1, _dim(f))
    rows = _rows(f, d)
    r = rng.randrange(len(rows))
    how = rng.choice(["reverse", "rotate", "drop", "append", "empty", "shuffle"])
    row = rows[r]
    if how == "reverse":
        row.reverse()
    elif how == "rotate":
        rows[r] = row[1:] + row[:1]
    elif how == "drop":
        row.pop(rng.randrange(len(row)))
    elif how == "append":
        row.append(rng.randrange(max(1, _count(f, d - 1))))
    elif how == "empty":
        rows[r] = []
    else:
        rng.shuffle(row)
    _write_rows(f, d, rows)
    return f"{d}-cell {r} {how}"


def _duplicate_cell(rng: random.Random, f: h5py.File) -> str:
    """A d-cell listed again (once or twice: a third 2-cell on edges, a third 3-cell on a face)."""
    d = rng.randint(1, _dim(f))
    rows = _rows(f, d)
    r = rng.randrange(len(rows))
    copies = rng.choice([1, 2])
    _set_rows(f, d, rows + [list(rows[r])] * copies, list(range(len(rows))) + [r] * copies)
    return f"{d}-cell {r} x{copies + 1}"


def _drop_cell(rng: random.Random, f: h5py.File) -> str:
    """A top cell removed (its faces may then be on no top cell)."""
    d = _dim(f)
    rows = _rows(f, d)
    r = rng.randrange(len(rows))
    keep = [i for i in range(len(rows)) if i != r]
    _set_rows(f, d, [rows[i] for i in keep], keep)
    return f"{d}-cell {r} dropped"


def _nonmanifold(rng: random.Random, f: h5py.File) -> str:
    """A new top cell on existing faces: 2D, a triangle fan closing on an edge three times;
    3D, a 3-cell reusing a 2-cell of two others."""
    d = _dim(f)
    if d < 2:
        return _duplicate_cell(rng, f)
    rows = _rows(f, d)
    r = rng.randrange(len(rows))
    _set_rows(f, d, rows + [list(rows[r]), list(rows[r])], list(range(len(rows))) + [r, r])
    return f"{d}-cell {r} thrice"


def _mobius(rng: random.Random, f: h5py.File) -> str:
    """The 2-cells replaced by a Möbius strip of n squares (not orientable)."""
    if _dim(f) != 2:
        return "not 2D"
    n = rng.choice([3, 4, 5])

    # Vertices (i, j) for i in 0..n-1, j in 0..1; square i joins column i to column i+1,
    # and the last one joins column n-1 to column 0 upside down.
    def v(i: int, j: int) -> int:
        return 2 * (i % n) + (j if i < n else 1 - j)

    edges: dict[tuple[int, int], int] = {}
    edge_rows: list[list[int]] = []

    def edge(a: int, b: int) -> int:
        key = (min(a, b), max(a, b))
        if key not in edges:
            edges[key] = len(edge_rows)
            edge_rows.append([key[0], key[1]])
        return edges[key]

    faces = []
    for i in range(n):
        corners = [v(i, 0), v(i + 1, 0), v(i + 1, 1), v(i, 1)]
        faces.append([edge(corners[k], corners[(k + 1) % 4]) for k in range(4)])
    _rewrite(f, "cells/0/count", np.int64(2 * n))
    _write_rows(f, 1, edge_rows)
    _write_rows(f, 2, faces)
    for d, count in ((0, 2 * n), (1, len(edge_rows)), (2, n)):
        _resize_values(f, d, [k % max(1, _count_before(f, d)) for k in range(count)])
    return f"mobius {n}"


def _count_before(f: h5py.File, d: int) -> int:
    for group in (f"fields/{d}",):
        for name in f.get(group, {}):
            obj = f[group][name]
            if isinstance(obj, h5py.Dataset) and obj.ndim >= 1:
                return int(obj.shape[0])
    return 1


def _open_loop(rng: random.Random, f: h5py.File) -> str:
    """A 2-cell whose edges do not form a cycle (one edge swapped for an unrelated one)."""
    rows = _rows(f, 2)
    r = rng.randrange(len(rows))
    rows[r][rng.randrange(len(rows[r]))] = rng.randrange(_count(f, 1))
    _write_rows(f, 2, rows)
    return f"2-cell {r}"


def _fields(f: h5py.File) -> list[str]:
    return [p for p in _datasets(f) if p.startswith("/fields/")]


def _field_type(rng: random.Random, f: h5py.File) -> str:
    path = rng.choice(_fields(f))
    name = rng.choice(
        [
            "float64",
            "int64",
            "bool",
            "symbol",
            "cell0",
            "cell3",
            "cell4",
            "vec2",
            "vec3",
            "vec16",
            "vec17",
            "vec1",
            "vec0",
            "float32",
            "",
            "Float64",
            "cell-1",
            "record",
        ]
    )
    f[path].attrs["type"] = _fixed(name)
    return f"{path} type={name}"


def _field_values(rng: random.Random, f: h5py.File) -> str:
    """Values a type does not allow (bool 2, a symbol or a cell id out of range), or NaN (allowed)."""
    path = rng.choice(_fields(f))
    data = f[path][()]
    if not np.ndim(data) or not np.size(data):
        return f"{path} empty"
    kind = f[path].attrs.get("type", b"").decode(errors="replace")
    flat = data.reshape(-1).copy()
    i = rng.randrange(flat.size)
    if data.dtype.kind == "f":
        flat[i] = rng.choice(BAD_FLOATS + [1e308])
    elif kind == "bool":
        flat[i] = rng.choice([2, 255])
    else:
        info = np.iinfo(data.dtype)
        flat[i] = rng.choice([info.max, info.min, -2, 10**6 % (info.max + 1)])
    _rewrite(f, path, flat.reshape(data.shape))
    return f"{path} ({kind})"


def _presence(rng: random.Random, f: h5py.File) -> str:
    fields = _fields(f)
    path = rng.choice(fields)
    d, name = path.split("/")[2], path.split("/")[3]
    mask_path = f"presence/{d}/{name}"
    n = f[path].shape[0] if f[path].ndim else 1
    how = rng.choice(["short", "twos", "float", "zeros", "2d"])
    mask: Any = {
        "short": np.ones(max(0, n - 1), dtype=np.uint8),
        "twos": np.full(n, 2, dtype=np.uint8),
        "float": np.ones(n, dtype=np.float64),
        "zeros": np.zeros(n, dtype=np.uint8),
        "2d": np.ones((n, 2), dtype=np.uint8),
    }[how]
    if mask_path in f:
        del f[mask_path]
    f[mask_path] = mask
    return f"{mask_path} {how}"


def _policy(rng: random.Random, f: h5py.File) -> str:
    path = rng.choice(_fields(f))
    which = rng.choice(["merge", "split"])
    f[path].attrs[which] = _fixed(rng.choice(["average", "copy", "median", "", "sum\x00x", "ABSENT"]))
    return f"{path}@{which}"


def _strings(rng: random.Random, f: h5py.File) -> str:
    """Symbols and record tables: duplicates, bad UTF-8, variable-length, mismatched."""
    tables = [p for p in _datasets(f) if p == "/symbols" or p.startswith("/records/")]
    path = rng.choice(tables or ["/symbols"])
    how = rng.choice(["duplicate", "bad_utf8", "vlen", "empty_string", "longer", "unknown_type", "nul_inside"])
    old = [bytes(x) for x in f[path][()]] if path in f else []
    if how == "duplicate" and old:
        new = old + [old[0]]
    elif how == "bad_utf8":
        new = old + [b"\xff\xfe\x80"]
    elif how == "vlen":
        _rewrite(f, path, np.array([x.decode(errors="replace") for x in old], dtype=object), dtype=h5py.string_dtype())
        return f"{path} vlen"
    elif how == "empty_string":
        new = old + [b""]
    elif how == "longer":
        new = old + [b"extra"]
    elif how == "unknown_type":
        new = [b"quaternion"] * len(old) if old else [b"quaternion"]
    else:
        new = old + [b"a\x00b"]
    width = max([len(x) for x in new] + [1])
    data = np.array(new, dtype=f"S{width}")
    if path in f:
        _rewrite(f, path, data)
    else:
        f[path] = data
    return f"{path} {how}"


def _links(rng: random.Random, f: h5py.File) -> str:
    """A dataset replaced by a soft link (to another dataset, or dangling), an external
    link, or a hard link to a group (a cycle in the tree)."""
    path = rng.choice(_datasets(f))
    how = rng.choice(["soft_other", "soft_dangling", "external", "hard_cycle"])
    del f[path]
    if how == "soft_other":
        f[path] = h5py.SoftLink(rng.choice(_datasets(f)))
    elif how == "soft_dangling":
        f[path] = h5py.SoftLink("/nowhere/at/all")
    elif how == "external":
        f[path] = h5py.ExternalLink("/etc/hostname", "/x")
    else:
        f[path] = f["/"]
    return f"{path} {how}"


def _layout(rng: random.Random, f: h5py.File) -> str:
    """The same values stored chunked and compressed, or compact: the file must still load."""
    path = rng.choice(_datasets(f))
    data = f[path][()]
    if not np.ndim(data) or not np.size(data) or data.dtype.kind in "OS":
        return f"{path} unchanged"
    how = rng.choice(["gzip", "chunked", "shuffle"])
    kwargs: dict[str, Any] = {"chunks": True}
    if how == "gzip":
        kwargs["compression"] = "gzip"
    elif how == "shuffle":
        kwargs.update(compression="gzip", shuffle=True, fletcher32=True)
    _rewrite(f, path, data, **kwargs)
    return f"{path} {how}"


STRUCTURAL_MUTATIONS: dict[str, Callable[[random.Random, h5py.File], str]] = {
    "dtype": _wrong_dtype,
    "shape": _wrong_shape,
    "delete": _delete_dataset,
    "extra_dataset": _extra_dataset,
    "attribute": _attribute,
    "extra_attribute": _extra_attribute,
    "header": _header,
    "absurd_count": _absurd_count,
    "absurd_offsets": _absurd_offsets,
    "nonfinite_position": _nonfinite_position,
    "incidence_entry": _incidence_entry,
    "incidence_row": _incidence_row,
    "duplicate_cell": _duplicate_cell,
    "drop_cell": _drop_cell,
    "nonmanifold": _nonmanifold,
    "mobius": _mobius,
    "open_loop": _open_loop,
    "field_type": _field_type,
    "field_values": _field_values,
    "presence": _presence,
    "policy": _policy,
    "strings": _strings,
    "links": _links,
    "layout": _layout,
}

# The dimensions (lowest, highest) of the seeds a mutation applies to.
NEEDS_DIMENSION = {"open_loop": (2, 3), "mobius": (2, 2), "nonmanifold": (2, 3)}


def mutate_state(kind: str, rng: random.Random, seed: Path, out: Path) -> str:
    """Writes a mutated copy of the state file `seed` to `out`; returns what was done."""
    if kind in BYTE_MUTATIONS:
        out.write_bytes(BYTE_MUTATIONS[kind](rng, seed.read_bytes()))
        return kind
    shutil.copyfile(seed, out)
    if kind == "structural+bitflip":
        inner = rng.choice(sorted(STRUCTURAL_MUTATIONS))
        detail = _edit(inner, rng, out)
        out.write_bytes(_flip_bits(rng, out.read_bytes()))
        return f"{inner}: {detail} + bitflip"
    return _edit(kind, rng, out)


def _edit(kind: str, rng: random.Random, path: Path) -> str:
    with h5py.File(path, "a") as f:
        return STRUCTURAL_MUTATIONS[kind](rng, f)


# -- text meshes -------------------------------------------------------------------


def _lines(text: str) -> list[str]:
    return text.splitlines()


def _numbers_at(lines: list[str]) -> list[tuple[int, int]]:
    return [(i, k) for i, line in enumerate(lines) for k, w in enumerate(line.split()) if k > 0 or line[:1].isdigit()]


def _text_number(rng: random.Random, text: str) -> str:
    lines = _lines(text)
    spots = _numbers_at(lines)
    i, k = rng.choice(spots)
    words = lines[i].split()
    words[k] = rng.choice(
        [
            "nan",
            "inf",
            "-inf",
            "1e999",
            "0",
            "-1",
            "-0",
            "99999999",
            "9223372036854775808",
            "-9223372036854775809",
            "1.5",
            "x",
            "",
            "0x10",
            "+3",
            "1/2/3",
            "//",
            "1e-320",
        ]
    )
    lines[i] = " ".join(words)
    return "\n".join(lines) + "\n"


def _text_lines(rng: random.Random, text: str) -> str:
    lines = _lines(text)
    how = rng.choice(["delete", "duplicate", "swap", "truncate_line", "blank_all"])
    i, j = rng.randrange(len(lines)), rng.randrange(len(lines))
    if how == "delete":
        del lines[i]
    elif how == "duplicate":
        lines.insert(j, lines[i])
    elif how == "swap":
        lines[i], lines[j] = lines[j], lines[i]
    elif how == "truncate_line":
        lines[i] = lines[i][: rng.randrange(len(lines[i]) + 1)]
    else:
        lines = [""] * len(lines)
    return "\n".join(lines) + "\n"


def _text_faces(rng: random.Random, text: str, obj: bool) -> str:
    """Faces that name a missing vertex, repeat one, have one or two corners, are huge,
    or put a third face on an edge (non-manifold)."""
    lines = _lines(text)
    faces = [i for i, line in enumerate(lines) if (line.startswith("f ") if obj else _is_off_face(lines, i))]
    if not faces:
        return text
    i = rng.choice(faces)
    corners = lines[i].split()[1:]
    if not obj:
        corners = corners[: int(lines[i].split()[0])]
    how = rng.choice(["missing", "repeat", "two", "huge", "third_on_edge", "reverse"])
    if how == "missing":
        corners[0] = "100000"
    elif how == "repeat":
        corners[1] = corners[0]
    elif how == "two":
        corners = corners[:2]
    elif how == "huge":
        corners = corners * 20000
    elif how == "reverse":
        corners.reverse()
    new = ("f " if obj else f"{len(corners)} ") + " ".join(corners)
    if how == "third_on_edge":
        lines.insert(i + 1, new)
        lines.insert(i + 1, new)
        if not obj:
            lines = _bump_off_faces(lines, 2)
    else:
        lines[i] = new
    return "\n".join(lines) + "\n"


def _is_off_face(lines: list[str], i: int) -> bool:
    header = [k for k, line in enumerate(lines) if line.strip() and not line.startswith("#")]
    if len(header) < 2 or i <= header[1]:
        return False
    counts = lines[header[1]].split() if lines[header[0]].strip() == "OFF" else lines[header[0]].split()[1:]
    nv = int(counts[0]) if counts and counts[0].isdigit() else 0
    return i > header[1] + nv


def _bump_off_faces(lines: list[str], extra: int) -> list[str]:
    for k, line in enumerate(lines):
        words = line.split()
        if k > 0 and len(words) >= 2 and all(w.isdigit() for w in words[:3]):
            words[1] = str(int(words[1]) + extra)
            lines[k] = " ".join(words)
            break
    return lines


def _text_counts(rng: random.Random, text: str) -> str:
    """OFF counts changed (absurd, too few, too many); for OBJ, a run of extra vertices."""
    lines = _lines(text)
    if not lines or not lines[0].startswith("OFF"):
        return text + "v 1e308 1e308 1e308\n" * rng.choice([1, 1000])
    counts = lines[1].split()
    k = rng.randrange(2)
    counts[k] = str(rng.choice([10**8, 10**8 + 1, 2**31, 2**63 - 1, -1, int(counts[k]) + 1, int(counts[k]) - 1, 0]))
    lines[1] = " ".join(counts)
    return "\n".join(lines) + "\n"


def _text_bytes(rng: random.Random, text: str) -> bytes:
    data = text.encode()
    how = rng.choice(["bitflip", "truncate", "garbage", "nul", "crlf", "latin1"])
    if how == "bitflip":
        return _flip_bits(rng, data)
    if how == "truncate":
        return data[: rng.randrange(len(data))]
    if how == "garbage":
        return bytes(rng.randrange(256) for _ in range(rng.choice([0, 16, 4096])))
    if how == "nul":
        at = rng.randrange(len(data))
        return data[:at] + b"\x00" + data[at:]
    if how == "crlf":
        return data.replace(b"\n", b"\r\n")
    return data.replace(b"v ", "v\u00e9 ".encode("latin-1"), 1)


def _big_polygon(rng: random.Random, text: str, obj: bool) -> str:
    """One polygon of many distinct corners (a check that is quadratic in them hangs)."""
    n = rng.choice([3000, 100_000])
    points = [f"{float(np.cos(2 * np.pi * k / n))!r} {float(np.sin(2 * np.pi * k / n))!r} 0" for k in range(n)]
    if obj:
        return "\n".join(["v " + p for p in points] + ["f " + " ".join(str(k + 1) for k in range(n))]) + "\n"
    return "\n".join(["OFF", f"{n} 1 {n}", *points, f"{n} " + " ".join(str(k) for k in range(n))]) + "\n"


TEXT_MUTATIONS: dict[str, Callable[[random.Random, str, bool], str | bytes]] = {
    "text_number": lambda rng, text, obj: _text_number(rng, text),
    "text_lines": lambda rng, text, obj: _text_lines(rng, text),
    "text_faces": _text_faces,
    "text_counts": lambda rng, text, obj: _text_counts(rng, text),
    "text_bytes": lambda rng, text, obj: _text_bytes(rng, text),
    "big_polygon": _big_polygon,
}


def mutate_text(kind: str, rng: random.Random, seed: Path, out: Path) -> str:
    result = TEXT_MUTATIONS[kind](rng, seed.read_text(), seed.suffix == ".obj")
    if isinstance(result, str):
        out.write_text(result)
    else:
        out.write_bytes(result)
    return kind
