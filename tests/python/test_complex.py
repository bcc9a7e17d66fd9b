import numpy as np
import pytest
import topocoll as tc


def sheet_counts(nx, ny):
    return (
        2 * (nx + 1) * (ny + 1),
        2 * nx * (ny + 1) + 2 * (nx + 1) * ny + (nx + 1) * (ny + 1),
        2 * nx * ny + nx * (ny + 1) + (nx + 1) * ny,
        nx * ny,
    )


def test_flagship_sheet_counts(sheet):
    assert sheet.counts == (126, 267, 182, 40)
    ends, face = sheet.face_diagonals()
    assert ends.shape == (364, 2) and ends.dtype == np.int64
    assert face.shape == (364,)
    assert sheet.count(1) + len(ends) == 631
    assert sheet.is_valid()
    assert sheet.dimension == 3 and sheet.embedding_dimension == 3


@pytest.mark.parametrize("nx,ny", [(1, 1), (3, 2), (7, 5)])
def test_sheet_counts(nx, ny):
    s = tc.sheet(nx, ny)
    assert s.counts == sheet_counts(nx, ny)
    assert s.betti() == (1, 0, 0, 0)


def test_builders_and_betti(tube):
    assert tube.counts == (120, 260, 180, 40)
    assert tube.betti() == (1, 1, 0, 0)
    assert tc.ring(10).counts == (20, 30, 10)
    assert tc.ring(10).betti() == (1, 1, 0)
    assert tc.grid(4, 3).counts == (20, 31, 12)
    assert tc.line(5).counts == (5, 4)
    assert tc.line(5).betti() == (1, 0)


def test_queries_on_a_cube():
    c = tc.sheet(1, 1)
    assert list(c.faces(3, 0)) == [0, 1, 2, 3, 4, 5]
    assert list(c.neighbors(0, 0, 1)) == [1, 2, 4]
    assert len(c.neighbors(0, 0, 2)) == 6
    assert len(c.incident(3, 0, 0)) == 8
    assert list(c.cofaces(2, 0)) == [0]
    edges = c.faces(2, 0)
    loop = c.vertices_of(2, 0)
    for i, e in enumerate(edges):
        assert set(c.faces(1, int(e))) == {loop[i], loop[(i + 1) % 4]}
    assert len(c.boundary(2)) == 6


def test_csr_views_are_zero_copy_snapshots(sheet):
    offsets, indices = sheet.csr("faces", 3)
    assert offsets.dtype == np.int64 and indices.dtype == np.int32
    assert offsets.shape == (41,) and indices.shape == (240,)
    assert not indices.flags.writeable
    off, nb = sheet.csr("neighbors", 3, 2)
    assert list(nb[off[0] : off[1]]) == list(sheet.neighbors(3, 0, 2))
    with pytest.raises(ValueError):
        sheet.csr("nope", 3)


def test_components_and_euler():
    pts = np.array([[0, 0], [1, 0], [0, 1], [5, 5], [6, 5], [5, 6]], float)
    two = tc.from_arrays(pts, np.array([[0, 1, 2], [3, 4, 5]]))
    count, label = two.components()
    assert count == 2 and list(label) == [0, 0, 0, 1, 1, 1]
    assert two.euler_characteristic() == 2


def test_sew_merges_and_renumbers():
    s = tc.sheet(6, 2)
    s.add_field(0, "m", "float64", default=1.0)
    s.set_policy(0, "m", merge="sum")
    version = s.topology_version
    s.sew_many([(j, 6 * 9 + j, 2 * j, (6 * 3 + j) * 2) for j in range(2)])
    assert s.counts == (36, 78, 54, 12)
    assert s.betti() == (1, 1, 0, 0)
    assert s.topology_version == version + 1
    m = s.field(0, "m")
    assert m.sum() == pytest.approx(42.0)  # mass is conserved by the sum policy
    assert sorted(set(m)) == [1.0, 2.0]
    assert s.is_valid()


def test_failed_sew_leaves_the_complex_unchanged():
    row = tc.grid(5, 1)
    with pytest.raises(tc.TopologyError, match="non-orientable"):
        row.sew(0, 15, 0, 11)  # a Mobius strip
    assert row.counts == (12, 16, 5) and row.is_valid()
    row.sew(0, 15, 0, 10)
    assert row.betti() == (1, 1, 0)


def test_copy_is_deep(sheet):
    c = sheet.copy()
    c.field(0, "px")[0] = 42.0
    assert sheet.field(0, "px")[0] == 0.0
    assert c.counts == sheet.counts


