import os

import h5py
import numpy as np
import pytest
import topocoll as tc


def decorate(c):
    c.add_field(0, "m", "float64", default=1.0)
    c.add_field(c.dimension, "state", "symbol", default=tc.Symbol("cell"))
    c.set_value(c.dimension, 0, "state", tc.Symbol("token"))
    c.add_field(0, "v", "vec3")[:] = np.arange(3 * c.count(0)).reshape(-1, 3)
    c.add_field(1, "active", "bool", present=False)
    c.set_value(1, 2, "active", True)
    c.declare_record("Vertex", {"px": "float64", "m": "float64"})
    c.set_policy(0, "m", merge="sum")


def test_round_trip_is_lossless(tmp_path, sheet):
    decorate(sheet)
    path = tmp_path / "sheet.h5"
    tc.save(sheet, path)
    back = tc.load(path)
    assert back.counts == sheet.counts and back.is_valid()
    for d in range(4):
        assert back.fields(d) == sheet.fields(d)
        for name in sheet.fields(d):
            assert np.array_equal(back.field(d, name), sheet.field(d, name))
            assert np.array_equal(back.present(d, name), sheet.present(d, name))
        if d >= 1:
            for a, b in zip(back.csr("faces", d), sheet.csr("faces", d)):
                assert np.array_equal(a, b)
    assert back.symbols == sheet.symbols
    assert back.record_types == sheet.record_types
    assert back.policy(0, "m") == ("sum", "copy")
    assert back.record(3, 0) == {"state": tc.Symbol("token")}


def test_layout_is_readable_with_plain_h5py(tmp_path, sheet):
    decorate(sheet)
    path = tmp_path / "sheet.h5"
    sheet.save(path)
    with h5py.File(path, "r") as f:
        # Fixed-length strings (format version 2): h5py reads them as bytes.
        assert f.attrs["format"] == b"topocoll"
        assert f.attrs["format_version"] == 2
        assert f.attrs["dimension"] == 3
        assert f["cells/0/count"][()] == 126
        for d, n in [(1, 267), (2, 182), (3, 40)]:
            offsets, faces = f[f"cells/{d}/faces_offsets"], f[f"cells/{d}/faces"]
            assert offsets.dtype == np.int64 and faces.dtype == np.int64
            assert offsets.shape == (n + 1,)
            assert faces.shape == (offsets[-1],)
        assert list(f["cells/3/faces"][:6]) == list(sheet.faces(3, 0))
        assert np.array_equal(f["fields/0/px"][:], sheet.field(0, "px"))
        assert f["fields/0/px"].shape == (126,)
        assert f["fields/0/v"].shape == (126, 3)
        assert f["fields/3/state"].attrs["type"] == b"symbol"
        assert list(f["symbols"].asstr()[:]) == ["cell", "token"]
        assert list(f["presence/1/active"][:5]) == [0, 0, 1, 0, 0]
        assert "m" not in f["presence/0"] if "presence/0" in f else True


