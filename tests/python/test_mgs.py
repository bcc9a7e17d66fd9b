"""MGS programs as text: tc.mgs.compile/load, Program.run, and topocoll check/run."""

import os
import pathlib
import subprocess

import numpy as np
import pytest
import topocoll as tc
from topocoll import rules as R

ROOT = pathlib.Path(__file__).resolve().parents[2]
EXAMPLES = ROOT / "examples" / "mgs"
CLI = os.environ.get("TOPOCOLL_CLI", "topocoll")

TOKEN_TEXT = """
trans <3,2> token = {
  forward = 'back, 'token, 'cell => 'cell, 'back, 'token ;
  turn = 'back, 'token => 'token, 'back
};;
"""

TOKEN_PY = R.Transformation(
    "token",
    n=3,
    p=2,
    rules=[
        R.rule(["'back", "'token", "'cell"], ["'cell", "'back", "'token"], name="forward"),
        R.rule(["'back", "'token"], ["'token", "'back"], name="turn"),
    ],
)


def ring_with_token(n):
    s = tc.closed_ring_of_cubes(n, 1)
    value = s.add_field(3, "value", "symbol")
    value[:] = s.symbol("cell")
    value[0] = s.symbol("back")
    value[1] = s.symbol("token")
    return s


def token_at(s):
    return int(np.flatnonzero(s.field(3, "value") == s.symbol("token"))[0])


def test_text_and_python_rules_make_the_same_plan_and_the_same_steps():
    program = tc.mgs.compile(TOKEN_TEXT)
    text = program.transformations["token"]
    a, b = ring_with_token(12), ring_with_token(12)
    assert text.explain(a) == TOKEN_PY.explain(b)
    for _ in range(30):
        text.apply(a)
        TOKEN_PY.apply(b)
        assert token_at(a) == token_at(b)
    assert token_at(a) == (1 + 30) % 12
    assert a.is_valid() and a.counts == b.counts


def test_text_rules_mix_with_python_ones_in_one_loop():
    program = tc.mgs.compile(TOKEN_TEXT)
    s = ring_with_token(10)
    seen = []
    loop = R.Loop(s)
    loop.add(program.transformations["token"].compile(s))
    loop.add(lambda c, step: seen.append(token_at(c)))
    loop.run(5)
    assert seen == [2, 3, 4, 5, 6]


def test_the_token_example_runs_and_laps():
    out = []
    run = tc.mgs.load(EXAMPLES / "token.mgs").run(print=out.append)
    ring = run.collections["ring"]
    assert ring.is_valid() and ring.counts == (80, 160, 100, 20) and ring.betti() == (1, 1, 0, 0)
    assert token_at(ring) == (1 + 25) % 20
    assert out == ["after 25 steps: <collection: 3-complex, cells 80 160 100 20>\n"]


def test_errors_name_the_place_and_are_value_errors():
    with pytest.raises(tc.mgs.MGSSyntaxError) as info:
        tc.mgs.compile("record Edge = { k:float };;\ntrans <1> t = { e:Edge => e + { k = e.kk } };;", "spring.mgs")
    e = info.value
    assert isinstance(e, ValueError)
    assert (e.file, e.line, e.column) == ("spring.mgs", 2, 37)
    assert "unknown field 'kk' of Edge (did you mean 'k'?)" in e.message
    assert str(e).splitlines()[1] == " 2 | trans <1> t = { e:Edge => e + { k = e.kk } };;"
    assert str(e).splitlines()[2].endswith("^~~~")


def test_a_driver_in_tail_position_runs_in_constant_stack_and_deep_recursion_is_an_error():
    run = tc.mgs.compile(
        "fun count(n, acc) = if n == 0 then acc else count(n - 1, acc + 1) fi;;\nx := count(300000, 0);;"
    ).run()
    assert run.show("x") == "300000"
    with pytest.raises(tc.mgs.MGSSyntaxError, match="recurses too deeply outside tail position"):
        tc.mgs.compile("fun f(n) = if n == 0 then 0 else 1 + f(n - 1) fi;;\nx := f(10000000);;").run()