def test_from_arrays_icosahedron_and_hexahedra():
    g = (1 + 5**0.5) / 2
    p = np.array(
        [
            [-1, g, 0],
            [1, g, 0],
            [-1, -g, 0],
            [1, -g, 0],
            [0, -1, g],
            [0, 1, g],
            [0, -1, -g],
            [0, 1, -g],
            [g, 0, -1],
            [g, 0, 1],
            [-g, 0, -1],
            [-g, 0, 1],
        ]
    )
    t = np.array(
        [
            [0, 11, 5],
            [0, 5, 1],
            [0, 1, 7],
            [0, 7, 10],
            [0, 10, 11],
            [1, 5, 9],
            [5, 11, 4],
            [11, 10, 2],
            [10, 7, 6],
            [7, 1, 8],
            [3, 9, 4],
            [3, 4, 2],
            [3, 2, 6],
            [3, 6, 8],
            [3, 8, 9],
            [4, 9, 5],
            [2, 4, 11],
            [6, 2, 10],
            [8, 6, 7],
            [9, 8, 1],
        ]
    )
    ico = tc.from_arrays(p, t)
    assert ico.counts == (12, 30, 20) and ico.betti() == (1, 0, 1)
    cube = np.array([[0, 0, 0], [1, 0, 0], [1, 1, 0], [0, 1, 0], [0, 0, 1], [1, 0, 1], [1, 1, 1], [0, 1, 1]], float)
    hexes = tc.from_arrays(
        np.vstack([cube, cube + [1, 0, 0]]), np.array([[0, 1, 2, 3, 4, 5, 6, 7], [8, 9, 10, 11, 12, 13, 14, 15]])
    )
    assert hexes.counts == (16, 24, 12, 2)  # separate: nothing is shared by vertex ids


def test_bad_input_raises_clear_errors(sheet):
    with pytest.raises(ValueError, match="nx = 0"):
        tc.sheet(0, 2)
    with pytest.raises(ValueError):
        tc.sheet(2, -3)
    with pytest.raises(ValueError, match="GB"):
        tc.sheet(5000, 5000)
    with pytest.raises(ValueError, match="limit"):
        tc.sheet(200000, 200000)
    with pytest.raises(ValueError):
        tc.sheet(2, 2, a=float("nan"))
    with pytest.raises(IndexError, match="out of range"):
        sheet.faces(3, 40)
    with pytest.raises(IndexError):
        sheet.neighbors(5, 0, 1)
    with pytest.raises(ValueError, match="neighbourhood"):
        sheet.neighbors(3, 0, 3)
    with pytest.raises(IndexError):
        tc.from_arrays(np.zeros((3, 3)), np.array([[0, 1, 3]]))
    with pytest.raises(ValueError):
        tc.from_arrays(np.zeros((3, 3)), np.array([[0, 1]]))
    with pytest.raises(tc.TopologyError):
        tc.from_arrays(np.random.rand(5, 3), np.array([[0, 1, 2], [0, 1, 3], [0, 1, 4]]))
    with pytest.raises(TypeError):
        tc.Complex(42)


# -- Following cells across a topology change ------------------------------------------


def test_sew_returns_the_renumbering_to_follow_a_cell():
    row = tc.grid(5, 1)
    old_counts = row.counts
    tags = row.add_field(2, "tag", "int64", default=0)
    tags[:] = np.arange(row.count(2)) * 10
    px = row.field(0, "px").copy()
    renamed = row.sew(0, 15, 0, 10)
    assert len(renamed) == 4
    assert all(r.dtype == np.int64 for r in renamed)
    assert [len(r) for r in renamed[: row.dimension + 1]] == list(old_counts)
    # The two edges sewn become one; every other edge keeps an id of its own.
    assert renamed[1][0] == renamed[1][15]
    assert len(set(renamed[1].tolist())) == row.count(1)
    # A face and its value, followed by its new id.
    for old in range(old_counts[2]):
        assert row.field(2, "tag")[renamed[2][old]] == old * 10
    # A vertex not merged keeps its position at its new id.
    merged = np.bincount(renamed[0], minlength=row.count(0)) > 1
    for old in range(old_counts[0]):
        if not merged[renamed[0][old]]:
            assert row.field(0, "px")[renamed[0][old]] == px[old]


def test_sew_many_returns_one_renumbering_for_the_batch():
    s = tc.sheet(4, 1)
    renamed = s.sew_many([(0, 4 * 5, 0, 16)])
    assert len(renamed[0]) == 20 and renamed[0].max() == s.count(0) - 1
    assert renamed[0][0] == renamed[0][16]


def test_cells_meeting_only_at_a_vertex_are_refused():
    # Two triangles sharing vertex 2 only (a bowtie), two cubes sharing one corner: a
    # map would give that vertex two separate fans, which CGAL's is_valid() refuses.
    bowtie = np.array([[0, 0, 0], [1, 0, 0], [0.5, 0.5, 0], [0, 1, 0], [1, 1, 0]], float)
    with pytest.raises(tc.TopologyError, match="vertex 2 (is pinched|is where 2 separate groups)"):
        tc.from_arrays(bowtie, np.array([[0, 1, 2], [2, 3, 4]]))
    cube = np.array([[0, 0, 0], [1, 0, 0], [1, 1, 0], [0, 1, 0], [0, 0, 1], [1, 0, 1], [1, 1, 1], [0, 1, 1]], float)
    points = np.vstack([cube, cube[1:] + 1])  # the second cube's corner 0 is the first's corner 6
    second = np.array([6, 8, 9, 10, 11, 12, 13, 14])
    with pytest.raises(tc.TopologyError, match="vertex 6 (is pinched|is where 2 separate groups)"):
        tc.from_arrays(points, np.array([np.arange(8), second]))
