"""Memory bounded by the user: a patch step that would grow the complex past
max_cells or max_bytes raises MemoryError and leaves the complex as it was before
that step; the default cap is half the machine's memory."""

from __future__ import annotations

import pytest
import topocoll as tc
from topocoll import _core
from topocoll.rules import models


def test_sierpinski_stops_at_the_cap_with_the_complex_as_it_was() -> None:
    scheme = models.sierpinski()
    c = tc.triangle()
    scheme.refine(c, 1)  # declares the scheme's fields
    cap = 2000
    levels = 1
    with pytest.raises(MemoryError, match="past 2000 cells"):
        while True:
            before = c.counts
            for t in scheme.before:
                t.apply(c)
            before = c.counts
            scheme.edges.apply(c, max_cells=cap)
            before = c.counts
            scheme.faces.apply(c, max_cells=cap)
            for t in scheme.after:
                t.apply(c)
            levels += 1
    assert c.counts == before
    assert sum(before) <= cap
    assert c.is_valid()
    assert levels >= 4  # 3^k triangles: the cap is reached at the level where it is


def test_a_division_that_never_stops_stops_at_max_bytes() -> None:
    c = tc.sheet(2, 1)
    c.add_field(3, "divide", "bool", True)
    division = models.division("divide")
    limit = 40 * c.memory_bytes
    steps = 0
    with pytest.raises(MemoryError, match="max_bytes"):
        for _ in range(40):
            c.field(3, "divide")[:] = True  # every cell divides again: it never stops
            before = c.counts
            division.apply(c, max_bytes=limit)
            steps += 1
    assert c.counts == before
    assert c.is_valid()
    assert c.memory_bytes <= limit
    assert steps >= 3


def test_the_default_cap_is_half_the_machine() -> None:
    import os

    physical = os.sysconf("SC_PHYS_PAGES") * os.sysconf("SC_PAGE_SIZE")
    assert _core.default_max_bytes() == physical // 2


def test_caps_are_checked() -> None:
    c = tc.triangle()
    scheme = models.sierpinski()
    scheme.refine(c, 1)
    with pytest.raises(ValueError, match="max_cells"):
        scheme.edges.apply(c, max_cells=-1)