def test_options_parameters_and_a_fixpoint():
    program = tc.mgs.compile(
        """
        trans <2,1> diffusion [rate = 0.1] = {
          x => x + { u = x.u + rate * neighborsfold(fun y s -> s + (y.u - x.u), 0.0, x) }
        };;
        trans <0,1> sort = { x, y / x.px < y.px && x.u > y.u => x + { u = y.u }, y + { u = x.u } };;
        """
    )
    r = tc.ring(16)
    u = r.add_field(2, "u", "float64")
    u[:] = 0.0
    u[3] = 16.0
    program.transformations["diffusion"].apply(r, 400, parameters={"rate": 0.25})
    assert np.allclose(r.field(2, "u"), 1.0, atol=1e-3) and abs(r.field(2, "u").sum() - 16.0) < 1e-9
    line = tc.line(12)
    values = line.add_field(0, "u", "float64")
    values[:] = np.random.default_rng(3).permutation(12)
    result = program.transformations["sort"].apply(line, 1000, until_fixpoint=True)
    assert result.fixpoint and result.steps < 20
    order = np.argsort(line.field(0, "px"))
    assert list(line.field(0, "u")[order]) == list(range(12))


def test_progress_reaches_python_and_ctrl_c_stops_a_run():
    program = tc.mgs.compile(
        TOKEN_TEXT
        + """trans <3,2> fill = { x => `cell };;
        c := fill(tube(12, 1));;
        c := set_value(set_value(c, 3, 0, "value", `back), 3, 1, "value", `token);;
        c := token[iter = 1000](c);;"""
    )
    calls = []
    program.run(progress=lambda what, done, total: calls.append((what, done, total)))
    assert calls[0] == ("fill", 1, 1) and calls[1] == ("token", 100, 1000) and calls[-1] == ("token", 1000, 1000)

    def interrupt(what, done, total):
        raise KeyboardInterrupt

    with pytest.raises(KeyboardInterrupt):
        program.run(progress=interrupt)


def test_the_cli_checks_runs_and_reports_errors(tmp_path):
    ok = subprocess.run([CLI, "check", str(EXAMPLES / "token.mgs")], capture_output=True, text=True)
    assert ok.returncode == 0 and "trans <3,2> token: 2 rules" in ok.stdout
    out = tmp_path / "ring.h5"
    ran = subprocess.run([CLI, "run", str(EXAMPLES / "token.mgs"), "--out", str(out)], capture_output=True, text=True)
    assert ran.returncode == 0, ran.stderr
    assert tc.load(out).counts == (80, 160, 100, 20)
    bad = tmp_path / "bad.mgs"
    bad.write_text("trans <0> t = {\n  x => x + { u = y }\n};;\n")
    failed = subprocess.run([CLI, "check", str(bad)], capture_output=True, text=True)
    assert failed.returncode == 1
    assert f"{bad}:2:18: error:" in failed.stderr and "unknown name 'y'" in failed.stderr


def test_the_toplevel_runs_phrases_as_they_come():
    session = "x := 2;;\nprint(x * 21);;\ny := z;;\nprint(x + 1);;\n"
    r = subprocess.run([CLI, "repl"], input=session, capture_output=True, text=True)
    assert r.returncode == 0
    assert "42" in r.stdout and "unknown name 'z'" in r.stdout and "3" in r.stdout


