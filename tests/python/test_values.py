import numpy as np
import pytest
import topocoll as tc


def test_field_is_a_zero_copy_view(sheet):
    px = sheet.field(0, "px")
    assert px.dtype == np.float64 and px.shape == (126,)
    px[3] = 7.5
    assert sheet.field(0, "px")[3] == 7.5
    assert sheet.get_value(0, 3, "px") == 7.5
    assert np.shares_memory(px, sheet.field(0, "px"))


def test_dtypes_and_shapes_of_every_field_type(sheet):
    kinds = {
        "f": ("float64", np.float64, (126,)),
        "i": ("int64", np.int64, (126,)),
        "b": ("bool", np.bool_, (126,)),
        "s": ("symbol", np.int32, (126,)),
        "c": ("cell1", np.int64, (126,)),
        "v": ("vec3", np.float64, (126, 3)),
    }
    for name, (kind, dtype, shape) in kinds.items():
        view = sheet.add_field(0, name, kind)
        assert view.dtype == dtype and view.shape == shape, kind
    assert list(sheet.fields(0)) == ["px", "py", "pz", "f", "i", "b", "s", "c", "v"]
    assert sheet.fields(0)["c"] == "cell1"


def test_records_fusion_and_types(sheet):
    sheet.fuse(0, 0, {"m": 1.0, "vx": 0.0, "fixed": True, "tag": 3})  # init_0-style fusion
    r = sheet.record(0, 0)
    assert r == {"px": 0.0, "py": 0.0, "pz": 0.0, "m": 1.0, "vx": 0.0, "fixed": True, "tag": 3}
    assert "m" not in sheet.record(0, 1)  # the new fields are absent on the other vertices
    assert not sheet.present(0, "m")[1]
    sheet.declare_record("Vertex", {"px": "float64", "py": "float64", "pz": "float64", "m": "float64"})
    assert sheet.is_a(0, 0, "Vertex")
    assert not sheet.is_a(0, 1, "Vertex")
    with pytest.raises(KeyError):
        sheet.is_a(0, 0, "Edge")
    sheet.replace(0, 0, {"m": 2.0})
    assert sheet.record(0, 0) == {"m": 2.0}


def test_symbols_cell_refs_and_vectors(sheet):
    state = sheet.add_field(3, "state", "symbol", default=tc.Symbol("cell"))
    sheet.set_value(3, 0, "state", tc.Symbol("token"))
    assert sheet.symbols == ["cell", "token"]
    assert state[0] == sheet.symbol("token") and state[1] == sheet.symbol("cell")
    assert sheet.record(3, 0) == {"state": tc.Symbol("token")}
    assert np.count_nonzero(state == sheet.symbol("cell")) == 39
    sheet.fuse(1, 0, {"vi": tc.CellRef(0, 5), "dir": (1.0, 0.0, 0.0)})
    assert sheet.get_value(1, 0, "vi") == tc.CellRef(0, 5)
    assert sheet.get_value(1, 0, "dir") == (1.0, 0.0, 0.0)


def test_wrong_types_and_names_raise(sheet):
    sheet.add_field(0, "m", "float64")
    with pytest.raises(tc.FieldTypeError):
        sheet.set_value(0, 0, "m", 1)
    with pytest.raises(TypeError):
        sheet.set_value(0, 0, "m", True)
    with pytest.raises(ValueError):  # FieldTypeError is a ValueError too
        sheet.fuse(0, 0, {"m": "heavy"})
    with pytest.raises(KeyError, match="fields: px, py, pz, m"):
        sheet.field(0, "mass")
    with pytest.raises(ValueError, match="unknown field type"):
        sheet.add_field(0, "z", "complex128")
    with pytest.raises(ValueError):
        sheet.add_field(0, "m", "int64")
    with pytest.raises(ValueError, match="identifier"):
        sheet.add_field(0, "2m", "int64")
    with pytest.raises(IndexError):
        sheet.field(4, "px")
    with pytest.raises(IndexError):
        sheet.set_value(0, 126, "m", 1.0)
    with pytest.raises(IndexError):
        sheet.fuse(1, 0, {"vi": tc.CellRef(0, 500)})
    with pytest.raises(KeyError):
        sheet.remove_field(0, "nope")


def test_views_survive_topology_changes():
    s = tc.sheet(4, 1)
    px = s.field(0, "px")
    s.sew(0, 4 * 5, 0, 16)
    assert s.count(0) == 16
    assert px.shape == (20,)  # the old view stays valid, detached from the engine
    px[:] = 1.0
    assert s.field(0, "px").shape == (16,)
    assert s.field(0, "px")[0] == pytest.approx(2.0)  # (0 + 4) / 2, averaged by the merge


def test_policies(sheet):
    sheet.add_field(0, "m", "float64", default=1.0)
    sheet.set_policy(0, "m", merge="sum", split="divide")
    assert sheet.policy(0, "m") == ("sum", "divide")
    assert sheet.policy(0, "px") == ("average", "copy")
    with pytest.raises(ValueError):
        sheet.set_policy(0, "m", merge="median")
