"""The scenes: the sheet that folds (FoldScene), the flagship end to end (TubeScene):
fold, surgery, mechanics on the tube, a token round it; and a growing tissue
(GrowthScene): a row of cells that grow and divide."""

from __future__ import annotations

import os
import sys
import time
import warnings
from typing import Any, Callable

from . import _core
from .complex import Complex
from .dynamics import Mechanics, _fold_options, _integrator_options

__all__ = ["FoldScene", "GrowthScene", "TubeScene"]


class _StepBar:
    """The progress of a long run: its phase, the gap still to close and the steps per
    second, on a tqdm bar when tqdm is installed, else on one line of stderr."""

    def __init__(self) -> None:
        self._steps = 0
        self._phase = ""
        self._start = time.monotonic()
        try:
            from tqdm.auto import tqdm  # type: ignore[import-untyped]
        except ImportError:
            self._bar: Any = None
        else:
            self._bar = tqdm(
                unit="step", dynamic_ncols=True, bar_format="{desc}step {n_fmt} [{elapsed}, {rate_fmt}{postfix}]"
            )

    def show(self, phase: str, steps: int, gap: float) -> None:
        what = f"gap {gap:.3g} a" if phase == "folding" else ""
        if self._bar is not None:
            self._bar.set_description(phase, refresh=False)
            self._bar.set_postfix_str(what, refresh=False)
            self._bar.update(steps - self._steps)
            if phase != self._phase:  # every phase shows, however fast it passes (tqdm throttles updates)
                self._bar.refresh()
        else:
            rate = steps / max(time.monotonic() - self._start, 1e-9)
            sys.stderr.write(f"\r{phase}: {what + ', ' if what else ''}step {steps}, {rate:.0f} steps/s   ")
            sys.stderr.flush()
        self._phase = phase
        self._steps = steps

    def close(self) -> None:
        if self._bar is not None:
            self._bar.close()
        else:
            sys.stderr.write("\n")


class FoldScene:
    """The flagship scene: a sheet of ``nx x ny`` cubes (or, ``dimension=2``, a row of
    ``nx`` Odell squares) curls by apical contraction until its ends meet.

    The target geometry closes the sheet exactly into a ring; rest lengths ramp from
    the flat ones to the target ones over ``ramp_time``. ``epsilon`` (in units of
    ``a``) is the closure threshold on :attr:`gap`. ``precision="float32"`` runs the
    mechanics in single precision (explicit integrators; see :class:`Mechanics`).
    """

    def __init__(
        self,
        nx: int = 20,
        ny: int = 2,
        *,
        dimension: int = 3,
        a: float = 1.0,
        k: float = 10.0,
        mu: float = 2.0,
        m: float = 1.0,
        ramp_time: float = 50.0,
        epsilon: float = 0.05,
        drag: float = 0.0,
        integrator: str = "paper_euler",
        dt: float = 0.01,
        threads: int = 0,
        precision: str = "float64",
        **integrator_options: Any,
    ):
        o = _fold_options(
            nx, ny, dimension, a, k, mu, m, ramp_time, epsilon, drag, integrator, dt, threads, integrator_options
        )
        o.precision = str(precision)
        self._f = _core.FoldScene(o)
        self._complex = Complex(self._f.complex)
        self._mechanics = Mechanics._wrap(self._f.mechanics, self._complex)

    @property
    def complex(self) -> Complex:
        return self._complex

    @property
    def mechanics(self) -> Mechanics:
        return self._mechanics

    @property
    def gap(self) -> float:
        """The largest distance between corresponding vertices of the two end faces."""
        return self._f.gap()

    @property
    def closed(self) -> bool:
        return self._f.closed()

    def run_until_closed(
        self, max_steps: int = 1_000_000, *, progress: Callable[[int], Any] | None = None, every: int = 100
    ) -> int | None:
        """Step until the gap is below epsilon a; returns the closure step, or None."""
        step = self._f.run_until_closed(int(max_steps), progress, int(every))
        return None if step < 0 else step

    def run(self, steps: int | None = None, **kwargs: Any) -> int:
        """As :meth:`Mechanics.run`."""
        return self._mechanics.run(steps, **kwargs)


