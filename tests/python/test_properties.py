"""Property-based tests of the Python API under bad input (Hypothesis).

Random sequences of calls on a complex (api_ops.OPERATIONS: builders, fields of every
dtype written through the API and through numpy views, records, Cells across edits,
sews, patches, subdivisions, random rules applied with random options, saves and
loads). Invariants: every call returns or raises a documented exception; the complex
is valid after every mutation; a failed call changes nothing; results do not depend
on the thread count; a save loads back exactly.

Runs are derandomized (the same examples on every run, no database): CI's profile
"ci" takes well under a minute; ``TOPOCOLL_HYPOTHESIS=long`` runs many more, with
fresh random examples.
"""

from __future__ import annotations

import os
import shutil
import tempfile
from typing import Any

import api_ops
import pytest
import topocoll as tc
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st
from hypothesis.stateful import RuleBasedStateMachine, initialize, invariant, rule

settings.register_profile(
    "ci",
    derandomize=True,
    database=None,
    deadline=None,
    max_examples=300,
    stateful_step_count=25,
    suppress_health_check=[HealthCheck.too_slow, HealthCheck.data_too_large],
)
settings.register_profile(
    "long",
    derandomize=False,
    database=None,
    deadline=None,
    max_examples=2000,
    stateful_step_count=50,
    suppress_health_check=[HealthCheck.too_slow, HealthCheck.data_too_large],
)
PROFILE = settings.get_profile(os.environ.get("TOPOCOLL_HYPOTHESIS", "ci"))


class Draws(api_ops.Chooser):
    """The choices of api_ops, drawn by Hypothesis (so that it shrinks them)."""

    def __init__(self, data: st.DataObject):
        self.data = data

    def integer(self, lo: int, hi: int) -> int:
        return self.data.draw(st.integers(lo, hi))


STARTS = (
    lambda: tc.sheet(2, 1),
    lambda: tc.grid(3, 2),
    lambda: tc.ring(4),
    lambda: tc.line(4),
    lambda: tc.icosahedron(),
    lambda: tc.cube_surface(),
    lambda: tc.triangle(),
    lambda: tc.closed_ring_of_cubes(3, 1),
)


class ComplexCalls(RuleBasedStateMachine):
    """One complex under random calls; each rule is one kind of call of api_ops."""

    def __init__(self) -> None:
        super().__init__()
        self.directory = tempfile.mkdtemp(prefix="topocoll-properties-")
        self.state: api_ops.State | None = None

    @initialize(start=st.sampled_from(range(len(STARTS))))
    def build_start(self, start: int) -> None:
        self.state = api_ops.State(STARTS[start](), self.directory)

    def run(self, op: Any, data: st.DataObject) -> None:
        assert self.state is not None
        op(self.state, Draws(data))

    @rule(data=st.data())
    def build(self, data: st.DataObject) -> None:
        self.run(api_ops.op_build, data)

    @rule(data=st.data())
    def add_field(self, data: st.DataObject) -> None:
        self.run(api_ops.op_add_field, data)

    @rule(data=st.data())
    def remove_field(self, data: st.DataObject) -> None:
        self.run(api_ops.op_remove_field, data)

    @rule(data=st.data())
    def write_view(self, data: st.DataObject) -> None:
        self.run(api_ops.op_write_view, data)

    @rule(data=st.data())
    def set_value(self, data: st.DataObject) -> None:
        self.run(api_ops.op_set_value, data)

    @rule(data=st.data())
    def fuse_or_replace(self, data: st.DataObject) -> None:
        self.run(api_ops.op_fuse_or_replace, data)

    @rule(data=st.data())
    def read(self, data: st.DataObject) -> None:
        self.run(api_ops.op_read, data)

    @rule(data=st.data())
    def policies_and_records(self, data: st.DataObject) -> None:
        self.run(api_ops.op_policies_and_records, data)

    @rule(data=st.data())
    def symbols(self, data: st.DataObject) -> None:
        self.run(api_ops.op_symbols, data)

    @rule(data=st.data())
    def take_cell(self, data: st.DataObject) -> None:
        self.run(api_ops.op_take_cell, data)

    @rule(data=st.data())
    def sew(self, data: st.DataObject) -> None:
        self.run(api_ops.op_sew, data)

    @rule(data=st.data())
    def patch(self, data: st.DataObject) -> None:
        self.run(api_ops.op_patch, data)

    @rule(data=st.data())
    def refine(self, data: st.DataObject) -> None:
        self.run(api_ops.op_refine, data)

    @rule(data=st.data())
    def transformation(self, data: st.DataObject) -> None:
        self.run(api_ops.op_transformation, data)

    @rule(data=st.data())
    def model_transformation(self, data: st.DataObject) -> None:
        self.run(api_ops.op_model_transformation, data)

    @rule(data=st.data())
    def round_trip(self, data: st.DataObject) -> None:
        self.run(api_ops.op_round_trip, data)

    @rule(data=st.data())
    def copy(self, data: st.DataObject) -> None:
        self.run(api_ops.op_copy, data)

    @invariant()
    def valid_and_cells_followed(self) -> None:
        if self.state is not None:
            self.state.check()

    def teardown(self) -> None:
        if self.state is not None:
            api_ops.check_round_trip(self.state.c, os.path.join(self.directory, "last.h5"), self.state.glued)
        shutil.rmtree(self.directory, ignore_errors=True)


# The sequences are where the bugs were: twice the examples of the other tests.
ComplexCalls.TestCase.settings = settings(PROFILE, max_examples=2 * PROFILE.max_examples)
test_random_calls_on_a_complex = ComplexCalls.TestCase


@settings(PROFILE)
@given(data=st.data())
def test_builders_return_valid_complexes_or_documented_errors(data: st.DataObject) -> None:
    api_ops.build(Draws(data))


@settings(PROFILE)
@given(data=st.data(), start=st.sampled_from(range(len(STARTS))))
def test_random_rules_do_not_depend_on_the_thread_count(data: st.DataObject, start: int) -> None:
    state = api_ops.State(STARTS[start](), "")
    draws = Draws(data)
    for _ in range(3):
        api_ops.op_add_field(state, draws)
    api_ops.op_transformation(state, draws)
    state.check()


@pytest.mark.parametrize("start", range(len(STARTS)))
def test_every_start_round_trips(tmp_path: Any, start: int) -> None:
    c = STARTS[start]()
    assert api_ops.check_round_trip(c, str(tmp_path / "c.h5")) is not None