def test_the_seed_model_as_text_closes_the_sheet_like_the_built_in_scene():
    out = []
    run = tc.mgs.load(EXAMPLES / "neurulation.mgs").run(print=out.append)
    assert out[0] == "the tube closed after step 7961 betti 1 1 0 0\n"
    tube = run.collections["tissue"]
    assert tube.is_valid() and tube.counts == (120, 260, 180, 40) and tube.betti() == (1, 1, 0, 0)
    # One lap of the track: the token is back at its start, the second cell of row 0.
    value = tube.field(3, "value")
    assert list(np.flatnonzero(value == tube.symbol("token"))) == [2]
    assert list(np.flatnonzero(value == tube.symbol("back"))) == [0]
    assert out[-1] == "the paper's rules made 100 steps on the tube\n"
    assert all(np.all(np.isfinite(tube.field(0, f))) for f in ("px", "py", "pz"))
    # init_1 gave each edge its two ends, which the surgery's merges renamed with the cells.
    vi, vj = tube.field(1, "vi"), tube.field(1, "vj")
    for e in range(tube.count(1)):
        assert {int(vi[e]), int(vj[e])} == {int(v) for v in tube.faces(1, e)}
    built = tc.TubeScene(20, 2).run()
    assert built["closure_step"] == 7961


def run_example(name, tmp_path):
    cwd = os.getcwd()
    os.chdir(tmp_path)  # the examples save into the current folder
    try:
        return tc.mgs.load(EXAMPLES / name).run(print=lambda s: None).collections
    finally:
        os.chdir(cwd)