class TubeScene:
    """A sheet of ``nx x ny`` cubes (``dimension=2``: a row of ``nx`` Odell squares)
    folds by apical contraction; the paper's surgery patch, tried every
    ``check_every`` steps, merges the facing end faces once all their vertex pairs
    are closer than ``epsilon * a``, so the sheet becomes a closed tube (a ring);
    the mechanics goes on for ``settle_steps``; then the paper's token runs
    ``laps`` times round row ``j = 0`` of the tube, across the former seam.

    ``run()`` returns the summary as a dict: ``closure_step`` (-1: not closed),
    ``closure_time``, ``merged_pairs``, ``merges`` (one dict per firing of the
    surgery: ``step``, ``time``, ``pairs``, ``gap``, ``before``/``after`` energies —
    dicts with ``energy``, ``kinetic``, ``potential``, ``seam_potential``,
    ``seam_kinetic`` — and ``elsewhere``), ``counts_before``/``counts_after``
    (tuples), ``betti_before``/``betti_after``, ``valid_after``,
    ``max_energy_rise_after``, ``energy_settled``, ``token_start``, ``token_steps``,
    ``token_laps``, ``seam_crossings``, ``token_turns``, ``tube`` (the result is
    the closed tube: every pair of end cells merged, valid, the tube's Betti numbers
    and cell counts) and ``problem`` (why not, else ``""``), ``surgery_checks``
    (tries of the surgery) and ``reach_checks`` (steps checked for an end vertex
    within epsilon of its partner: the surgery is tried only after those where one
    is), ``seconds`` (fold with the surgery, after) and ``text`` (the summary as the
    CLI prints it).

    Only the two end boundaries may merge: their (D-1)-cells carry the symbol field
    ``end`` (``'start`` at x = 0, ``'finish`` at x = nx a), and the surgery is
    :meth:`topocoll.rules.models.surgery` with ``ends=("end", "start", "finish")``.
    ``precision="float32"`` runs the mechanics in single precision (explicit
    integrators; see :class:`Mechanics`).
    """

    def __init__(
        self,
        nx: int = 20,
        ny: int = 2,
        *,
        dimension: int = 3,
        a: float = 1.0,
        k: float = 10.0,
        mu: float = 2.0,
        m: float = 1.0,
        ramp_time: float = 50.0,
        epsilon: float = 0.05,
        drag: float = 0.0,
        integrator: str = "paper_euler",
        dt: float = 0.01,
        threads: int = 0,
        precision: str = "float64",
        max_fold_steps: int = 1_000_000,
        check_every: int = 1,
        settle_steps: int = 1000,
        laps: int = 1,
        mechanics_per_token_step: int = 1,
        **integrator_options: Any,
    ):
        o = _core.TubeOptions()
        o.fold = _fold_options(
            nx, ny, dimension, a, k, mu, m, ramp_time, epsilon, drag, integrator, dt, threads, integrator_options
        )
        o.fold.precision = str(precision)
        o.max_fold_steps, o.check_every = int(max_fold_steps), int(check_every)
        o.settle_steps, o.laps = int(settle_steps), int(laps)
        o.mechanics_per_token_step = int(mechanics_per_token_step)
        self._s = _core.TubeScene(o)
        self._complex = Complex(self._s.complex)
        self._mechanics = Mechanics._wrap(self._s.mechanics, self._complex)

    @property
    def complex(self) -> Complex:
        """The sheet, then the tube (its topology changes at the surgery)."""
        return self._complex

    @property
    def mechanics(self) -> Mechanics:
        return self._mechanics

    @property
    def gap(self) -> float:
        """The gap still to close, in units of ``a``: the largest distance between an end
        vertex not merged yet and its partner at the other end (0 once closed)."""
        return float(self._s.gap)

    def run(
        self,
        frame: Callable[[str, int, float], Any] | None = None,
        every: int = 100,
        *,
        progress: bool = False,
    ) -> dict[str, Any]:
        """Runs the scene once. ``frame(phase, step, time)`` is called every ``every``
        mechanics steps while folding and settling, right after each firing of the
        surgery (phase ``"closed"``), after every move of the token, and at the end;
        phases are ``"folding"``, ``"closed"``, ``"settling"``, ``"token"``. Ctrl-C
        stops the run at the next frame (KeyboardInterrupt).

        ``progress=True`` shows the phase, the gap still to close and the steps per
        second (a tqdm bar when tqdm is installed, else a line on stderr), updated at
        the frames. A run whose result is not the closed tube (``summary["tube"]``
        false; ``summary["problem"]`` says why) warns with a ``RuntimeWarning``."""
        bar = _StepBar() if progress else None

        def on_frame(phase: str, step: int, t: float) -> None:
            if bar is not None:
                bar.show(phase, step, self.gap)
            if frame is not None:
                frame(phase, step, t)

        try:
            summary = dict(self._s.run(on_frame if frame is not None or bar is not None else None, int(every)))
        finally:
            if bar is not None:
                bar.close()
        if not summary["tube"]:
            warnings.warn(f"TubeScene: not a tube: {summary['problem']}", RuntimeWarning, stacklevel=2)
        return summary


