import pytest
import topocoll as tc


@pytest.fixture
def sheet():
    return tc.sheet(20, 2)


@pytest.fixture
def tube():
    return tc.closed_ring_of_cubes(20, 2)
