import io
import signal

import numpy as np
import pytest
import topocoll as tc


def test_fold_scene_closes_and_reports():
    f = tc.FoldScene()
    assert f.complex.counts == (126, 267, 182, 40)
    assert f.gap == pytest.approx(20.0)
    step = f.run_until_closed()
    assert 7000 < step < 9000
    assert f.closed and f.gap < 0.05
    assert f.mechanics.time == pytest.approx(0.01 * step)
    d = f.mechanics.diagnostics()
    assert set(d) == {"step", "time", "kinetic", "potential", "energy", "momentum", "angular_momentum"}
    assert max(abs(p) for p in d["momentum"]) < 1e-10


def test_positions_are_live_numpy_views():
    f = tc.FoldScene(nx=6, ny=1)
    pz = f.complex.field(0, "pz")
    vz = f.complex.field(0, "vz")
    assert pz.dtype == np.float64 and pz.shape == (28,)
    before = pz.copy()
    f.run(200)
    assert not np.array_equal(pz, before)  # the view sees the run
    assert np.any(vz != 0)


def test_progress_callback_counts_steps_and_works_with_tqdm():
    from tqdm import tqdm

    m = tc.Mechanics(tc.sheet(3, 2), "verlet", 0.01, rest=1.0)
    seen = []
    assert m.run(250, progress=seen.append, every=100) == 250
    assert seen == [100, 100, 50]
    with tqdm(total=120, file=io.StringIO()) as bar:
        m.run(120, progress=bar.update, every=25)
        assert bar.n == 120
    assert m.steps == 370


def test_an_exception_in_the_callback_stops_the_run():
    m = tc.Mechanics(tc.sheet(2, 1), "rk4", 0.01, rest=1.0)

    def fail(n):
        raise RuntimeError("stop here")

    with pytest.raises(RuntimeError, match="stop here"):
        m.run(1000, progress=fail, every=10)
    assert m.steps == 10


def test_ctrl_c_interrupts_a_long_run():
    m = tc.Mechanics(tc.sheet(2, 1), "euler", 0.01, rest=1.0)

    def interrupt(n):
        if m.steps >= 300:
            signal.raise_signal(signal.SIGINT)

    with pytest.raises(KeyboardInterrupt):
        m.run(10**9, progress=interrupt, every=100)
    assert m.steps == 300
    m.run(5)  # still usable
    assert m.steps == 305


def test_run_until_a_time_or_a_condition():
    m = tc.Mechanics(tc.sheet(2, 1), "dopri5", 0.01, rest=1.0, ramp_time=0.0)
    m.complex.field(0, "pz")[0] += 0.1
    m.run(until=2.0)
    assert m.time == pytest.approx(2.0)
    m2 = tc.Mechanics(tc.sheet(2, 1), "symplectic_euler", 0.01, rest=1.0)
    m2.complex.field(0, "pz")[0] += 0.1
    taken = m2.run(10_000, stop=lambda: m2.time >= 0.5)
    assert taken == 50


def test_every_integrator_by_name():
    for name, _order in tc.INTEGRATORS.items():
        f = tc.FoldScene(nx=8, ny=1, integrator=name)
        f.run(50)
        assert f.mechanics.steps == 50
        assert np.all(np.isfinite(f.complex.field(0, "px")))


def test_bad_parameters():
    c = tc.sheet(2, 1)
    with pytest.raises(ValueError, match="integrator"):
        tc.Mechanics(c, "leapfrog")
    with pytest.raises(ValueError, match="dt"):
        tc.Mechanics(c, "euler", dt=0.0)
    with pytest.raises(ValueError, match="mass"):
        tc.Mechanics(c, mass=-1.0)
    with pytest.raises(ValueError):
        tc.Mechanics(c, k=float("nan"))
    with pytest.raises(ValueError):
        tc.FoldScene(nx=2)
    with pytest.raises(ValueError, match="steps"):
        tc.Mechanics(c).run(-3)
    with pytest.raises(KeyError):
        tc.Mechanics(c, rest="no_such_field")


def test_non_finite_values_stop_with_a_clear_error():
    c = tc.sheet(1, 1)
    m = tc.Mechanics(c, "euler", 0.01, k=1e6, mu=1.0, rest=1.0)
    c.field(0, "px")[0] += 0.1
    with pytest.raises(FloatingPointError, match=r"step \d+ .*vertex \d+"):
        m.run(100_000)


def test_threads_do_not_change_results():
    out = []
    for threads in (1, 2):
        f = tc.FoldScene(nx=80, ny=80, integrator="symplectic_euler", threads=threads)
        f.run(3)
        out.append(f.complex.field(0, "pz").copy())
    assert np.array_equal(out[0], out[1])


def test_float32_precision_per_scene():
    out = {}
    for precision in ("float64", "float32"):
        for threads in (1, 2):
            f = tc.FoldScene(nx=30, ny=4, integrator="rk4", precision=precision, threads=threads)
            f.run(200)
            out[precision, threads] = f.complex.field(0, "pz").copy()
    assert f.complex.field(0, "pz").dtype == np.float64  # the fields stay float64
    assert np.array_equal(out["float32", 1], out["float32", 2])
    single = out["float32", 1]
    assert np.array_equal(single.astype(np.float32).astype(np.float64), single)
    assert 0 < np.abs(single - out["float64", 1]).max() < 1e-4
    with pytest.raises(ValueError, match="float32 is for the explicit integrators"):
        tc.Mechanics(tc.sheet(2, 2), "implicit_euler", precision="float32")
    with pytest.raises(ValueError, match="unknown precision 'half'"):
        tc.Mechanics(tc.sheet(2, 2), "rk4", precision="half")


def test_a_trajectory_with_the_time_series_writer(tmp_path):
    f = tc.FoldScene(nx=6, ny=1)
    with tc.TimeSeriesWriter(tmp_path / "run.h5") as series:
        series.write(f.complex, 0.0)
        f.run(300, progress=lambda n: series.write(f.complex, f.mechanics.time), every=100)
    assert series.frames == 4
