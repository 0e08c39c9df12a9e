"""The cubic chord offset's maximum (nurbscli.curve.chord) against a dense search,
on planar, twisted, asymmetric and S-shaped segments."""

import numpy as np
import pytest

from nurbscli.curve import critical_cubic, hermite_offset_max, two_maxima


def dense_offset_max(a_vec, b_vec, samples=20001):
    t = np.linspace(0.0, 1.0, samples)[:, None, None]
    n = t * (1 - t) * ((1 - t) * a_vec[None] - t * b_vec[None])
    return np.linalg.norm(n, axis=2).max(axis=0)


def scalars(a_vec, b_vec):
    a2 = np.einsum("ij,ij->i", a_vec, a_vec)
    ab = np.einsum("ij,ij->i", a_vec, b_vec)
    b2 = np.einsum("ij,ij->i", b_vec, b_vec)
    return a2, a2 + ab, a2 + 2 * ab + b2


@pytest.mark.parametrize("family", ["bend", "twisted", "asymmetric", "s_shape", "random"])
def test_offset_max_matches_dense_search(family):
    rng = np.random.default_rng(17)
    a_vec = rng.normal(size=(1500, 3))
    noise = rng.normal(size=(1500, 3))
    b_vec = {
        "bend": -(a_vec * [1, 1, 0]) * rng.uniform(0.2, 5.0, (1500, 1)),
        "twisted": -a_vec + 0.05 * noise,
        "asymmetric": -a_vec * rng.uniform(0.01, 3, (1500, 1)) + 0.2 * noise,
        "s_shape": a_vec + 0.3 * noise,
        "random": noise,
    }[family]
    if family == "bend":  # planar and asymmetric: both in the xy plane
        a_vec = a_vec * [1, 1, 0]
    ref = dense_offset_max(a_vec, b_vec)
    got = hermite_offset_max(a_vec, b_vec)
    # the dense search is itself ~1e-8 under the maximum
    assert np.all(got >= ref * (1 - 1e-12))
    assert np.all(got <= ref * (1 + 1e-7))


def test_offset_max_scale_free_and_zero():
    rng = np.random.default_rng(3)
    a_vec, b_vec = rng.normal(size=(50, 3)), rng.normal(size=(50, 3))
    base = hermite_offset_max(a_vec, b_vec)
    np.testing.assert_allclose(
        hermite_offset_max(a_vec * 1e-150, b_vec * 1e-150), base * 1e-150, rtol=1e-12
    )
    assert hermite_offset_max(np.zeros((1, 3)), np.zeros((1, 3)))[0] == 0.0


def test_no_second_maximum_when_the_segment_bends_one_way():
    # A.B <= 0: log|n| is concave, whatever the lengths and the angle
    rng = np.random.default_rng(5)
    n = 200_000
    a2 = 10 ** rng.uniform(-6, 6, n)
    cos = rng.uniform(-1, 0, n)
    ab = cos * np.sqrt(a2)
    coeffs = critical_cubic(a2, a2 + ab, a2 + 2 * ab + 1.0)
    assert not two_maxima(coeffs).any()
    # and S-shaped segments do have two maxima, which the test above must catch
    a_vec = np.array([[1.0, 0.0, 0.0]])
    b_vec = np.array([[1.0, 0.05, 0.0]])
    assert two_maxima(critical_cubic(*scalars(a_vec, b_vec)))[0]
