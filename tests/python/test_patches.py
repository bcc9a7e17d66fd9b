"""Patch transformations from Python: the surgery, subdivision, user patches, errors."""

import numpy as np
import pytest
import topocoll as tc
from topocoll import rules as R

EPS = 1e-3


def curled_sheet(nx, ny, a=1.0):
    """sheet(nx, ny) wrapped on a cylinder: vertex (i, j, k) (id (i (ny+1) + j) 2 + k)
    at theta = 2 pi i / nx, radius R - k a, so that the x = nx end face lies on the
    x = 0 one (up to rounding) while the sheet is still open."""
    s = tc.sheet(nx, ny, a)
    i, j, k = np.meshgrid(np.arange(nx + 1), np.arange(ny + 1), np.arange(2), indexing="ij")
    ids = ((i * (ny + 1) + j) * 2 + k).ravel()
    radius = nx * a / (2 * np.pi)
    r = (radius - k * a).ravel()
    theta = (2 * np.pi * i / nx).ravel()
    s.field(0, "px")[ids] = r * np.sin(theta)
    s.field(0, "py")[ids] = (j * a).ravel()
    s.field(0, "pz")[ids] = radius - r * np.cos(theta)
    return s


def sorted_points(c):
    p = np.round(c.points(), 9) + 0.0  # -0.0 -> 0.0
    return p[np.lexsort(p.T[::-1])]


def sorted_points_2d(p):
    p = np.round(p, 9) + 0.0
    return p[np.lexsort(p.T[::-1])]


# -- The surgery --------------------------------------------------------------------


def test_surgery_closes_the_curled_sheet_into_a_tube():
    s = curled_sheet(20, 2)
    assert s.counts == (126, 267, 182, 40) and s.betti() == (1, 0, 0, 0)
    surgery = R.models.surgery(3, EPS, corners=4)
    compiled = surgery.compile(s)
    text = compiled.explain(s)
    assert "near(f1, f2" in text and "a grid of buckets" in text and "merge(f1, f2)" in text
    m = compiled.matches(s)
    assert m.dtype == np.int64 and m.ndim == 2 and m.shape[1] == 10 and len(m) > 0
    assert compiled.clauses[:2] == ["f1", "f2"]
    r = compiled.apply(s)
    assert r.steps == 1 and r.applied == [2]  # the two end quads of the 20 x 2 sheet
    assert s.counts == (120, 260, 180, 40)
    assert s.betti() == (1, 1, 0, 0)
    assert s.is_valid()
    # The tube has no more boundary faces to sew: a fixpoint.
    again = compiled.apply(s, 5, until_fixpoint=True)
    assert again.fixpoint and again.applied == [0] and again.steps == 1
    assert s.counts == (120, 260, 180, 40)
    # The same cells as the tube the builder sews.
    tube = tc.closed_ring_of_cubes(20, 2)
    assert np.allclose(sorted_points(s), sorted_points(tube), atol=1e-9)


