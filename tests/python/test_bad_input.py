"""Regression tests of the bugs test_properties.py (Hypothesis) and bench/fuzz_api.py
(atheris) found: each call raises a documented exception naming the place, and a
call that raises changes nothing."""

import math
import os

import numpy as np
import pytest
import topocoll as tc
from topocoll import rules as R


def test_values_python_cannot_convert_raise_documented_errors():
    g = tc.grid(2, 1)
    g.add_field(0, "i", "int64")
    g.add_field(0, "v", "vec3")
    g.add_field(0, "b", "bool")
    # These arrived as RuntimeError ("Unable to cast Python instance ...").
    with pytest.raises(ValueError, match="field 'i': 1180591620717411303424 is outside the int64 range"):
        g.set_value(0, 0, "i", 2**70)
    with pytest.raises(tc.FieldTypeError, match="field 'v': element 1 of the sequence is a Python str"):
        g.set_value(0, 0, "v", [1.0, "x", 2.0])
    with pytest.raises(tc.FieldTypeError, match="element 0 of the sequence is a Python list"):
        g.fuse(0, 0, {"w": [[1.0], [2.0]]})
    g.set_value(0, 0, "b", np.bool_(True))  # a numpy bool is a bool
    assert g.get_value(0, 0, "b") is True
    g.set_value(0, 0, "i", np.int32(-3))
    assert g.get_value(0, 0, "i") == -3


def test_rule_constants_parameters_and_functions_out_of_range():
    g = tc.grid(2, 1)
    g.add_field(2, "u", "float64", default=1.0)
    c = R.var("c")
    big = R.Transformation("t", n=2, rules=[R.rule([c], [c + {"u": c.u + 2**70}])])
    with pytest.raises(ValueError, match="a constant in a rule: .* is outside the int64 range"):
        big.apply(g)
    d = R.models.diffusion(2, 1, "u")
    with pytest.raises(TypeError, match="parameter names are strings"):
        d.apply(g, parameters={1: 0.5})
    with pytest.raises(ValueError, match="outside the int64 range"):
        d.apply(g, parameters={"rate": 2**70})
    d.apply(g, parameters={"rate": np.float32(0.25)})  # numpy scalars are constants
    fn = R.Transformation("f", n=2, rules=[R.rule([c], lambda complex, cells: [{"k": 2**70} for _ in cells])])
    with pytest.raises(ValueError, match="field 'k'"):
        fn.apply(g)
    assert "k" not in g.fields(2)


def test_vertices_of_checks_the_id():
    g = tc.grid(2, 1)
    with pytest.raises(IndexError, match="2-cell id -1 is out of range"):
        g.vertices_of(2, -1)  # was [] (the CSR slice offsets[-1]:offsets[0])
    with pytest.raises(IndexError, match="2-cell id 2 is out of range"):
        g.vertices_of(2, 2)


def test_add_field_checks_its_default_and_adds_nothing_when_it_does_not_fit():
    g = tc.grid(2, 1)
    with pytest.raises(tc.FieldTypeError, match="field 'q' \\(float64\\): default 'x'"):
        g.add_field(2, "q", "float64", default="x")
    with pytest.raises(tc.FieldTypeError, match="default Symbol\\('a'\\) does not fit"):
        g.add_field(2, "n", "int64", default=tc.Symbol("a"))  # was stored as the symbol's id
    with pytest.raises(tc.FieldTypeError, match="is not an int"):
        g.add_field(2, "n", "int64", default=1.5)  # was truncated to 1
    with pytest.raises(ValueError, match="outside the int64 range"):
        g.add_field(2, "n", "int64", default=2**70)
    with pytest.raises(tc.FieldTypeError, match="is not a bool"):
        g.add_field(2, "b", "bool", default=3)
    with pytest.raises(IndexError, match="cell id out of range"):
        g.add_field(2, "c", "cell0", default=99)  # the file would not have loaded
    with pytest.raises(tc.FieldTypeError, match="refers to a 1-cell"):
        g.add_field(2, "c", "cell0", default=tc.CellRef(1, 0))
    with pytest.raises(ValueError, match="broadcast"):
        g.add_field(2, "v", "vec2", default=(1.0, 2.0, 3.0))
    assert g.fields(2) == {}
    assert list(g.add_field(2, "c", "cell0", default=tc.CellRef(0, 4))) == [4, 4]
    g.add_field(2, "kept", "float64", default=2.0)
    with pytest.raises(ValueError):
        g.add_field(2, "kept", "float64", default=[1.0] * 5)  # exists: returned, not removed
    assert list(g.field(2, "kept")) == [2.0, 2.0]


