"""mamm.fsugw against POT 0.8.2 (python3-pot) and its own contracts.

Run through CTest (python_pytest), or by hand:
    PYTHONPATH=build/release/python /usr/bin/python3 -m pytest -q python/tests
"""
import math

import numpy as np
import ot
import pytest

import mamm


def pdist(points):
    d = np.sqrt(((points[:, None, :] - points[None, :, :]) ** 2).sum(-1))
    return d / d.max()


def window_distances(signal, p=11):
    n = signal.shape[0] - p + 1
    patches = np.stack([signal[i:i + p].ravel() for i in range(n)])
    return pdist(patches)


@pytest.mark.parametrize("n,m,eps,iters,seed", [(8, 10, 0.05, 20, 0), (20, 16, 0.02, 15, 1),
                                                (30, 25, 0.1, 30, 2)])
def test_balanced_gw_only_matches_pot(n, m, eps, iters, seed):
    rng = np.random.default_rng(seed)
    d1 = pdist(rng.standard_normal((n, 2)))
    d2 = pdist(rng.standard_normal((m, 3)))
    p = rng.uniform(0.5, 1.5, n)
    q = rng.uniform(0.5, 1.5, m)
    p, q = p / p.sum(), q / q.sum()
    expected, log = ot.gromov.entropic_gromov_wasserstein(
        d1, d2, p, q, "square_loss", eps, max_iter=iters, tol=0.0, log=True)
    # Same effective epsilon: POT's eps times kappa = #rows, with the default scale_by_rows.
    plan, info = mamm.fsugw(d1, d2, None, p, q, alpha=1.0, lam=math.inf, eps=eps * n,
                            iterations=iters, step="inverse_epsilon", sinkhorn_tolerance=1e-12,
                            sinkhorn_iterations=100000)
    assert info["status"] == "success", info["brief_report"]
    assert plan.shape == (n, m)
    assert np.abs(plan - expected).max() / expected.max() < 1e-6
    assert abs(info["gw"] - log["gw_dist"]) / log["gw_dist"] < 1e-6


def test_defaults_come_from_the_cpp_struct():
    d = mamm.FSUGW_DEFAULTS
    assert d["alpha"] == 0.8 and d["lam"] == 0.05 and d["eps"] == 1.0 and d["iterations"] == 25
    assert d["step"] == "capped" and d["scale_by_rows"] is True
    rng = np.random.default_rng(3)
    dy, dx = pdist(rng.standard_normal((12, 2))), pdist(rng.standard_normal((15, 2)))
    c = rng.uniform(size=(12, 15))
    plan_default, info_default = mamm.fsugw(dy, dx, c)
    plan_explicit, _ = mamm.fsugw(dy, dx, c, np.full(12, 1 / 12), np.full(15, 1 / 15),
                                  **{k: v for k, v in d.items()})
    np.testing.assert_array_equal(plan_default, plan_explicit)
    assert info_default["iterations"] == 25
    assert len(info_default["trace"]) == 26
    np.testing.assert_allclose(plan_default.sum(1), 1 / 12, rtol=1e-12)
    assert info_default["objective"] == info_default["trace"][-1]


def test_known_outcome_sequence_against_itself():
    t = np.arange(70)
    s = np.stack([np.sin(0.11 * t) + 0.01 * t, np.cos(0.07 * t + 1), np.sin(0.05 * t + 2)], 1)
    d = window_distances(s)
    plan, info = mamm.fsugw(d, d, d)
    assert info["status"] == "success"
    assert np.all(np.abs(plan.argmax(1) - np.arange(d.shape[0])) <= 1)


def test_mask_fixed_and_init():
    rng = np.random.default_rng(4)
    dy, dx = pdist(rng.standard_normal((10, 2))), pdist(rng.standard_normal((12, 2)))
    c = rng.uniform(size=(10, 12))
    mask = np.ones((10, 12), dtype=bool)
    mask[:, 3:5] = False  # a hard negative keyframe
    plan, info = mamm.fsugw(dy, dx, c, mask=mask, fixed=[(2, 7)])
    assert info["status"] == "success"
    assert np.all(plan[:, 3:5] == 0)
    assert plan[2, 7] == 0.1 and plan[2].sum() == 0.1
    warm, info2 = mamm.fsugw(dy, dx, c, mask=mask.astype(np.uint8), fixed=np.array([[2, 7]]),
                             init=plan, iterations=3)
    assert info2["iterations"] == 3 and np.all(warm[:, 3:5] == 0)


def test_gw_gradient_matches_pot_form_when_balanced():
    rng = np.random.default_rng(5)
    dy, dx = pdist(rng.standard_normal((6, 2))), pdist(rng.standard_normal((5, 2)))
    p, q = ot.unif(6), ot.unif(5)
    T = np.outer(p, q)  # T^T 1 = q, so POT's gwggrad is the exact gradient
    constC, hC1, hC2 = ot.gromov.init_matrix(dy, dx, p, q, "square_loss")
    np.testing.assert_allclose(mamm.gw_gradient(dy, dx, T), ot.gromov.gwggrad(constC, hC1, hC2, T),
                               rtol=1e-12, atol=1e-14)


def test_invalid_input_raises_value_error_with_the_message():
    d = pdist(np.random.default_rng(6).standard_normal((4, 2)))
    with pytest.raises(ValueError, match="C is empty but alpha < 1"):
        mamm.fsugw(d, d)
    with pytest.raises(ValueError, match="alpha must be in"):
        mamm.fsugw(d, d, d, alpha=2.0)
    with pytest.raises(ValueError, match="D_Y must be symmetric"):
        mamm.fsugw(d + np.triu(np.full((4, 4), 0.1)), d, d)
    with pytest.raises(ValueError, match="step must be"):
        mamm.fsugw(d, d, d, step="fast")
    with pytest.raises(ValueError, match="mask makes row 1 all zero"):
        mask = np.ones((4, 4))
        mask[1] = 0
        mamm.fsugw(d, d, d, mask=mask)
