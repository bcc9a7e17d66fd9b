import io
import signal

import numpy as np
import pytest
import topocoll as tc
from topocoll import rules as R


def track(nx, ny, back, token, complex=None):
    """Volumes of sheet(nx, ny): row j = 0 holds 'cell (the track), the rest 'wall."""
    s = complex if complex is not None else tc.sheet(nx, ny)
    value = s.add_field(3, "value", "symbol")
    cell, wall = s.symbol("cell"), s.symbol("wall")
    value[:] = np.where(np.arange(s.count(3)) % ny == 0, cell, wall)
    value[back * ny] = s.symbol("back")
    value[token * ny] = s.symbol("token")
    return s


def token_at(s):
    value = s.field(3, "value")
    return int(np.flatnonzero(value == s.symbol("token"))[0])


TOKEN = R.Transformation(
    "token",
    n=3,
    p=2,
    rules=[
        R.rule(["'back", "'token", "'cell"], ["'cell", "'back", "'token"], name="forward"),
        R.rule(["'back", "'token"], ["'token", "'back"], name="turn"),
    ],
)


def test_token_runs_and_turns_on_the_open_sheet():
    s = track(20, 2, 0, 1)
    t = TOKEN.compile(s)
    assert "symbol index" in t.explain()
    pos, direction = 1, 1
    for _step in range(45):
        r = t.apply(s)
        if 0 <= pos + direction < 20:
            assert r.applied == [1, 0]
            pos += direction
        else:
            assert r.applied == [0, 1]
            pos, direction = pos - direction, -direction
        assert token_at(s) == 2 * pos
    assert s.is_valid() and s.counts == (126, 267, 182, 40)


def test_token_goes_round_the_closed_ring_and_the_model_library_agrees():
    s = track(12, 2, 11, 0, tc.closed_ring_of_cubes(12, 2))
    r = TOKEN.apply(s, 30)
    assert r.steps == 30 and r.applied == [30, 0]
    assert token_at(s) == 2 * (30 % 12)
    m = track(12, 2, 11, 0, tc.closed_ring_of_cubes(12, 2))
    R.models.token().apply(m, 30)
    assert token_at(m) == token_at(s)


def test_game_of_life_blinker_and_built_in_rhs():
    g = tc.grid(9, 9)
    alive = g.add_field(2, "alive", "bool")
    row = [4 * 9 + 3, 4 * 9 + 4, 4 * 9 + 5]  # faces (4, 3..5): i = 4, j = 3..5
    alive[row] = True
    c = R.var("c")
    n = R.neighborsfold(c, init={"n": 0}, step=lambda acc, item: {"n": acc.n + R.if_(item.alive, 1, 0)})
    life = R.Transformation("life", n=2, p=0, rules=[R.rule([c], [c + {"alive": (n.n == 3) | (c.alive & (n.n == 2))}])])
    compiled = life.compile(g)
    compiled.apply(g)
    assert sorted(np.flatnonzero(alive)) == [3 * 9 + 4, 4 * 9 + 4, 5 * 9 + 4]  # now vertical
    compiled.apply(g)
    assert sorted(np.flatnonzero(alive)) == row
    # The library's Life is the same transformation.
    h = tc.grid(9, 9)
    h.add_field(2, "alive", "bool")[row] = True
    R.models.game_of_life().apply(h, 3)
    compiled.apply(g)
    assert np.array_equal(h.field(2, "alive"), alive)


def test_diffusion_conserves_mass_with_parameters():
    ring = tc.ring(16)
    u = ring.add_field(2, "u", "float64")
    u[:] = np.arange(16.0)
    x = R.var("x")
    flow = R.neighborsfold(x, init={"s": 0.0}, step=lambda acc, item: {"s": acc.s + (item.u - x.u)})
    diffuse = R.Transformation(
        "diffuse", n=2, p=1, parameters={"rate": 0.1}, rules=[R.rule([x], [x + {"u": x.u + R.param("rate") * flow.s}])]
    )
    r = diffuse.apply(ring, 300, parameters={"rate": 0.3})
    assert r.steps == 300
    assert u.sum() == pytest.approx(120.0, rel=1e-13)
    assert np.ptp(u) < 1e-3


def test_init_0_update_spring_integration_like_the_paper():
    s = tc.sheet(3, 1)
    R.models.declare_mechanics_records(s)
    R.models.init_vertices().apply(s)
    assert set(s.fields(0)) >= {"m", "vx", "vy", "vz", "ax", "ay", "az"}
    R.models.init_edges().apply(s)
    s.field(0, "pz")[0] += 0.3
    spring = R.models.update_spring().compile(s)
    integrate = R.models.integration().compile(s)
    loop = R.Loop(s).add(spring).add(integrate)
    loop.run(50)
    assert loop.step == 50
    assert np.all(np.isfinite(s.field(0, "pz")))
    assert s.field(0, "pz")[0] < 0.3  # the spring pulls the displaced vertex back