def test_surgery_kept_to_the_tagged_ends():
    s = curled_sheet(20, 2)
    surgery = R.models.surgery(3, 0.05, ends=("end", "start", "finish"))
    s.add_field(2, "end", "symbol", present=False)
    assert surgery.apply(s).applied == [0]  # no face is tagged: none is a candidate
    for f in s.boundary(2):
        vs = s.vertices_of(2, f)
        column = set((vs // 6).tolist())  # vertex (i, j, k) is (i (ny + 1) + j) 2 + k
        if column in ({0}, {20}):
            s.set_value(2, f, "end", tc.Symbol("start" if column == {0} else "finish"))
    assert surgery.apply(s).applied == [2]
    assert s.counts == (120, 260, 180, 40) and s.betti() == (1, 1, 0, 0) and s.is_valid()


def test_surgery_leaves_a_flat_sheet_alone():
    s = tc.sheet(20, 2)
    r = R.models.surgery(3, EPS).apply(s)
    assert r.applied == [0] and r.fixpoint
    assert s.counts == (126, 267, 182, 40)


def test_surgery_written_in_python_is_the_model_library_one():
    p = R.Patch("surgery")
    # The model's clause order (f1, f2, a1, b1, a2, b2, ...): the lists name clauses declared later.
    f1 = p.cell("f1", dim=2, vertices=["a1", "a2", "a3", "a4"], on_boundary=True)
    f2 = p.cell("f2", dim=2, vertices=["b1", "b2", "b3", "b4"], on_boundary=True)
    pairs = [(p.vertex(f"a{i}", keep=True), p.vertex(f"b{i}", keep=True)) for i in range(1, 5)]
    p.near(f1, f2, EPS)
    p.where(
        *[
            (x.px - y.px) * (x.px - y.px) + (x.py - y.py) * (x.py - y.py) + (x.pz - y.pz) * (x.pz - y.pz) < EPS * EPS
            for x, y in pairs
        ]
    )
    p.merge(f1, f2)
    model = R.models.surgery(3, EPS)
    assert np.array_equal(p.matches(curled_sheet(20, 2)), model.matches(curled_sheet(20, 2)))
    a, b = curled_sheet(20, 2), curled_sheet(20, 2)
    assert p.apply(a).applied == model.apply(b).applied == [2]
    assert a.counts == b.counts == (120, 260, 180, 40)
    assert np.array_equal(a.points(), b.points())


def test_surgery_in_any_clause_order_gives_the_same_tube():
    p = R.Patch("surgery")
    a = p.vertices("a1", "a2", "a3", "a4", keep=True)
    b = p.vertices("b1", "b2", "b3", "b4", keep=True)
    f1 = p.cell("f1", dim=2, vertices=a, on_boundary=True)
    f2 = p.cell("f2", dim=2, vertices=b, on_boundary=True)
    p.near(f1, f2, EPS)
    for x, y in zip(a, b):
        p.where(
            R.sqrt((x.px - y.px) * (x.px - y.px) + (x.py - y.py) * (x.py - y.py) + (x.pz - y.pz) * (x.pz - y.pz)) < EPS
        )
    p.merge(f1, f2, values={f1: {"sewn": True}, a[0]: {"corner": 1}})
    assert "merge(f1, f2) with f1 = {sewn = true} with a1 = {corner = 1}" in p.explain(curled_sheet(20, 2))
    s = curled_sheet(20, 2)
    R.apply(s, p)
    assert s.counts == (120, 260, 180, 40) and s.betti() == (1, 1, 0, 0) and s.is_valid()
    # The merged faces (one per pair) carry the value; the other cells lack the field.
    assert np.count_nonzero(s.present(2, "sewn")) == 2 and s.field(2, "sewn")[s.present(2, "sewn")].all()
    corner = s.present(0, "corner")
    assert 1 <= np.count_nonzero(corner) <= 2 and np.all(s.field(0, "corner")[corner] == 1)


@pytest.mark.parametrize("strategy", ["maximal_parallel", "sequential", "gillespie"])
def test_surgery_is_the_same_on_one_and_two_threads(strategy):
    a, b = curled_sheet(20, 2), curled_sheet(20, 2)
    surgery = R.models.surgery(3, EPS).compile(a)
    assert np.array_equal(surgery.matches(a, threads=1), surgery.matches(b, threads=2))
    ra = surgery.apply(a, 3, strategy=strategy, seed=7, threads=1)
    rb = surgery.apply(b, 3, strategy=strategy, seed=7, threads=2)
    assert ra == rb
    assert a.counts == b.counts
    assert np.array_equal(a.points(), b.points())
    for d in (1, 2, 3):
        assert np.array_equal(a.csr("faces", d)[1], b.csr("faces", d)[1])


@pytest.mark.parametrize("strategy", ["sequential", "gillespie"])
def test_surgery_one_match_per_step_closes_the_tube(strategy):
    s = curled_sheet(20, 2)
    r = R.models.surgery(3, EPS).apply(s, 5, strategy=strategy, seed=7, until_fixpoint=True)
    assert r.applied == [2]
    assert s.counts == (120, 260, 180, 40)


# -- Subdivision ----------------------------------------------------------------------


@pytest.mark.parametrize("levels", [1, 2, 3])
def test_loop_subdivision_of_the_icosahedron(levels):
    s = tc.icosahedron()
    assert s.counts == (12, 30, 20) and s.betti() == (1, 0, 1)
    R.models.refine(s, R.models.loop_subdivision(), levels)
    k = 4**levels
    assert s.counts == (10 * k + 2, 30 * k, 20 * k)
    assert s.betti() == (1, 0, 1) and s.is_valid()
    # Loop's limit surface of the icosahedron is near a sphere, a bit inside it.
    r = np.linalg.norm(s.points(), axis=1)
    assert 0.65 < r.min() <= r.max() < 0.8 and r.max() - r.min() < 0.01


def test_loop_subdivision_is_the_same_on_one_and_two_threads():
    a, b = tc.icosahedron(), tc.icosahedron()
    scheme = R.models.loop_subdivision()
    R.models.refine(a, scheme, 2, threads=1)
    scheme.refine(b, 2, threads=2)
    assert a.counts == b.counts
    assert np.array_equal(a.points(), b.points())


def test_catmull_clark_of_the_cube():
    s = tc.cube_surface()
    assert s.counts == (8, 12, 6)
    scheme = R.models.catmull_clark()
    assert [t.name for t in scheme.before] == ["face_points", "catmull_clark_vertices"]
    assert scheme.faces.clause_names[0] == "q"
    R.models.refine(s, scheme, 1)
    assert s.counts == (26, 48, 24)
    assert s.betti() == (1, 0, 1) and s.is_valid()
    # Every face now is a quad.
    offsets, _ = s.csr("loops", 2)
    assert np.all(np.diff(offsets) == 4)
    # New vertices: 12 edge points and 6 face points.
    assert np.count_nonzero(s.field(0, "edge_point")) == 18


@pytest.mark.parametrize("n", [0, 1, 2, 3])
def test_sierpinski_triangle_face_counts(n):
    s = tc.triangle()
    assert s.counts == (3, 3, 1)
    R.models.refine(s, R.models.sierpinski(2), n)
    assert s.count(2) == 3**n
    assert s.count(1) == 3 ** (n + 1)  # the corner triangles share no edge
    assert s.is_valid()
    area = 0.0
    offsets, loops = s.csr("loops", 2)
    px, py = s.field(0, "px"), s.field(0, "py")
    for f in range(s.count(2)):
        v = loops[offsets[f] : offsets[f + 1]]
        area += 0.5 * abs(np.dot(px[v], np.roll(py[v], -1)) - np.dot(py[v], np.roll(px[v], -1)))
    assert area == pytest.approx(np.sqrt(3) / 4 * 0.75**n)


def test_refine_checks_levels_and_scheme():
    with pytest.raises(ValueError, match="levels"):
        R.models.refine(tc.icosahedron(), R.models.loop_subdivision(), -1)
    with pytest.raises(TypeError):
        R.models.refine(tc.icosahedron(), R.models.surgery(3, EPS), 1)
    with pytest.raises(ValueError, match="surgery: dimension = 4"):
        R.models.surgery(4, EPS)
    # A library patch cannot be extended.
    with pytest.raises(TypeError, match="model library"):
        R.models.surgery(3, EPS).cell("x", 0)


# -- Patches written in Python ----------------------------------------------------------


def death_patch():
    p = R.Patch("death")
    c = p.cell("c", 3, test=lambda c: c.dead)
    p.remove(c)
    return p


def test_cell_death_removes_a_volume_and_what_only_it_needs():
    s = tc.sheet(3, 1)
    assert s.counts == (16, 28, 16, 3)
    dead = s.add_field(3, "dead", "bool")
    dead[1] = True  # the middle cube
    p = death_patch()
    assert "test c.dead" in p.explain(s)
    r = p.apply(s)
    assert r.applied == [1]
    # Its 4 own faces and 4 own edges go; the 2 faces it shared, and all vertices, stay.
    assert s.counts == (16, 24, 12, 2)
    assert s.betti() == (2, 0, 0, 0) and s.is_valid()
    # An end cube: 5 faces, 8 edges, 4 vertices go.
    e = tc.sheet(3, 1)
    e.add_field(3, "dead", "bool")[0] = True
    death_patch().apply(e)
    assert e.counts == (12, 20, 11, 2) and e.betti() == (1, 0, 0, 0)


def test_cells_follow_their_cell_through_a_death_and_raise_once_it_is_gone():
    s = tc.sheet(3, 1)
    s.add_field(3, "dead", "bool")[1] = True
    s.add_field(3, "tag", "int64")[:] = [10, 11, 12]
    middle, last = s.cell(3, 1), s.cell(3, 2)
    assert last == s.cell(3, 2) and last != middle and len({last, s.cell(3, 2)}) == 1
    r = death_patch().apply(s)
    assert r.applied == [1] and s.counts == (16, 24, 12, 2) and s.is_valid()
    # The last cube moved into the freed id; its Cell follows it, the dead one's raises.
    assert r.renamed[3].tolist() == [0, -1, 1]
    assert last.id == 1 and last["tag"] == 12 and last.record()["tag"] == 12 and last.alive
    assert repr(last) == "Cell(dim=3, id=1)"
    assert not middle.alive and "gone" in repr(middle)
    with pytest.raises(IndexError, match="3-cell 1 names no cell"):
        _ = middle.id
    with pytest.raises(IndexError):
        _ = middle["tag"]
    last["tag"] = 7
    assert s.field(3, "tag").tolist() == [10, 7]
    copy = s.copy()
    assert copy.cell(3, 1) != last  # the same cell, but in another complex
    assert len(last.faces()) == 6
    with pytest.raises(IndexError):
        s.cell(3, 2)


def test_a_predicate_function_sees_the_complex_and_the_cells():
    s = tc.sheet(3, 1)
    seen = []

    def middle(complex, cells):
        assert isinstance(complex, tc.Complex) and cells.dtype == np.int64 and cells.shape == (1,)
        seen.append(int(cells[0]))
        return cells[0] == 1

    p = R.Patch("kill_middle")
    c = p.cell("c", 3)
    p.where(middle)
    p.remove(c)
    assert p.apply(s).applied == [1]
    assert sorted(seen) == [0, 1, 2]
    assert s.counts == (16, 24, 12, 2)


def test_a_predicate_function_that_raises():
    s = tc.sheet(3, 1)
    p = R.Patch("boom")
    c = p.cell("c", 3)
    p.where(lambda complex, cells: 1 / 0)
    p.remove(c)
    for call in (lambda: p.apply(s), lambda: p.matches(s), lambda: p.explain(s)):
        with pytest.raises(ZeroDivisionError):
            call()
    assert s.counts == (16, 28, 16, 3)
    with pytest.raises(ValueError, match="one predicate function"):
        p.where(lambda complex, cells: True)


def test_edge_split_puts_a_vertex_in_every_edge_at_the_parameter():
    g = tc.grid(2, 2)
    assert g.counts == (9, 12, 4)
    ends = {e: tuple(g.faces(1, e)) for e in range(12)}
    before = g.points().copy()
    p = R.Patch("split", parameters={"t": 0.5})
    a, b = p.vertices("a", "b", keep=True)  # kept: edges sharing an end split in the same step
    e = p.cell("e", 1, vertices=(a, b))
    m = p.split_edge(
        e, "m", new_edge="h", px=a.px + R.param("t") * (b.px - a.px), py=a.py + R.param("t") * (b.py - a.py), made=True
    )
    assert isinstance(m, R.Created) and p["m"] is m and p["e"] is e
    compiled = p.compile(g)
    assert compiled.matches(g).shape == (24, 3)  # every edge, both ways round
    r = compiled.apply(g, threads=2)
    assert r.applied == [12]
    assert g.counts == (21, 24, 4) and g.betti() == (1, 0, 0) and g.is_valid()
    made = g.field(0, "made")
    assert np.array_equal(np.flatnonzero(g.present(0, "made")), np.arange(9, 21)) and made[9:].all()
    mid = np.stack([g.field(0, "px")[9:], g.field(0, "py")[9:]], 1)
    expected = np.array([(before[x] + before[y]) / 2 for x, y in ends.values()])
    assert np.allclose(sorted_points_2d(mid), sorted_points_2d(expected))
    assert np.array_equal(g.points()[:9], before)  # the old vertices stay where they were
    # Every face is now an octagon.
    offsets, _ = g.csr("loops", 2)
    assert np.all(np.diff(offsets) == 8)


def test_edge_split_parameter_override():
    g = tc.grid(1, 1)
    p = R.Patch("split", parameters={"t": 0.5})
    a, b = p.vertices("a", "b", keep=True)
    e = p.cell("e", 1, vertices=(a, b), test=lambda e: e.cut)
    p.split_edge(e, "m", px=a.px + R.param("t") * (b.px - a.px), py=a.py + R.param("t") * (b.py - a.py))
    cut = g.add_field(1, "cut", "bool")
    ends = g.points()[g.faces(1, 0)]
    cut[0] = True
    c = p.compile(g)
    m = c.matches(g)
    assert m.shape == (2, 3) and set(m[:, 2]) == {0}
    c.apply(g, parameters={"t": 0.25}, seed=1)
    assert g.counts == (5, 5, 1)
    new = g.points()[4]
    pa, pb = ends
    # 1/4 of the way from one end (which end is a depends on the match chosen).
    assert np.allclose(new, pa + 0.25 * (pb - pa)) or np.allclose(new, pb + 0.25 * (pa - pb))
    with pytest.raises(KeyError, match="nope"):
        c.apply(g, parameters={"nope": 1.0})


def test_face_split_along_a_diagonal_with_values_on_the_new_edge():
    g = tc.grid(2, 2)
    p = R.Patch("diagonal")
    a, b, c, d = p.vertices("a", "b", "c", "d", keep=True)
    f = p.cell("f", 2, vertices=(a, b, c, d))
    diag = p.split_face(f, a, c, "diag", new_face="g", values={"w": 1.0})
    assert isinstance(diag, R.Created)
    with pytest.raises(AttributeError, match="made by the right-hand side"):
        _ = diag.px
    r = p.apply(g)
    assert r.applied == [4]
    assert g.counts == (9, 16, 8) and g.is_valid() and g.betti() == (1, 0, 0)
    assert np.array_equal(np.flatnonzero(g.field(1, "w") == 1.0), np.arange(12, 16))
    offsets, _ = g.csr("loops", 2)
    assert np.all(np.diff(offsets) == 3)


def division_patch():
    """A cube cut in two through the midpoints of four parallel edges."""
    p = R.Patch("division")
    c = p.cell("c", 3, test=lambda c: c.divide)

    def k(x, i):
        return f"{x}{i % 4 + 1}"

    faces = [p.cell(k("f", i), 2, vertices=(k("u", i), k("w", i), k("w", i + 1), k("u", i + 1))) for i in range(4)]
    for f in faces:
        f < c  # noqa: B015
    edges = [p.cell(k("e", i), 1, vertices=(k("u", i), k("w", i))) for i in range(4)]
    u = [p.vertex(k("u", i), keep=True) for i in range(4)]
    w = [p.vertex(k("w", i), keep=True) for i in range(4)]
    m = [
        p.split_edge(
            edges[i], k("m", i), px=(u[i].px + w[i].px) / 2, py=(u[i].py + w[i].py) / 2, pz=(u[i].pz + w[i].pz) / 2
        )
        for i in range(4)
    ]
    for i in range(4):
        p.split_face(faces[i], m[i], m[(i + 1) % 4], k("g", i))
    p.split_volume(c, m, "wall", new_volume="c2", wall=True)
    p.set(c, divide=False)
    return p


def test_division_of_cubes_splits_edges_faces_and_volumes():
    s = tc.sheet(1, 1)
    s.add_field(3, "divide", "bool")[:] = True
    p = division_patch()
    assert p.matches(s).shape[1] == 17
    assert p.apply(s).applied == [1]
    assert s.counts == (12, 20, 11, 2) and s.is_valid() and s.betti() == (1, 0, 0, 0)
    assert np.count_nonzero(s.present(2, "wall")) == 1
    wall = int(np.flatnonzero(s.present(2, "wall"))[0])
    assert list(s.cofaces(2, wall)) == [0, 1]
    # Three cubes at once, the same on one and two threads.
    a, b = tc.sheet(3, 1), tc.sheet(3, 1)
    for x in (a, b):
        x.add_field(3, "divide", "bool")[:] = True
    assert p.apply(a, seed=2, threads=1) == p.apply(b, seed=2, threads=2)
    assert a.counts == b.counts == (28, 52, 31, 6) and a.is_valid()
    assert np.array_equal(a.points(), b.points())


def test_the_library_division_death_and_collapse():
    s = tc.sheet(1, 1)
    s.add_field(3, "divide", "bool")[:] = True
    r = R.models.division().apply(s, 3, until_fixpoint=True)
    assert r.applied == [1] and r.fixpoint  # both parts are flagged false
    assert s.counts == (12, 20, 11, 2) and s.is_valid()
    assert not s.field(3, "divide").any()
    d = tc.sheet(3, 1)
    d.add_field(3, "dead", "bool")[1] = True
    assert R.models.death(3).apply(d).applied == [1]
    assert d.counts == (16, 24, 12, 2)
    g = tc.grid(2, 1)
    flag = g.add_field(1, "collapse", "bool")
    flag[[k for k in range(7) if np.all(g.points()[g.faces(1, k), 0] == 0.0)]] = True
    assert R.models.collapse().apply(g).applied == [1]
    assert g.counts == (5, 6, 2) and g.is_valid()


@pytest.mark.parametrize("which", ["face", "volume"])
def test_split_values_reach_both_parts(which):
    if which == "face":
        s = tc.grid(1, 1)
        s.add_field(2, "t", "float64", default=0.0)
        p = R.Patch("halves")
        a, b, c, d = p.vertices("a", "b", "c", "d", keep=True)
        f = p.cell("f", 2, vertices=(a, b, c, d))
        p.split_face(f, a, c, "diag", new_face="g")
        p.set(f, t=1.0)
        p.set("g", t=2.0)
        dim = 2
    else:
        s = tc.sheet(1, 1)
        s.add_field(3, "divide", "bool")[:] = True
        s.add_field(3, "t", "float64", default=0.0)
        p = division_patch()
        p.set("c", t=1.0)
        p.set("c2", t=2.0)
        dim = 3
    p.apply(s)
    assert sorted(s.field(dim, "t")) == [1.0, 2.0]


def test_partition_into_two_triangles_and_into_one():
    g = tc.grid(1, 1)
    p = R.Patch("halves")
    f = p.cell("f", 2, vertices=("a", "b", "c", "d"))
    a, b, c, d = p.vertices("a", "b", "c", "d", keep=True)
    assert p.partition(f, [[a, b, c], [c, d, a]], pieces=["t", "u"]) is None
    p.set("u", w=1.0)
    assert p.apply(g).applied == [1]
    assert g.counts == (4, 5, 2) and g.is_valid() and g.betti() == (1, 0, 0)
    assert np.count_nonzero(g.present(2, "w")) == 1 and g.field(2, "w")[g.present(2, "w")] == [1.0]
    # The parts no polygon lists are removed, with what only they needed.
    h = tc.grid(1, 1)
    q = R.Patch("corner")
    f = q.cell("f", 2, vertices=("a", "b", "c", "d"))
    a, b, c, d = q.vertices("a", "b", "c", "d", keep=True)
    q.partition(f, [[a, b, c]])
    q.apply(h)
    assert h.counts == (3, 3, 1) and h.is_valid()


def test_partition_into_a_fan_around_an_inner_vertex():
    g = tc.grid(1, 1)
    p = R.Patch("fan")
    f = p.cell("f", 2, vertices=("a", "b", "c", "d"))
    a, b, c, d = p.vertices("a", "b", "c", "d", keep=True)
    m = p.partition(
        f,
        [[a, b, "m"], [b, c, "m"], [c, d, "m"], [d, a, "m"]],
        inner="m",
        px=(a.px + b.px + c.px + d.px) / 4,
        py=(a.py + b.py + c.py + d.py) / 4,
    )
    assert isinstance(m, R.Created)
    assert p.apply(g).applied == [1]
    assert g.counts == (5, 8, 4) and g.is_valid()


def test_incidences_written_with_less_than():
    g = tc.grid(1, 1)
    p = R.Patch("flags")
    v, e, f = p.cell("v", 0), p.cell("e", 1), p.cell("f", 2)
    v < e < f  # noqa: B015  (records v < e and e < f)
    m = p.matches(g)
    assert m.shape == (8, 3)  # 4 edges, each with 2 vertices, on the one face
    for vertex, edge, face in m:
        assert vertex in g.faces(1, edge) and edge in g.faces(2, face)
    q = R.Patch("flags2")
    v, f = q.cell("v", 0), q.cell("f", 2)
    q.face_of(v, f)
    assert len(q.matches(g)) == 4
    r = R.Patch("flags3")
    v, f = r.cell("v", 0), r.cell("f", 2)
    f > v  # noqa: B015
    assert len(r.matches(g)) == 4


def test_contract_an_edge():
    g = tc.grid(2, 1)
    assert g.counts == (6, 7, 2)
    p = R.Patch("collapse")
    e = p.cell("e", 1, vertices=("a", "b"), test=lambda e: e.collapse)
    p.vertices("a", "b")
    p.contract(e)
    flag = g.add_field(1, "collapse", "bool")
    # A boundary edge at x = 0: its square becomes a triangle.
    left = [k for k in range(7) if np.all(g.points()[g.faces(1, k), 0] == 0.0)]
    assert len(left) == 1
    flag[left[0]] = True
    before = g.points()[g.faces(1, left[0])].mean(axis=0)
    assert p.apply(g).applied == [1]
    assert g.counts == (5, 6, 2) and g.is_valid() and g.betti() == (1, 0, 0)
    offsets, _ = g.csr("loops", 2)
    assert sorted(np.diff(offsets)) == [3, 4]
    # The merged vertex is at the mean of the two (the default merge policy).
    assert any(np.allclose(q, before) for q in g.points())


def test_a_failing_step_changes_nothing():
    s = tc.sheet(3, 1)
    s.add_field(3, "v", "float64", present=False)
    p = R.Patch("bad_value")
    c = p.cell("c", 3)
    p.set(c, u=c.v + 1.0)
    p.remove(c)
    with pytest.raises(ValueError, match="nothing was changed"):
        p.apply(s)
    assert s.counts == (16, 28, 16, 3) and s.is_valid()


def test_progress_is_called_with_the_steps_done():
    s = tc.sheet(6, 1)
    s.add_field(3, "dead", "bool")[:] = True
    calls = []
    r = death_patch().apply(s, 10, strategy="sequential", seed=3, every=2, until_fixpoint=True, progress=calls.append)
    assert r.applied == [6] and r.fixpoint and r.steps == 7
    assert sum(calls) == r.steps and calls == [2, 2, 2, 1]
    assert s.counts == (0, 0, 0, 0)
    t = tc.sheet(6, 1)
    t.add_field(3, "dead", "bool")[:] = True
    calls = []
    g = R.apply(t, death_patch(), 10, strategy="gillespie", seed=1, every=1, progress=calls.append)
    assert g.applied == [6] and g.time > 0 and sum(calls) == g.steps == 10


def test_a_progress_callback_that_raises_stops_the_run():
    s = tc.sheet(6, 1)
    s.add_field(3, "dead", "bool")[:] = True

    def stop(n):
        raise RuntimeError("enough")

    with pytest.raises(RuntimeError, match="enough"):
        death_patch().apply(s, 10, strategy="sequential", every=1, progress=stop)
    assert s.count(3) == 5  # the first step's removal stays


def test_patches_in_a_loop_with_transformations():
    s = curled_sheet(20, 2)
    s.add_field(3, "age", "float64", default=0.0)
    x = R.var("x")
    grow = R.Transformation("grow", n=3, rules=[R.rule([x], [x + {"age": x.age + 1.0}])])
    loop = R.Loop(s).add(R.models.surgery(3, EPS)).add(grow, period=2)
    applied = loop.run(4)
    assert applied == [2, 80]
    assert s.counts == (120, 260, 180, 40)
    assert np.all(s.field(3, "age") == 2.0)


# -- Errors ----------------------------------------------------------------------------


def test_an_unbound_name_is_a_key_error_naming_the_clause():
    p = R.Patch("bad")
    p.cell("f", 2, vertices=("a", "b", "zz"))
    p.vertices("a", "b")
    with pytest.raises(KeyError, match=r"patch 'bad', clause 'f', vertices: 'zz' is not bound"):
        p.compile(tc.sheet(2, 1))
    q = R.Patch("bad_op")
    q.cell("c", 3)
    q.remove("nobody")
    with pytest.raises(KeyError, match=r"operation 1 \(remove\).*'nobody'"):
        q.compile(tc.sheet(2, 1))


def test_incompatible_dimensions_in_less_than():
    p = R.Patch("dims")
    f, e = p.cell("f", 2), p.cell("e", 1)
    f < e  # noqa: B015
    with pytest.raises(ValueError, match=r"patch 'dims', 'f < e': 'f' is a 2-cell and 'e' a 1-cell"):
        p.compile(tc.sheet(2, 1))
    q = R.Patch("lists")
    q.cell("f", 2, vertices=("e1", "e2", "e3"))
    q.cell("e1", 1), q.cell("e2", 1), q.cell("e3", 1)
    with pytest.raises(ValueError, match=r"clause 'f'.*'e1' in its vertices is a 1-cell"):
        q.compile(tc.sheet(2, 1))


def test_inconsistent_merge_lists():
    p = R.Patch("sizes")
    a = p.vertices("a1", "a2", "a3", "a4", keep=True)
    b = p.vertices("b1", "b2", "b3", keep=True)
    f1 = p.cell("f1", 2, vertices=a, on_boundary=True)
    f2 = p.cell("f2", 2, vertices=b, on_boundary=True)
    p.merge(f1, f2)
    with pytest.raises(ValueError, match=r"operation 1 \(merge\): 'f1' lists 4 vertices and 'f2' 3"):
        p.compile(tc.sheet(2, 1))
    q = R.Patch("inside")
    a = q.vertices("a1", "a2", "a3", "a4", keep=True)
    b = q.vertices("b1", "b2", "b3", "b4", keep=True)
    g1, g2 = q.cell("g1", 2, vertices=a), q.cell("g2", 2, vertices=b, on_boundary=True)
    q.merge(g1, g2)
    with pytest.raises(ValueError, match="on the boundary"):
        q.compile(tc.sheet(2, 1))


def test_other_compile_errors_name_the_patch_and_the_clause():
    s = tc.sheet(2, 1)
    p = R.Patch("field")
    p.cell("c", 3, test=lambda c: c.nope > 0)
    with pytest.raises(KeyError, match=r"patch 'field', clause 'c', test.*'nope'"):
        p.compile(s)
    p = R.Patch("twice")
    p.cell("c", 3)
    p.cell("c", 3)
    with pytest.raises(ValueError, match="'c' is bound twice"):
        p.compile(s)
    p = R.Patch("types")
    c = p.cell("c", 3)
    p.set(c, u=1.0)
    p.set(c, u=True)
    with pytest.raises(tc.FieldTypeError, match=r"operation 2 \(set\).*'u'"):
        p.compile(s)
    p = R.Patch("split")
    e = p.cell("e", 2)
    p.split_edge(e, "m")
    with pytest.raises(ValueError, match=r"split_edge.*'e' is a 2-cell"):
        p.compile(s)
    # Nothing is added to the complex when compiling fails.
    assert "u" not in s.fields(3)


def test_python_side_errors():
    p, q = R.Patch("p"), R.Patch("q")
    x = q.cell("x", 0)
    with pytest.raises(ValueError, match="belongs to patch 'q'"):
        p.cell("e", 1, vertices=(x, "y"))
    a = p.cell("a", 0)
    with pytest.raises(TypeError, match="compares clauses"):
        a < 1.0  # noqa: B015
    with pytest.raises(TypeError, match="not <="):
        a <= a  # noqa: B015
    with pytest.raises(TypeError, match="keep=True"):
        _ = ~a
    with pytest.raises(TypeError, match=r"p.set"):
        a + {"u": 1.0}
    with pytest.raises(TypeError, match="expression where a cell"):
        p.remove(a.px)
    with pytest.raises(TypeError, match="a list of cells"):
        p.cell("f", 2, vertices=a)
    with pytest.raises(ValueError, match="inner="):
        p.partition("f", [["a", "b", "c"]], px=1.0)
    with pytest.raises(ValueError, match="iterations"):
        p.compile(tc.grid(1, 1)).apply(tc.grid(1, 1), -1)
    with pytest.raises(ValueError, match="unknown strategy"):
        p.apply(tc.grid(1, 1), strategy="random")
    with pytest.raises(TypeError, match="transformation or a patch"):
        R.apply(tc.grid(1, 1), "surgery")


def test_compiled_for_another_dimension():
    c = R.models.surgery(3, EPS).compile(tc.sheet(2, 1))
    with pytest.raises(ValueError, match="compiled for a 3-complex"):
        c.apply(tc.grid(2, 2))


# -- Expressions added for patches --------------------------------------------------------


def test_trigonometry_and_incident_folds_in_transformations():
    g = tc.grid(2, 2)
    f = R.var("f")
    n = R.incidentfold(f, 0, init={"n": 0, "x": 0.0}, step=lambda acc, item: {"n": acc.n + 1, "x": acc.x + item.px})
    t = R.Transformation(
        "centres",
        n=2,
        rules=[
            R.rule(
                [f],
                [
                    f
                    + {
                        "k": n.n,
                        "cx": n.x / R.to_float(n.n),
                        "c": R.cos(R.to_float(n.n) * 0.0) + R.sin(0.0) + R.log(R.exp(1.0)),
                    }
                ],
            )
        ],
    )
    t.apply(g)
    assert np.all(g.field(2, "k") == 4)
    assert np.allclose(np.sort(g.field(2, "cx")), [0.5, 0.5, 1.5, 1.5])
    assert np.allclose(g.field(2, "c"), 2.0)


def test_refine_rejects_a_surface_it_cannot_take_and_changes_nothing():
    s = tc.cube_surface()
    before = s.field(0, "px").copy()
    with pytest.raises(ValueError, match="triangles only"):
        R.models.refine(s, R.models.loop_subdivision(), 1)
    assert s.counts == (8, 12, 6)
    assert np.array_equal(s.field(0, "px"), before)
    with pytest.raises(ValueError, match="closed surfaces only"):
        R.models.refine(tc.grid(2, 2), R.models.catmull_clark(), 1)


# -- Following cells across a patch ----------------------------------------------------


def test_apply_result_renamed_follows_cells_across_a_patch():
    s = curled_sheet(20, 2)
    before = s.counts
    age = s.add_field(3, "age", "float64", default=0.0)
    age[:] = np.arange(s.count(3), dtype=float)
    r = R.models.surgery(3, EPS, corners=4).apply(s)
    assert r.applied == [2] and len(r.renamed) == 4
    assert all(ids.dtype == np.int64 for ids in r.renamed)
    assert [len(ids) for ids in r.renamed] == list(before)
    assert r.renamed[0].max() == s.count(0) - 1
    for old in range(before[3]):
        assert s.field(3, "age")[r.renamed[3][old]] == old


def test_apply_result_renamed_is_empty_without_a_topology_change():
    s = tc.sheet(2, 1)
    x = R.var("x")
    s.add_field(3, "u", "float64", default=0.0)
    grow = R.Transformation("grow", n=3, rules=[R.rule([x], [x + {"u": x.u + 1.0}])])
    assert grow.apply(s).renamed == ()
    s.add_field(3, "dead", "bool")
    assert death_patch().apply(s).renamed == ()  # nothing matched: no step changed the topology