def test_bad_files(tmp_path, sheet):
    with pytest.raises(OSError, match="no such file"):
        tc.load(tmp_path / "missing.h5")
    (tmp_path / "text.h5").write_text("hello")
    with pytest.raises(OSError, match="not an HDF5 file"):
        tc.load(tmp_path / "text.h5")
    with h5py.File(tmp_path / "foreign.h5", "w") as f:
        f["x"] = np.arange(3)
    with pytest.raises(OSError, match="format"):
        tc.load(tmp_path / "foreign.h5")
    sheet.save(tmp_path / "good.h5")
    with h5py.File(tmp_path / "good.h5", "a") as f:
        del f["cells/2/faces"]
    with pytest.raises(OSError, match="/cells/2/faces"):
        tc.load(tmp_path / "good.h5")
    sheet.save(tmp_path / "v2.h5")
    with h5py.File(tmp_path / "v2.h5", "a") as f:
        f.attrs["format_version"] = 3
    with pytest.raises(OSError, match="format_version 3"):
        tc.load(tmp_path / "v2.h5")
    data = (tmp_path / "good.h5").read_bytes()
    sheet.save(tmp_path / "full.h5")
    full = (tmp_path / "full.h5").read_bytes()
    (tmp_path / "cut.h5").write_bytes(full[: len(full) // 2])
    with pytest.raises(OSError):
        tc.load(tmp_path / "cut.h5")
    assert data


def test_saving_to_an_unwritable_place_leaves_nothing(tmp_path, sheet):
    with pytest.raises(OSError):
        tc.save(sheet, tmp_path / "no" / "dir" / "x.h5")
    (tmp_path / "taken.h5").mkdir()
    with pytest.raises(OSError):
        tc.save(sheet, tmp_path / "taken.h5")
    assert sorted(os.listdir(tmp_path)) == ["taken.h5"]


def test_time_series_with_a_topology_change(tmp_path):
    s = tc.sheet(6, 2)
    with tc.TimeSeriesWriter(tmp_path / "run.h5") as series:
        for n in range(3):
            s.field(0, "pz")[:] += 0.1
            series.write(s, time=n * 0.5)
        assert not (tmp_path / "run.h5").exists()
        s.sew_many([(j, 6 * 9 + j, 2 * j, (6 * 3 + j) * 2) for j in range(2)])
        series.write(s, time=1.5)
    assert (tmp_path / "run.h5").exists() and (tmp_path / "run.xdmf").exists()
    xdmf = (tmp_path / "run.xdmf").read_text()
    assert xdmf.count('<Grid Name="frame_') == 4
    with h5py.File(tmp_path / "run.h5", "r") as f:
        assert f.attrs["format"] == b"topocoll-series"
        assert f["topologies/0/connectivity"].shape == (12, 8)
        assert f["topologies/1/connectivity"].shape == (12, 8)
        assert f["frames/3"].attrs["topology"] == 1
        assert f["frames/3/points"].shape == (36, 3)


def test_a_failed_series_is_discarded(tmp_path):
    with pytest.raises(KeyError):
        with tc.TimeSeriesWriter(tmp_path / "bad.h5", fields=[(0, "nope")]) as series:
            series.write(tc.grid(2, 2), 0.0)
    assert os.listdir(tmp_path) == []


def test_a_version_1_file_with_variable_length_string_tables_loads(tmp_path, sheet):
    # Version 1 wrote every string variable-length: the tables too, stored as heap
    # references (16 bytes each), which the size checks must not take for a wrong shape.
    decorate(sheet)
    path = tmp_path / "v1.h5"
    tc.save(sheet, path)
    with h5py.File(path, "a") as f:
        tables = ["symbols"] + [f"records/{name}/{part}" for name in f["records"] for part in ("fields", "types")]
        for table in tables:
            text = [x.decode() for x in f[table][()]]
            del f[table]
            f.create_dataset(table, data=np.array(text, dtype=object), dtype=h5py.string_dtype())
        f.attrs["format"] = "topocoll"  # a str: h5py writes it variable-length
        f.attrs["format_version"] = 1
    back = tc.load(path)
    assert back.symbols == sheet.symbols and back.record_types == sheet.record_types
    assert back.is_valid()


def test_cells_that_a_map_cannot_hold_in_one_piece_are_refused_naming_the_cells(tmp_path):
    # Cubes 0 and 2 of a row of three listed as one 3-cell: every edge of it bounds two
    # of its faces, but its faces form two separate shells (two orbits of one cell).
    path = tmp_path / "shells.h5"
    tc.save(tc.sheet(3, 1), path)
    with h5py.File(path, "a") as f:
        offsets, faces = f["cells/3/faces_offsets"][:], f["cells/3/faces"][:]
        rows = [faces[offsets[i] : offsets[i + 1]] for i in range(3)]
        merged = [np.concatenate([rows[0], rows[2]]), rows[1]]
        del f["cells/3/faces_offsets"], f["cells/3/faces"]
        f["cells/3/faces_offsets"] = np.array([0, len(merged[0]), len(merged[0]) + len(merged[1])], dtype=np.int64)
        f["cells/3/faces"] = np.concatenate(merged).astype(np.int64)
    with pytest.raises(OSError, match=r"shells.h5': /cells: .*3-cell 0 is not one piece"):
        tc.load(path)