def test_paper_style_rules_written_in_python_match_the_library():
    # update_spring and integration written with R, against the models' IR.
    e = R.var("e", type="Edge")
    vi, vj = R.self_[e.vi], R.self_[e.vj]
    d = [vj.px - vi.px, vj.py - vi.py, vj.pz - vi.pz]
    L = R.sqrt(d[0] * d[0] + d[1] * d[1] + d[2] * d[2])
    vL = ((vj.vx - vi.vx) * d[0] + (vj.vy - vi.vy) * d[1] + (vj.vz - vi.vz) * d[2]) / L
    f = e.k * (e.L0 - L) - e.mu * vL
    update_spring = R.Transformation(
        "update_spring",
        n=1,
        p=0,
        rules=[R.rule([e], [e + {"vL": vL, "fx": f * (d[0] / L), "fy": f * (d[1] / L), "fz": f * (d[2] / L)}])],
    )
    v = R.var("vi", type="Vertex")
    forces = R.cofacesfold(
        v,
        init={"fx": 0.0, "fy": 0.0, "fz": 0.0},
        step=lambda acc, ve: {a: R.if_(R.cell(v) == ve.vi, acc[a] - ve[a], acc[a] + ve[a]) for a in ("fx", "fy", "fz")},
    )
    dt = R.param("delta_t")
    integration = R.Transformation(
        "integration",
        n=0,
        p=1,
        parameters={"delta_t": 0.01},
        rules=[
            R.rule(
                [v],
                [
                    v
                    + {
                        "ax": forces.fx / v.m,
                        "vx": v.vx + dt * v.ax,
                        "px": v.px + dt * v.vx,
                        "ay": forces.fy / v.m,
                        "vy": v.vy + dt * v.ay,
                        "py": v.py + dt * v.vy,
                        "az": forces.fz / v.m,
                        "vz": v.vz + dt * v.az,
                        "pz": v.pz + dt * v.vz,
                    }
                ],
            )
        ],
    )

    def prepared():
        s = tc.sheet(2, 2)
        R.models.declare_mechanics_records(s)
        R.models.init_vertices().apply(s)
        R.models.init_edges().apply(s)
        s.field(0, "px")[3] += 0.2
        return s

    a, b = prepared(), prepared()
    ours = R.Loop(a).add(update_spring).add(integration)
    library = R.Loop(b).add(R.models.update_spring()).add(R.models.integration())
    ours.run(40)
    library.run(40)
    for name in ("px", "py", "pz", "vx"):
        assert np.array_equal(a.field(0, name), b.field(0, name)), name


def test_python_function_right_hand_side_and_guard():
    line = tc.line(6)
    u = line.add_field(0, "u", "float64")
    u[:] = [0, 1, 2, 3, 4, 5]
    calls = []

    def swap(complex, cells):
        calls.append(list(cells))
        x, y = (complex.get_value(0, int(c), "u") for c in cells)
        return [{"u": y, "tag": "'swapped"}, {"u": x}]

    t = R.Transformation(
        "swap",
        n=0,
        p=1,
        rules=[
            R.rule(
                [R.var("x"), R.var("y")],
                swap,
                guard=lambda complex, cells: (
                    complex.get_value(0, int(cells[0]), "u") < complex.get_value(0, int(cells[1]), "u")
                ),
            )
        ],
    )
    r = t.apply(line, seed=3)
    assert r.applied[0] == len(calls) >= 2
    assert sorted(u) == [0, 1, 2, 3, 4, 5]
    assert sum(1 for c in range(6) if line.record(0, c).get("tag") == tc.Symbol("swapped")) == len(calls)


def test_strategies_seeds_threads():
    def board():
        g = tc.line(40)
        v = g.add_field(0, "value", "symbol")
        v[:] = g.symbol("a")
        return g

    pairs = R.Transformation("pairs", n=0, rules=[R.rule(["'a", "'a"], ["'b", "'b"])])
    results = []
    for threads in (1, 2):
        g = board()
        pairs.apply(g, seed=7, threads=threads)
        results.append(g.field(0, "value").copy())
    assert np.array_equal(results[0], results[1])
    g = board()
    r = pairs.apply(g, 5, strategy="sequential", seed=1)
    assert r.applied == [5]
    assert np.count_nonzero(g.field(0, "value") == g.symbol("b")) == 10
    decay = R.Transformation("decay", n=0, rules=[R.rule(["'a"], ["'b"], rate=2.0)])
    g = board()
    r = decay.apply(g, 1000, strategy="gillespie", seed=4, until_fixpoint=True)
    assert r.fixpoint and r.applied == [40] and r.steps == 41
    assert 0.5 < r.time < 5  # E[T] = sum 1/(2 i) = 2.14
    with pytest.raises(ValueError, match="unknown strategy"):
        decay.apply(g, strategy="random")