class GrowthScene:
    """A growing tissue: a row of Odell square cells (a 2D epithelium one cell thick),
    from ``initial_cells`` cells, whose cells grow and divide under the mass-spring
    mechanics.

    Each cell draws a growth rate in ``growth_rate * (1 +- rate_spread)`` at its birth
    (from ``seed``); its apical and basal edges (edge field ``grows``) have rest
    lengths ``L0`` (edge field, float64) growing as ``dL0/dt = rate * L0``, and its
    mass (face field ``mass``) grows alike. Every ``divide_every`` steps the
    :meth:`Models.quad_division` patch cuts every cell whose area exceeds
    ``division_area * a**2`` across its growing edges, all at once; a division halves
    the mass and the cut edges' rest lengths, so it conserves the tissue's mass. The
    vertex masses ``m`` are the cells' masses shared among their corners.

    The row stays a row of quads: ``F`` cells, ``3F + 1`` edges, ``2F + 2`` vertices.
    Grown to 10^5 cells it buckles in its plane (the mechanics has no contact: the row
    may cross itself); see docs/scene.md.
    """

    def __init__(
        self,
        initial_cells: int = 1,
        *,
        a: float = 1.0,
        k: float = 10.0,
        mu: float = 2.0,
        cell_mass: float = 1.0,
        growth_rate: float = 0.05,
        rate_spread: float = 0.2,
        division_area: float = 2.0,
        grow_every: int = 10,
        divide_every: int = 50,
        drag: float = 0.0,
        integrator: str = "paper_euler",
        dt: float = 0.01,
        seed: int = 0,
        threads: int = 0,
        **integrator_options: Any,
    ):
        o = _core.GrowthOptions()
        o.initial_cells = int(initial_cells)
        o.a, o.k, o.mu, o.cell_mass = float(a), float(k), float(mu), float(cell_mass)
        o.growth_rate, o.rate_spread = float(growth_rate), float(rate_spread)
        o.division_area = float(division_area)
        o.grow_every, o.divide_every = int(grow_every), int(divide_every)
        o.drag = float(drag)
        o.integrator = _integrator_options(integrator, dt, **integrator_options)
        o.seed, o.threads = int(seed), int(threads)
        self._s = _core.GrowthScene(o)
        self._complex = Complex(self._s.complex)
        self._mechanics = Mechanics._wrap(self._s.mechanics, self._complex)

    @property
    def complex(self) -> Complex:
        """The tissue (its topology changes at every division)."""
        return self._complex

    @property
    def mechanics(self) -> Mechanics:
        return self._mechanics

    @property
    def cells(self) -> int:
        """The number of cells (2-cells)."""
        return int(self._s.cells)

    @property
    def mass(self) -> float:
        """The tissue's mass: the sum of the cells' masses."""
        return float(self._s.mass)

    @property
    def stats(self) -> dict[str, Any]:
        """``divisions``, ``division_batches`` (tries that divided), ``division_tries``,
        ``mass_before_division`` (the mass right before the last batch), and the
        seconds spent in the mechanics, the growth updates and the divisions."""
        return dict(self._s.stats)

    def step(self) -> int:
        """One mechanics step, then the growth and the division when due; returns the
        cells divided."""
        return int(self._s.step())

    def run(
        self,
        cells: int | None = None,
        *,
        max_steps: int | None = None,
        progress: Callable[[int], Any] | None = None,
        every: int = 100,
        series: str | os.PathLike[str] | None = None,
        frame_every: int = 500,
    ) -> int:
        """Steps until the tissue has at least ``cells`` cells, or ``max_steps`` steps
        were taken (give one or both); returns the steps taken.

        ``progress(n)`` is called after every division and every ``every`` steps with
        the cells gained since its last call, so ``progress=tqdm(total=cells).update``
        drives a bar. ``series``: an HDF5 time series (with its ``.xdmf`` sidecar for
        ParaView) written every ``frame_every`` steps and at the end. Ctrl-C stops the
        run at the next progress call (KeyboardInterrupt); the series keeps the frames written."""
        if cells is None and max_steps is None:
            raise ValueError("GrowthScene.run: give cells or max_steps (or both)")
        last = [self.cells]

        def report(now: int, _step: int) -> None:
            if progress is not None and now != last[0]:
                progress(now - last[0])
                last[0] = now

        return int(
            self._s.run(
                int(cells or 0),
                int(max_steps or 0),
                report,
                int(every),
                os.fspath(series) if series is not None else "",
                int(frame_every),
            )
        )