def test_life_example_moves_the_glider_one_cell_diagonally_every_four_steps(tmp_path):
    board = run_example("life.mgs", tmp_path)["board"]
    alive = {(int(f) // 16, int(f) % 16) for f in np.flatnonzero(board.field(2, "alive"))}
    assert alive == {(i + 8, j + 8) for i, j in [(1, 0), (2, 1), (0, 2), (1, 2), (2, 2)]}


def test_diffusion_example_spreads_the_pulse_and_keeps_the_total(tmp_path):
    u = run_example("diffusion.mgs", tmp_path)["r"].field(2, "u")
    assert abs(u.sum() - 24.0) < 1e-12 and np.ptp(u) < 1e-3
    assert tc.load(tmp_path / "diffusion.h5").counts == (48, 72, 24)
    xdmf = (tmp_path / "diffusion_frames.xdmf").read_text()
    assert xdmf.count("<Time ") == 5 and (tmp_path / "diffusion_frames.h5").exists()


def test_bubble_sort_example_sorts_to_a_fixpoint(tmp_path):
    s = run_example("bubble_sort.mgs", tmp_path)["s"]
    assert list(s.field(0, "value")) == list(range(1, 11))  # a seq's vertex ids run in its order
    assert s.counts == (10, 9) and tc.load(tmp_path / "sorted.h5").counts == (10, 9)


def test_death_example_removes_the_middle_cube(tmp_path):
    s = run_example("death.mgs", tmp_path)["s"]
    assert s.is_valid() and s.counts == (16, 24, 12, 2) and s.betti() == (2, 0, 0, 0)


def test_loop_subdivision_example_matches_the_catalogue_scheme(tmp_path):
    sphere = run_example("loop_subdivision.mgs", tmp_path)["sphere"]
    assert sphere.is_valid() and sphere.counts == (162, 480, 320) and sphere.betti() == (1, 0, 1)
    built = tc.icosahedron()
    tc.models.models.loop_subdivision().refine(built, 2)

    def points(c):
        p = np.stack([c.field(0, k) for k in ("px", "py", "pz")], axis=1)
        return p[np.lexsort(np.round(p, 9).T[::-1])]

    assert np.abs(points(sphere) - points(built)).max() < 1e-12


def test_cell_division_example_cuts_the_middle_cube_twice(tmp_path):
    tissue = run_example("cell_division.mgs", tmp_path)["tissue"]
    assert tissue.is_valid() and tissue.counts == (24, 44, 26, 5) and tissue.betti() == (1, 0, 0, 0)
    # Cut across x: the new vertices sit at x = 1.5, then at 1.25 or 1.75.
    xs = sorted(set(np.round(tissue.field(0, "px"), 12)))
    assert len(xs) == 6 and 1.5 in xs


def test_group_based_fields_build_grids_cylinders_tori_and_hexagons():
    run = tc.mgs.compile(
        """
        gbf grid2 = <east, north>;;
        gbf cylinder = <east, north; 6 east = 0>;;
        gbf torus = <east, north; 4 east = 0, 5 north = 0>;;
        gbf hexa = <a, b, c; a + b = c>;;
        g := grid2(3, 2);;
        y := cylinder(0, 3);;
        t := torus(0, 0);;
        h := hexa(3, 3);;
        """
    ).run()
    c = run.collections
    assert c["g"].counts == (12, 17, 6) and c["g"].betti() == (1, 0, 0)
    assert c["y"].counts == (24, 42, 18) and c["y"].betti() == (1, 1, 0)
    assert c["t"].counts == (20, 40, 20) and c["t"].betti() == (1, 2, 1)
    assert c["h"].counts[2] == 9 and c["h"].betti() == (1, 0, 0)
    assert all(x.is_valid() for x in c.values())
    # Each position knows its coordinates along the first two generators.
    assert list(c["g"].field(2, "east")) == [0, 0, 1, 1, 2, 2] and list(c["g"].field(2, "north")) == [0, 1] * 3
    # In a hexagonal field, the neighbours along a, b and a + b share an edge.
    h = c["h"]
    middle = 4  # (a, b) = (1, 1)
    around = {(int(h.field(2, "a")[f]), int(h.field(2, "b")[f])) for f in h.neighbors(2, middle, 1)}
    assert around == {(0, 1), (2, 1), (1, 0), (1, 2), (0, 0), (2, 2)}


def test_traffic_example_is_rule_184_on_a_ring_road(tmp_path):
    lane = run_example("traffic.mgs", tmp_path)["lane"]
    cars = {int(e) for e, v in zip(lane.field(2, "east"), lane.field(2, "value")) if v == lane.symbol("car")}
    road = [k < 4 for k in range(12)]
    for _ in range(30):  # every car with a free cell ahead (east, wrapping) moves, all at once
        road = [(road[k] and road[(k + 1) % 12]) or (road[k - 1] and not road[k]) for k in range(12)]
    assert cars == {k for k in range(12) if road[k]}


def test_dla_example_sticks_every_particle_to_the_cluster(tmp_path):
    field = run_example("dla.mgs", tmp_path)["field"]
    value, held = field.field(2, "value"), field.present(2, "value")
    fixed = set(np.flatnonzero(held & (value == field.symbol("fixed"))).tolist())
    assert len(fixed) == 26 and not np.any(held & (value == field.symbol("mobile")))
    # Empty positions hold no value (<undef>): all but the cluster.
    assert int((~field.present(2, "value")).sum()) == 25 * 25 - 26
    # The cluster is connected: every fixed cell is reached from the seed through fixed neighbours.
    seed = next(f for f in fixed if field.field(2, "a")[f] == 12 and field.field(2, "b")[f] == 12)
    reached, frontier = {seed}, [seed]
    while frontier:
        for g in field.neighbors(2, frontier.pop(), 1):
            if int(g) in fixed and int(g) not in reached:
                reached.add(int(g))
                frontier.append(int(g))
    assert reached == fixed


def test_load_reads_any_mesh_file_meshio_reads_when_run_from_python(tmp_path):
    meshio = pytest.importorskip("meshio")
    points = np.array([[0, 0, 0], [1, 0, 0], [0, 1, 0], [1, 1, 0]], dtype=float)
    meshio.write(tmp_path / "two.vtu", meshio.Mesh(points, [("triangle", np.array([[0, 1, 2], [1, 3, 2]]))]))
    (tmp_path / "quad.obj").write_text("v 0 0 0\nv 1 0 0\nv 1 1 0\nv 0 1 0\nf 1 2 3 4\n")
    program = tc.mgs.compile(
        f'a := load("{tmp_path / "two.vtu"}");;\nb := load("{tmp_path / "quad.obj"}");;\n'
        "trans <2> mark = { f => f + { u = 1.0 } };;\na := mark(a);;"
    )
    got = program.run(print=lambda s: None).collections
    assert got["a"].counts == (4, 5, 2) and list(got["a"].field(2, "u")) == [1.0, 1.0]
    assert got["b"].counts == (4, 4, 1)
