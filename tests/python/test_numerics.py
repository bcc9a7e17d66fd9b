"""Numerics that fail loudly: hard cases for every integrator. A run either stays
finite or stops with FloatingPointError naming the step, the vertex and the field,
and the stability table's dt; it never writes NaN into the state."""

from __future__ import annotations

import math

import numpy as np
import pytest
import topocoll as tc

EXPLICIT = ["paper_euler", "euler", "symplectic_euler", "verlet", "rk4"]
ALL = [*EXPLICIT, "implicit_euler", "dopri5"]


def shaken_sheet(seed: int = 0) -> tc.Complex:
    c = tc.sheet(3, 2)
    rng = np.random.default_rng(seed)
    for name in ("px", "py", "pz"):
        c.field(0, name)[:] += rng.normal(0, 0.05, c.count(0))
    return c


def run_checked(m: tc.Mechanics, steps: int) -> bool:
    """True if the run stayed finite, False if it stopped as it must; the state is
    finite in both cases."""
    try:
        m.run(steps)
        stopped = False
    except FloatingPointError as e:
        text = str(e)
        assert "step " in text and "vertex " in text and "not finite" in text
        assert "stability table" in text
        stopped = True
    c = m.complex
    finite = all(np.isfinite(c.field(0, f)).all() for f in ("px", "py", "pz", "vx", "vy", "vz") if f in c.fields(0))
    assert finite or stopped
    return not stopped


def test_the_table_is_exact_for_one_spring_between_two_masses() -> None:
    # omega = sqrt(2k/m): Gershgorin's bound is the eigenvalue here.
    line = tc.line(2)
    m = tc.Mechanics(line, "verlet", 0.01, k=100.0, mu=0.0, rest=1.0)
    omega, zeta = m.stiffest_mode()
    assert omega == pytest.approx(math.sqrt(200)) and zeta == 0
    limit = m.stable_dt()
    assert limit == pytest.approx(2 / math.sqrt(200))
    for integrator in ("verlet", "symplectic_euler"):
        for factor, bounded in ((0.98, True), (1.02, False)):
            c = tc.line(2)
            c.field(0, "px")[1] = 1.1
            mech = tc.Mechanics(c, integrator, factor * limit, k=100.0, mu=0.0, rest=1.0)
            assert run_checked(mech, 20_000) is bounded, (integrator, factor)


def test_the_table_per_integrator() -> None:
    def limit(integrator: str, mu: float) -> float:
        return tc.Mechanics(tc.line(2), integrator, 0.01, k=100.0, mu=mu, rest=1.0).stable_dt()

    omega = math.sqrt(200)
    assert limit("rk4", 0) == pytest.approx(2 * math.sqrt(2) / omega)
    assert limit("euler", 0) == 0 and limit("paper_euler", 0) == 0
    assert limit("euler", 3.0) == pytest.approx(3.0 / 100.0)  # 2 zeta / omega = mu / k
    assert math.isinf(limit("implicit_euler", 0)) and math.isinf(limit("dopri5", 0))


@pytest.mark.parametrize("k", [1.0, 1e4, 1e8])
@pytest.mark.parametrize("integrator", ["symplectic_euler", "verlet", "rk4", "implicit_euler"])
def test_stiffness_ratios_below_and_beyond_the_limit(k: float, integrator: str) -> None:
    probe = tc.Mechanics(shaken_sheet(), "verlet", 0.01, k=k, mu=0.0, rest=1.0)
    table = probe.stable_dt()  # verlet's: 2 / omega
    below = tc.Mechanics(shaken_sheet(), integrator, 0.5 * table, k=k, mu=0.0, rest=1.0)
    assert run_checked(below, 2000)
    beyond = tc.Mechanics(shaken_sheet(), integrator, 4 * table, k=k, mu=0.0, rest=1.0)
    assert run_checked(beyond, 2000) is (integrator == "implicit_euler")


@pytest.mark.parametrize("integrator", ALL)
@pytest.mark.parametrize("zeta", [0.0, 1.0, 10.0])  # the stiffest mode's damping ratio
def test_damping_from_none_to_beyond_critical(integrator: str, zeta: float) -> None:
    k = 100.0
    probe = tc.Mechanics(shaken_sheet(), "verlet", 0.01, k=k, mu=1.0, rest=1.0)
    omega, zeta_per_mu = probe.stiffest_mode()
    mu = zeta / zeta_per_mu  # zeta grows linearly with mu
    table = tc.Mechanics(shaken_sheet(), integrator, 0.01, k=k, mu=mu, rest=1.0).stable_dt()
    if table == 0:  # forward Euler undamped: unstable at any dt, and it must say so
        m = tc.Mechanics(shaken_sheet(), integrator, 1.0 / omega, k=k, mu=mu, rest=1.0)
        assert not run_checked(m, 20_000)
        return
    dt = 0.5 * min(table, 1.0 / omega)
    m = tc.Mechanics(shaken_sheet(), integrator, dt, k=k, mu=mu, rest=1.0)
    assert run_checked(m, 3000)
    beyond = 1.5 * table
    if math.isfinite(beyond):
        m = tc.Mechanics(shaken_sheet(), integrator, beyond, k=k, mu=mu, rest=1.0)
        run_checked(m, 3000)  # stops with the error or stays finite: never NaN in the state


@pytest.mark.parametrize("integrator", ALL)
def test_zero_length_springs_and_coincident_vertices(integrator: str) -> None:
    c = tc.sheet(2, 1)
    for name in ("px", "py", "pz"):
        c.field(0, name)[1] = c.field(0, name)[0]  # two vertices at one point
    m = tc.Mechanics(c, integrator, 0.001, k=10.0, mu=2.0, rest=0.0)
    run_checked(m, 500)
    assert c.is_valid()


@pytest.mark.parametrize("integrator", ALL)
def test_a_sheet_crushed_to_a_plane(integrator: str) -> None:
    c = tc.sheet(4, 2)
    c.field(0, "pz")[:] = 0.0
    m = tc.Mechanics(c, integrator, 0.001, k=10.0, mu=2.0, rest=1.0)
    run_checked(m, 500)


@pytest.mark.parametrize("integrator", ["symplectic_euler", "verlet"])
def test_a_million_undamped_steps_keep_the_energy_bounded(integrator: str) -> None:
    c = tc.line(2)
    c.field(0, "px")[1] = 1.1
    m = tc.Mechanics(c, integrator, 0.01, k=100.0, mu=0.0, rest=1.0)
    e0 = m.diagnostics()["energy"]
    worst = 0.0
    for _ in range(100):
        m.run(10_000)
        worst = max(worst, abs(m.diagnostics()["energy"] / e0 - 1))
    # Bounded, no drift: the error of a symplectic scheme oscillates with O(dt^p) amplitude.
    assert m.steps == 1_000_000
    assert worst < 0.1