def test_counts_must_be_finite_integers():
    g = tc.grid(2, 1)
    g.add_field(2, "u", "float64")
    d = R.models.diffusion(2, 1, "u")
    for bad in (math.inf, math.nan, 1.5, -1):
        with pytest.raises(ValueError, match="iterations = .* must be a non-negative integer"):
            d.apply(g, bad)  # inf raised OverflowError
    with pytest.raises(TypeError, match="iterations = '2'"):
        d.apply(g, "2")  # was accepted
    assert d.apply(g, 2.0, parameters={"rate": 0.1}).steps == 2


def test_mesh_ids_must_be_integers():
    p = np.array([[0.0, 0.0], [1.0, 0.0], [0.0, 1.0], [1.0, 1.0]])
    with pytest.raises(TypeError, match="cells must hold integers, not float64"):
        tc.from_arrays(p, np.array([[0, 1.5, 2]]))  # was vertex 1
    with pytest.raises(TypeError, match="cells must hold integers, not bool"):
        tc.from_arrays(p, np.array([[True, False, True]]))
    assert tc.from_arrays(p[:3], np.array([[0.0, 1.0, 2.0]])).counts == (3, 3, 1)
    with pytest.raises(ValueError, match="offsets must be a 1-D array"):
        tc.from_polygons(p, np.array([[0, 3]]), np.array([0, 1, 2]))


def test_cells_meeting_only_at_a_vertex_are_refused():
    p = np.array([[0.0, 0.0], [1.0, 0.0], [0.0, 1.0], [-1.0, 0.0], [0.0, -1.0]])
    with pytest.raises(tc.TopologyError, match="vertex 0 is where 2 separate groups of 2-cells meet"):
        tc.from_arrays(p, np.array([[0, 1, 2], [0, 3, 4]]))  # was an invalid map


@pytest.mark.parametrize(
    "write, message",
    [
        (lambda c: c.add_field(0, "s", "symbol"), "field 's' of dimension 0, cell 0: symbol id 0 is not in the"),
        (lambda c: c.add_field(0, "e", "cell1").__setitem__(0, 99), "cell reference 99 is out of range"),
        (lambda c: c.add_field(0, "b", "bool").view(np.uint8).__setitem__(1, 7), "cell 1: bool byte 7"),
        (lambda c: c.field(0, "px").__setitem__(2, math.nan), "position px of vertex 2 is not finite"),
    ],
)
def test_save_refuses_what_load_would_refuse(tmp_path, write, message):
    c = tc.grid(2, 1)
    write(c)
    path = tmp_path / "c.h5"
    with pytest.raises(ValueError, match=message):
        tc.save(c, path)  # was written, then refused by load
    assert not os.path.exists(path)


def test_positions_cannot_be_removed(tmp_path):
    c = tc.grid(2, 1)
    with pytest.raises(ValueError, match="'py' is a position of the vertices"):
        c.remove_field(0, "py")  # the saved file did not load: /fields/0/py missing
    tc.save(c, tmp_path / "c.h5")
    assert tc.load(tmp_path / "c.h5").counts == c.counts


def test_fuse_and_replace_check_every_value_first():
    g = tc.grid(2, 1)
    g.fuse(0, 1, {"m": 2.0})
    with pytest.raises(IndexError, match="cell reference 7"):
        g.fuse(0, 1, {"m": 5.0, "e": tc.CellRef(1, 7)})  # added 'e' and wrote m first
    with pytest.raises(ValueError, match="width 0"):
        g.replace(0, 1, {"w": []})  # cleared the cell first
    assert "e" not in g.fields(0) and "w" not in g.fields(0)
    assert g.record(0, 1)["m"] == 2.0


def test_a_copy_edits_as_the_original():
    # A copy's cells started their edits from other darts: a collapse of the copy gave
    # other ids and positions than the same collapse of the original.
    def collapse(c):
        c.add_field(1, "collapse", "bool")[5] = True
        r = R.models.collapse().apply(c, strategy="maximal_parallel", seed=5, threads=1)
        return r, [c.faces(2, f).tolist() for f in range(c.count(2))], c.points().tolist()

    assert collapse(tc.icosahedron().copy()) == collapse(tc.icosahedron())
