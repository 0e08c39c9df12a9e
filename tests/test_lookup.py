"""The sorted-query interval lookup against np.searchsorted."""

import numpy as np
from hypothesis import given, settings
from hypothesis import strategies as st

from nurbscli.curve import interval_index, right_index


@settings(max_examples=200, deadline=None)
@given(seed=st.integers(0, 2**31 - 1), m=st.integers(1, 60), n=st.integers(0, 400))
def test_right_index_is_searchsorted_right(seed, m, n):
    rng = np.random.default_rng(seed)
    edges = np.sort(rng.integers(0, 20, m).astype(float))  # ties among the edges
    x = np.sort(np.concatenate([rng.integers(-2, 22, n).astype(float), edges[: n // 3]]))
    np.testing.assert_array_equal(right_index(edges, x), np.searchsorted(edges, x, side="right"))


def test_interval_index_handles_unsorted_and_short_queries():
    rng = np.random.default_rng(21)
    edges = np.sort(rng.uniform(0, 1, 50))
    for x in (rng.uniform(-0.1, 1.1, 1000), np.sort(rng.uniform(-0.1, 1.1, 1000)), np.array([0.5])):
        np.testing.assert_array_equal(
            interval_index(edges, x), np.searchsorted(edges, x, side="right")
        )
