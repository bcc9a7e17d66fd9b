"""Mass-spring mechanics (Odell 1981, Nagpal 2001).

Every side edge and every face-diagonal fiber of a complex is a spring; every vertex
a mass. For a spring (i, j): ``L = |pj - pi|``, ``e = (pj - pi) / L``,
``f = k (L0 - L) - mu dL/dt``; the force on i is ``-f e`` and on j is ``+f e``.
The state is the vertex fields ``px, py, pz`` and ``vx, vy, vz`` themselves: numpy views
of them see the run as it goes. See docs/dynamics.md.

Runs release the GIL and call ``progress(n)`` every ``every`` steps with the number of
steps since the last call, so ``tqdm``'s ``bar.update`` works as it is; Ctrl-C stops a
run with ``KeyboardInterrupt`` at the next such point.
"""

from __future__ import annotations

import math
from typing import Any, Callable

import numpy as np

from . import _core
from .complex import Complex

#: The integrators, by name, with their nominal order of accuracy.
INTEGRATORS: dict[str, int] = {
    name: _core.integrator_order(_core.parse_integrator(name)) for name in _core.integrators()
}


def _integrator_options(
    integrator: str,
    dt: float,
    cg_tolerance: float | None = None,
    cg_max_iterations: int | None = None,
    rtol: float | None = None,
    atol: float | None = None,
    dt_min: float | None = None,
    dt_max: float | None = None,
    fixed_step: bool | None = None,
) -> Any:
    o = _core.IntegratorOptions()
    o.integrator = _core.parse_integrator(integrator)
    o.set_dt(float(dt))
    if cg_tolerance is not None:
        o.implicit_euler.cg_tolerance = float(cg_tolerance)
    if cg_max_iterations is not None:
        o.implicit_euler.cg_max_iterations = int(cg_max_iterations)
    adaptive = o.adaptive
    for name, value in (("rtol", rtol), ("atol", atol), ("dt_min", dt_min), ("dt_max", dt_max)):
        if value is not None:
            setattr(adaptive, name, float(value))
    if fixed_step is not None:
        adaptive.fixed_step = bool(fixed_step)
    o.adaptive = adaptive
    return o


def _run_arguments(steps: int | None, until: float | None) -> tuple[int, float]:
    if steps is not None and (int(steps) != steps or steps < 0):
        raise ValueError(f"steps = {steps} must be a non-negative integer")
    if until is not None and not math.isfinite(until):
        raise ValueError(f"until = {until} must be a finite time")
    if steps is None and until is None:
        raise ValueError("run needs steps=..., until=... or both")
    return (2**62 if steps is None else int(steps)), (math.inf if until is None else float(until))