def test_repetition_and_matches():
    line = tc.line(7)
    v = line.add_field(0, "value", "symbol")
    for i, s in enumerate("abbbcac"):
        v[i] = line.symbol(s)
    t = R.Transformation("run", n=0, rules=[R.rule(["'a", R.plus(R.sym("b")), "'c"], ["'x", "'y", "'z"])])
    compiled = t.compile(line)
    assert [list(m) for m in compiled.matches(line)] == [[0, 1, 2, 3, 4]]
    compiled.apply(line)
    assert [line.symbol_name(int(i)) for i in v] == list("xyyyzac")


def test_rule_errors_name_the_rule_and_element():
    line = tc.line(4)
    line.add_field(0, "u", "float64")
    x = R.var("x")
    with pytest.raises(ValueError, match="rule 'r': the right-hand side has 1 values for a pattern of 2"):
        R.Transformation("t", n=0, rules=[R.rule([x, R.var("y")], [x], name="r")]).compile(line)
    with pytest.raises(KeyError, match="'w'"):
        R.Transformation("t", n=0, rules=[R.rule([x], [x + {"u": x.w}])]).compile(line)
    with pytest.raises(KeyError, match="unknown parameter 'dt'"):
        R.Transformation("t", n=0, rules=[R.rule([x], [x + {"u": R.param("dt")}])]).compile(line)
    with pytest.raises(tc.FieldTypeError, match="arithmetic on a float64 and a bool"):
        R.Transformation("t", n=0, rules=[R.rule([x], [x + {"u": x.u + (x.u > 1.0)}])]).compile(line)
    with pytest.raises(ValueError, match="facesfold over 0-cells"):
        f = R.facesfold(x, init={"s": 0.0}, step=lambda acc, item: {"s": acc.s + 1.0})
        R.Transformation("t", n=0, rules=[R.rule([x], [x + {"u": f.s}])]).compile(line)
    with pytest.raises(ValueError, match="p = 0 is invalid for n = 0"):
        R.Transformation("t", n=0, p=0, rules=[R.rule([x], [x])]).compile(line)
    with pytest.raises(TypeError, match="no truth value"):
        R.if_(x.u > 0 and x.u < 1, 1.0, 0.0)
    with pytest.raises(TypeError, match="not a pattern element"):
        R.rule(["cell"], ["'b"])


def test_progress_and_ctrl_c():
    from tqdm import tqdm

    line = tc.line(10)
    line.add_field(0, "u", "float64")[:] = 1.0
    t = R.models.diffusion(0, 1).compile(line)
    seen = []
    t.apply(line, 250, progress=seen.append, every=100)
    assert seen == [100, 100, 50]
    with tqdm(total=120, file=io.StringIO()) as bar:
        t.apply(line, 120, progress=bar.update, every=50)
        assert bar.n == 120

    def interrupt(n):
        signal.raise_signal(signal.SIGINT)

    with pytest.raises(KeyboardInterrupt):
        t.apply(line, 10**6, progress=interrupt, every=100)
    assert t.apply(line, 3).steps == 3  # still usable


def test_loop_runs_python_actions_with_their_periods_on_the_engines_loop():
    s = tc.line(4)
    u = s.add_field(0, "u", "float64", default=0.0)
    x = R.var("x")
    bump = R.Transformation("bump", n=0, rules=[R.rule([x], [x + {"u": x.u + 1.0}])])
    seen = []
    ticks = []
    loop = R.Loop(s).add(bump, period=2).add(lambda c, step: seen.append((c is s, step)))
    assert loop.run(5, progress=ticks.append) == [3 * s.count(0), 0]
    assert seen == [(True, k) for k in range(5)] and ticks == [1] * 5
    assert loop.step == 5 and loop.time == 0.0
    assert np.all(u == 3.0)
    assert loop.run(1) == [0, 0] and seen[-1] == (True, 5)


def test_an_exception_in_a_loop_action_stops_the_run():
    s = tc.line(3)

    def fail(c, step):
        if step == 2:
            raise RuntimeError("stop here")

    loop = R.Loop(s).add(fail)
    with pytest.raises(RuntimeError, match="stop here"):
        loop.run(10)
    assert loop.step == 2


def test_strategies_and_integrators_are_the_engines():
    assert R.STRATEGIES == ("maximal_parallel", "sequential", "gillespie")
    assert list(tc.INTEGRATORS) == [
        "paper_euler",
        "euler",
        "symplectic_euler",
        "verlet",
        "rk4",
        "implicit_euler",
        "dopri5",
    ]
    assert tc.INTEGRATORS["rk4"] == 4 and tc.INTEGRATORS["dopri5"] == 5
