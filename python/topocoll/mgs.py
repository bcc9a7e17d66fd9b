"""MGS programs as text, compiled to the same plans as rules built in Python.

::

    import topocoll as tc
    program = tc.mgs.compile('''
        trans <3,2> token = {
          'back, 'token, 'cell => 'cell, 'back, 'token ;
          'back, 'token        => 'token, 'back
        };;
    ''')
    token = program.transformations["token"]     # a topocoll.rules.Transformation
    token.apply(tube, 10)

A program's transformations and patches are the usual objects of
:mod:`topocoll.rules` (compile, explain, apply, a :class:`~topocoll.rules.Loop`),
so rules written as text mix with rules built in Python. :meth:`Program.run` runs
the program's own phrases (``c := sheet(20, 2);; c := T[iter=10](c);;``), as
``topocoll run FILE.mgs`` does. Errors raise :class:`MGSSyntaxError` (a
``ValueError``) with ``file``, ``line``, ``column`` and ``message``.

The language is described in docs/language.md.
"""

from __future__ import annotations

import os
from collections.abc import Callable
from typing import Any

from . import _core
from ._transformation import _Built
from .complex import Complex
from .patches import _BuiltPatch

__all__ = ["MGSSyntaxError", "Program", "Run", "compile", "load"]

#: An error in an MGS program (a ValueError): ``file``, ``line``, ``column``
#: (1-based), ``message``; ``str()`` shows the line with a caret.
MGSSyntaxError = _core.MGSSyntaxError

#: ``progress(what, steps_done, steps_asked)``; ``steps_asked`` is -1 for a run to a fixpoint.
Progress = Callable[[str, int, int], Any]


class Run:
    """What :meth:`Program.run` leaves: the collections the program bound."""

    def __init__(self, runner: _core.MgsRunner):
        self._runner = runner

    @property
    def collections(self) -> dict[str, Complex]:
        """The globals that hold collections, by name, in the order they were bound
        (views of the run's collections, not copies)."""
        return {n: Complex(self._runner.collection(n)) for n in self._runner.collections()}

    def show(self, name: str) -> str:
        """The printed form of the global ``name`` ("" when unbound)."""
        return str(self._runner.show(name))


class Program:
    """An MGS program compiled to topocoll's rule and patch IR."""

    def __init__(self, core: _core.MgsProgram):
        self._p = core
        self.transformations: dict[str, _Built] = {t.name: _Built(t) for t in core.transformations()}
        """The ``trans`` declarations, by name, as :class:`topocoll.rules.Transformation`."""
        self.patches: dict[str, _BuiltPatch] = {p.name: _BuiltPatch(p) for p in core.patches()}
        """The ``patch`` declarations, by name, as :class:`topocoll.patches.Patch`."""

    @property
    def name(self) -> str:
        """The file the program came from ("<string>" for text)."""
        return str(self._p.name)

    @property
    def record_types(self) -> list[tuple[str, list[tuple[str, str]]]]:
        """``record`` and ``state`` types: (name, [(field, field type), ...])."""
        return list(self._p.record_types())

    @property
    def globals(self) -> dict[str, Any]:
        """The constant globals (``epsilon := 0.05;;``)."""
        return dict(self._p.globals())

    def describe(self) -> str:
        """The records, each transformation's rules and each patch's clauses and
        operations, as ``topocoll check`` prints them."""
        return str(self._p.describe())

    def run(
        self,
        *,
        threads: int = 0,
        seed: int = 0,
        progress: Progress | None = None,
        print: Callable[[str], Any] | None = None,
    ) -> Run:
        """Runs the program's phrases in order. ``progress(what, done, asked)`` is
        called every 100 steps of a long application; Ctrl-C stops the run there
        with ``KeyboardInterrupt``. ``print`` receives what ``print(...)`` writes
        (default: stdout). ``load("file")`` reads topocoll's HDF5 states, .obj and
        .off itself, and any other mesh file through :func:`topocoll.read_mesh`
        (meshio). Results do not depend on ``threads``."""
        runner = _core.MgsRunner(self._p, int(threads), int(seed), print, progress, _read_mesh_core)
        runner.run()
        return Run(runner)


def _read_mesh_core(path: str) -> _core.Complex:
    from .io import read_mesh

    return read_mesh(path)._c


def compile(text: str, name: str = "<string>") -> Program:
    """Parses, checks and lowers MGS ``text``; ``name`` names it in errors."""
    return Program(_core.mgs_compile(text, name))


def load(path: str | os.PathLike[str]) -> Program:
    """:func:`compile` of a file's contents (``OSError`` when it cannot be read)."""
    return Program(_core.mgs_load(os.fspath(path)))