class Mechanics:
    """Mass-spring mechanics on a complex.

    Parameters
    ----------
    complex : Complex
        Its vertices need positions (``px, py[, pz]``); velocities ``vx, vy[, vz]``
        are added (zero) if missing, and accelerations ``ax, ...`` for
        ``paper_euler`` and ``verlet``.
    integrator : str
        One of :data:`INTEGRATORS`.
    dt : float
        Time step (the first one for ``dopri5``).
    k, mu : float
        Stiffness and damping of every spring; ``k_diagonal``, ``mu_diagonal``
        override them for the face diagonals.
    diagonals : bool
        Whether the two diagonals of each quadrilateral 2-cell are springs.
    rest : float or str
        Rest length of the sides: a value, or the name of a float64 edge field.
        The diagonals rest at the diagonal of the isosceles trapezoid their face's
        sides span (exact for squares, rectangles, isosceles trapezoids).
    rest_end, ramp_time : float or str, float
        With ``ramp_time > 0`` rest lengths ramp linearly from ``rest`` to ``rest_end``.
    mass : float or str
        Uniform vertex mass, or the name of a float64 vertex field.
    drag : float
        Global viscous drag gamma (force ``-gamma v``), 0 by default.
    threads : int
        0 for every core. Results are bit-identical for any number.
    precision : str
        "float64" (default) or "float32": the precision of the state the explicit
        integrators advance (positions, velocities, accelerations, spring forces). A
        float32 state is kept by the Mechanics; the vertex fields stay float64 and
        receive it when ``step``/``run`` return and before each callback.
    cg_tolerance, cg_max_iterations : implicit_euler's solve.
    rtol, atol, dt_min, dt_max, fixed_step : dopri5's step control.
    """

    def __init__(
        self,
        complex: Complex,
        integrator: str = "paper_euler",
        dt: float = 0.01,
        *,
        k: float = 10.0,
        mu: float = 2.0,
        k_diagonal: float | None = None,
        mu_diagonal: float | None = None,
        diagonals: bool = True,
        rest: float | str = 1.0,
        rest_end: float | str | None = None,
        ramp_time: float = 0.0,
        mass: float | str = 1.0,
        drag: float = 0.0,
        threads: int = 0,
        precision: str = "float64",
        **integrator_options: Any,
    ):
        springs = _core.SpringModel()
        sides, diag = _core.SpringClass(), _core.SpringClass()
        sides.k, sides.mu = float(k), float(mu)
        diag.k = float(k if k_diagonal is None else k_diagonal)
        diag.mu = float(mu if mu_diagonal is None else mu_diagonal)
        springs.sides, springs.diagonals = sides, diag
        springs.with_diagonals = bool(diagonals)
        if isinstance(rest, str):
            springs.rest_start_field = rest
        else:
            springs.rest_start = float(rest)
        if isinstance(rest_end, str):
            springs.rest_end_field = rest_end
        elif rest_end is not None:
            springs.rest_end = float(rest_end)
        springs.ramp_time = float(ramp_time)
        if isinstance(mass, str):
            springs.mass_field = mass
        else:
            springs.mass = float(mass)
            springs.mass_field = "m"
        springs.drag = float(drag)
        options = _core.MechanicsOptions()
        options.springs = springs
        options.integrator = _integrator_options(integrator, dt, **integrator_options)
        options.threads = int(threads)
        options.precision = str(precision)
        self._complex = complex
        self._m = _core.Mechanics(complex._c, options)

    @classmethod
    def _wrap(cls, core: Any, complex: Complex) -> Mechanics:
        self = cls.__new__(cls)
        self._complex, self._m = complex, core
        return self

    @property
    def complex(self) -> Complex:
        return self._complex

    def step(self) -> None:
        """One step (dopri5: one accepted step). FloatingPointError names the step,
        vertex and field of the first non-finite value."""
        self._m.step()

    def run(
        self,
        steps: int | None = None,
        *,
        until: float | None = None,
        stop: Callable[[], bool] | None = None,
        progress: Callable[[int], Any] | None = None,
        every: int = 100,
    ) -> int:
        """Step ``steps`` times, or until time ``until``, or until ``stop()`` is true.

        ``progress(n)`` is called every ``every`` steps (and at the end) with the
        steps done since its last call: ``progress=bar.update`` drives a tqdm bar.
        Returns the steps taken.
        """
        max_steps, until_time = _run_arguments(steps, until)
        return self._m.run(max_steps, until_time, stop, progress, int(every))

    @property
    def steps(self) -> int:
        return self._m.steps

    @property
    def time(self) -> float:
        return self._m.time

    @property
    def last_dt(self) -> float:
        """The last step's size (dopri5 adapts it)."""
        return self._m.last_dt

    @property
    def springs(self) -> int:
        """Number of springs (sides and diagonals)."""
        return self._m.springs

    @property
    def solver_iterations(self) -> int:
        """Conjugate-gradient iterations so far (implicit_euler)."""
        return self._m.solver_iterations

    @property
    def rejected_steps(self) -> int:
        """Rejected steps so far (dopri5)."""
        return self._m.rejected_steps

    def diagnostics(self) -> dict[str, Any]:
        """``step, time, kinetic, potential, energy, momentum, angular_momentum``."""
        return self._m.diagnostics()

    def stiffest_mode(self) -> tuple[float, float]:
        """``(omega, zeta)``: a bound on the springs' highest angular frequency
        (Gershgorin's, over M^-1 K: omega^2 <= max of 2 sum(k) / m over the vertices) and
        that mode's damping ratio."""
        omega, zeta = self._m.stiffest_mode()
        return float(omega), float(zeta)

    def stable_dt(self) -> float:
        """The stability table's largest dt for this integrator at this stiffness
        (docs/dynamics.md): 2/omega (symplectic_euler, verlet), 2.83/omega (rk4),
        2 zeta/omega (euler, paper_euler: 0 undamped), ``inf`` (implicit_euler,
        dopri5). From a bound on omega, so on the safe side."""
        return float(self._m.stable_dt())

    def spring_arrays(self) -> dict[str, np.ndarray]:
        """Every spring once, as new arrays of shape (springs,): ``a``, ``b`` (int64,
        the two ends, a < b), ``rest_start``, ``rest_end``, ``k``, ``mu`` (float64)."""
        return self._m.spring_arrays()


def _fold_options(
    nx: int,
    ny: int,
    dimension: int,
    a: float,
    k: float,
    mu: float,
    m: float,
    ramp_time: float,
    epsilon: float,
    drag: float,
    integrator: str,
    dt: float,
    threads: int,
    integrator_options: dict[str, Any],
) -> Any:
    """The C++ FoldOptions of FoldScene's and TubeScene's keyword arguments."""
    o = _core.FoldOptions()
    o.dimension, o.nx, o.ny = int(dimension), int(nx), int(ny)
    o.a, o.k, o.mu, o.m = float(a), float(k), float(mu), float(m)
    o.ramp_time, o.epsilon, o.drag = float(ramp_time), float(epsilon), float(drag)
    o.integrator = _integrator_options(integrator, dt, **integrator_options)
    o.threads = int(threads)
    return o
