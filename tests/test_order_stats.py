"""order_stats' median and percentile give numpy's doubles bit for bit (the bench's step times)."""

import struct

import numpy as np
from hypothesis import given, settings
from hypothesis import strategies as st

from mecanum.analysis.order_stats import median_of_ints, percentile_of_ints


def bits(x) -> bytes:
    return struct.pack("<d", float(x))


INTS = st.lists(st.integers(min_value=-2**52, max_value=2**52), min_size=1, max_size=400)
BIG = st.lists(st.integers(min_value=-2**61, max_value=2**61), min_size=1, max_size=60)


@settings(max_examples=600, deadline=None)
@given(INTS, st.sampled_from([0, 1, 5, 25, 50, 75, 90, 95, 99, 100]))
def test_percentile_is_numpys(values, q):
    a = np.asarray(values, dtype=np.int64)
    assert bits(percentile_of_ints(a, q)) == bits(np.percentile(a, q))


@settings(max_examples=300, deadline=None)
@given(BIG, st.floats(min_value=0, max_value=100))
def test_percentile_any_q_large_values(values, q):
    a = np.asarray(values, dtype=np.int64)
    assert bits(percentile_of_ints(a, q)) == bits(np.percentile(a, q))


@settings(max_examples=600, deadline=None)
@given(st.one_of(INTS, BIG))
def test_median_is_numpys(values):
    a = np.asarray(values, dtype=np.int64)
    assert bits(median_of_ints(a)) == bits(np.median(a))


def test_step_time_like_arrays():
    rng = np.random.default_rng(1)
    for n in list(range(1, 40)) + [210, 211, 1072, 5000]:
        for _ in range(20):
            a = rng.integers(200, 90_000, n).astype(np.int64)
            assert bits(percentile_of_ints(a, 95)) == bits(np.percentile(a, 95))
            assert bits(median_of_ints(a)) == bits(np.median(a))
            assert percentile_of_ints(list(a.tolist()), 95) == np.percentile(a, 95)


def test_input_left_unsorted():
    a = np.array([5, 1, 4], dtype=np.int64)
    median_of_ints(a)
    percentile_of_ints(a, 95)
    assert a.tolist() == [5, 1, 4]
