"""Python threads sharing complexes: calls on one complex are serialized (its caller
lock), calls on distinct complexes run in parallel and give the results they give
alone. scripts/tsan.sh runs this file under ThreadSanitizer."""

from __future__ import annotations

import threading
from collections.abc import Callable

import numpy as np
import pytest
import topocoll as tc

DEATH = tc.rules.models.death(3)
DIFFUSION = tc.rules.models.diffusion(0, 1, "u")


def run_threads(targets: list[Callable[[], None]]) -> None:
    errors: list[BaseException] = []

    def guarded(target: Callable[[], None]) -> Callable[[], None]:
        def body() -> None:
            try:
                target()
            except BaseException as e:  # reported by the main thread
                errors.append(e)

        return body

    threads = [threading.Thread(target=guarded(t)) for t in targets]
    for t in threads:
        t.start()
    for t in threads:
        t.join()
    if errors:
        raise errors[0]


def sheet_with_fields(nx: int, ny: int) -> tc.Complex:
    c = tc.sheet(nx, ny)
    c.add_field(3, "dead", "bool", False)
    c.add_field(0, "u", "float64", 0.0)
    c.field(0, "u")[0] = 1.0
    return c


def kill_one(c: tc.Complex, cell: int) -> None:
    dead = c.field(3, "dead")
    dead[:] = False
    dead[cell] = True
    DEATH.apply(c)


def own_work(c: tc.Complex) -> None:
    """What each thread does on its own complex: mechanics, deaths, diffusion."""
    m = tc.Mechanics(c, "verlet", 0.002, rest=1.0)
    for i in range(6):
        m.run(5)
        kill_one(c, (7 * i) % c.count(3))
        DIFFUSION.apply(c, 3, parameters={"rate": 0.1})
        m = tc.Mechanics(c, "verlet", 0.002, rest=1.0)


def state_of(c: tc.Complex) -> tuple[tuple[int, ...], np.ndarray, np.ndarray]:
    return c.counts, c.points(), c.field(0, "u").copy()


def test_distinct_complexes_give_the_results_they_give_alone() -> None:
    alone = sheet_with_fields(6, 3)
    own_work(alone)
    expected = state_of(alone)
    complexes = [sheet_with_fields(6, 3) for _ in range(8)]
    run_threads([lambda c=c: own_work(c) for c in complexes])
    for c in complexes:
        assert c.is_valid()
        counts, positions, u = state_of(c)
        assert counts == expected[0]
        assert counts[3] == 6 * 3 - 6
        assert np.array_equal(positions, expected[1])
        assert np.array_equal(u, expected[2])


def test_one_complex_shared_by_readers_and_writers() -> None:
    c = sheet_with_fields(12, 4)
    mechanics = [tc.Mechanics(c, "verlet", 0.002, rest=1.0) for _ in range(2)]
    deaths = 10
    seen: list[tuple[int, ...]] = []

    def stepper(m: tc.Mechanics) -> Callable[[], None]:
        return lambda: [m.step() for _ in range(40)]

    def killer() -> None:
        for i in range(deaths):
            kill_one(c, i % c.count(3))

    def diffuser() -> None:
        for _ in range(20):
            DIFFUSION.apply(c, 2, parameters={"rate": 0.1})

    def reader() -> None:
        for _ in range(40):
            seen.append(c.counts)
            assert c.is_valid()
            assert np.isfinite(c.points()).all()
            c.csr("cofaces", 2)
            c.betti()

    run_threads([stepper(mechanics[0]), stepper(mechanics[1]), killer, diffuser, reader, reader, reader, reader])
    assert c.is_valid()
    assert c.count(3) == 48 - deaths
    # Readers saw whole steps: every count they read is one a death left.
    volumes = {n[3] for n in seen}
    assert volumes <= set(range(48 - deaths, 49))


def test_a_callback_may_use_the_complex_its_call_holds() -> None:
    c = sheet_with_fields(4, 2)
    counts: list[int] = []
    DIFFUSION.apply(c, 20, parameters={"rate": 0.1}, progress=lambda n: counts.append(c.count(0)), every=5)
    assert counts and set(counts) == {c.count(0)}


def test_python_guards_on_worker_threads_read_the_complex_their_call_holds() -> None:
    def swapped(threads: int) -> np.ndarray:
        line = tc.line(60)
        u = line.add_field(0, "u", "float64", 0.0)
        u[:] = (np.arange(60) * 37) % 60

        def value(complex: tc.Complex, cell: int) -> float:
            return float(complex.get_value(0, cell, "u"))

        swap = tc.rules.Transformation(
            "swap",
            n=0,
            p=1,
            rules=[
                tc.rules.rule(
                    [tc.rules.var("x"), tc.rules.var("y")],
                    lambda complex, cells: [{"u": value(complex, int(cells[1]))}, {"u": value(complex, int(cells[0]))}],
                    guard=lambda complex, cells: value(complex, int(cells[0])) > value(complex, int(cells[1])),
                )
            ],
        )
        swap.apply(line, 5, threads=threads, seed=11)
        return line.field(0, "u").copy()

    one = swapped(1)
    assert not np.array_equal(one, (np.arange(60) * 37) % 60)
    assert np.array_equal(swapped(2), one)


@pytest.mark.parametrize("threads", [2, 8])
def test_a_second_caller_waits_instead_of_failing(threads: int) -> None:
    c = sheet_with_fields(10, 10)
    m = tc.Mechanics(c, "rk4", 0.001, rest=1.0)
    run_threads([lambda: m.run(20) for _ in range(threads)])
    assert m.steps == 20 * threads


def test_a_with_block_holds_the_complex_across_calls() -> None:
    c = sheet_with_fields(6, 2)
    m = tc.Mechanics(c, "verlet", 0.002, rest=1.0)
    stepped = threading.Event()
    worker = threading.Thread(target=lambda: (m.run(3), stepped.set()))
    with c.lock(), c.lock():  # re-entrant
        worker.start()
        before = c.points()
        assert not stepped.wait(0.2)  # the worker waits for the block to end
        assert np.array_equal(c.points(), before)
    worker.join()
    assert stepped.is_set() and m.steps == 3


def test_a_lock_is_released_by_the_thread_that_took_it() -> None:
    c = tc.sheet(2, 1)
    held = c.lock()
    held.__enter__()
    errors: list[BaseException] = []

    def release_elsewhere() -> None:
        try:
            held.__exit__(None, None, None)
        except ValueError as e:
            errors.append(e)

    t = threading.Thread(target=release_elsewhere)
    t.start()
    t.join()
    assert "thread that took it" in str(errors[0])
    held.__exit__(None, None, None)
    with pytest.raises(ValueError, match="already held"):
        with held, held:
            pass
