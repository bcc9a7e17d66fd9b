import meshio
import numpy as np
import pytest
import topocoll as tc


def test_hexahedra_with_boundary_quads_and_data(tmp_path):
    cube = np.array([[0, 0, 0], [1, 0, 0], [1, 1, 0], [0, 1, 0], [0, 0, 1], [1, 0, 1], [1, 1, 1], [0, 1, 1]], float)
    points = np.vstack([cube, cube[[1, 2, 5, 6]] + [1, 0, 0], [[9, 9, 9]]])  # one unused point
    hexes = np.array([[0, 1, 2, 3, 4, 5, 6, 7], [1, 8, 9, 2, 5, 10, 11, 6]])
    mesh = meshio.Mesh(
        points,
        [("hexahedron", hexes), ("quad", np.array([[0, 3, 2, 1]]))],
        point_data={"temperature": np.arange(13, dtype=float), "velocity": np.ones((13, 3))},
        cell_data={"material": [np.array([3, 4]), np.array([0])]},
    )
    path = tmp_path / "two.vtu"
    meshio.write(path, mesh)
    c = tc.read_mesh(path)
    assert c.counts == (12, 20, 11, 2)
    assert c.betti() == (1, 0, 0, 0)
    assert list(c.field(0, "source_point")) == list(range(12))
    assert c.field(0, "temperature")[11] == 11.0
    assert c.field(0, "velocity").shape == (12, 3)
    assert list(c.field(3, "material")) == [3, 4]


def test_triangles_and_polygons():
    points = np.array([[0, 0, 0], [1, 0, 0], [1, 1, 0], [0, 1, 0], [2, 0.5, 0]], float)
    mesh = meshio.Mesh(points, [("quad", np.array([[0, 1, 2, 3]])), ("triangle", np.array([[1, 4, 2]]))])
    c = tc.from_meshio(mesh)
    assert c.counts == (5, 6, 2)
    assert c.betti() == (1, 0, 0)


def test_unsupported_meshes():
    with pytest.raises(ValueError, match="no hexahedron"):
        tc.from_meshio(meshio.Mesh(np.zeros((2, 3)), [("line", np.array([[0, 1]]))]))


def test_an_off_header_the_file_cannot_hold_is_refused_before_meshio_reads(tmp_path):
    # meshio would allocate 2^31 faces' worth before reading one (an abort under ASan).
    path = tmp_path / "big.off"
    path.write_text("OFF\n3 2147483648 0\n0 0 0\n1 0 0\n0 1 0\n3 0 1 2\n")
    with pytest.raises(OSError, match=r"big.off: the header declares 3 vertices and 2147483648 faces"):
        tc.read_mesh(path)


def test_what_meshio_cannot_read_is_an_oserror_naming_the_file(tmp_path):
    # meshio prints the reason and calls sys.exit(1); the reason becomes the message.
    path = tmp_path / "quads.off"
    path.write_text("OFF\n4 1 0\n0 0 0\n1 0 0\n1 1 0\n0 1 0\n4 0 1 2 3\n")
    with pytest.raises(OSError, match=r"quads.off: meshio cannot read the mesh: Can only read triangular faces"):
        tc.read_mesh(path)
