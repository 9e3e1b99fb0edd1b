#!/usr/bin/python3
"""Regenerates tests/ot/fixtures/pot_egw_*.txt from POT (python3-pot 0.8.2).

Each fixture is one run of ot.gromov.entropic_gromov_wasserstein, the balanced GW-only limit
of FSUGW (lambda = infinity, alpha = 1, step 1/epsilon, scale_by_rows = false). POT is called
with tol=0 so it runs exactly `iterations` outer iterations; its inner Sinkhorn keeps its
defaults (1000 iterations, stopThr 1e-9).

File format (plain text, read by tests/ot/ot_test_util.hpp): '#'-comment lines, then blocks
    <name> <rows> <cols>
    <rows lines of cols numbers, %.17g>
with the blocks: params (1x2: epsilon, iterations), D_Y, D_X, p (n x 1), q (m x 1), plan, gw (1x1).

Run from the repository root:  /usr/bin/python3 tools/make_pot_fixtures.py
"""
import os
import sys

import numpy as np
import ot

HERE = os.path.dirname(os.path.abspath(__file__))
OUT = os.path.join(HERE, "..", "tests", "ot", "fixtures")


def pdist(points):
    diff = points[:, None, :] - points[None, :, :]
    return np.sqrt((diff ** 2).sum(-1))


def window_distances(signal, p):
    """Plain L2 distances between sliding windows of p frames, normalised by the max."""
    n = signal.shape[0] - p + 1
    patches = np.stack([signal[i:i + p].ravel() for i in range(n)])
    d = pdist(patches)
    return d / d.max()


def cases():
    rng = np.random.default_rng(20250101)
    # 1: two random planar clouds, uniform marginals.
    x = rng.standard_normal((8, 2))
    y = rng.standard_normal((10, 2))
    d1, d2 = pdist(x), pdist(y)
    yield "random_8x10", d1 / d1.max(), d2 / d2.max(), ot.unif(8), ot.unif(10), 0.05, 20
    # 2: sliding windows of a sine against a faster sine (patch distances as in the method).
    t = np.arange(22)
    s1 = np.stack([np.sin(0.35 * t), np.cos(0.2 * t)], axis=1)
    t2 = np.arange(25)
    s2 = np.stack([np.sin(0.5 * t2), np.cos(0.3 * t2)], axis=1)
    yield ("sine_12x15", window_distances(s1, 11), window_distances(s2, 11), ot.unif(12),
           ot.unif(15), 0.02, 15)
    # 3: 3-D clouds with non-uniform marginals.
    x = rng.standard_normal((30, 3))
    y = rng.standard_normal((25, 3)) * np.array([1.0, 0.5, 2.0])
    p = rng.uniform(0.5, 1.5, 30)
    q = rng.uniform(0.5, 1.5, 25)
    d1, d2 = pdist(x), pdist(y)
    yield "random_30x25", d1 / d1.max(), d2 / d2.max(), p / p.sum(), q / q.sum(), 0.1, 30


def write_block(f, name, m):
    m = np.atleast_2d(np.asarray(m, dtype=float))
    f.write(f"{name} {m.shape[0]} {m.shape[1]}\n")
    for row in m:
        f.write(" ".join(f"{v:.17g}" for v in row) + "\n")


def main():
    os.makedirs(OUT, exist_ok=True)
    for name, d1, d2, p, q, eps, iters in cases():
        plan, log = ot.gromov.entropic_gromov_wasserstein(
            d1, d2, p, q, "square_loss", eps, max_iter=iters, tol=0.0, log=True)
        path = os.path.join(OUT, f"pot_egw_{name}.txt")
        with open(path, "w") as f:
            f.write(f"# POT {ot.__version__} ot.gromov.entropic_gromov_wasserstein, "
                    f"epsilon={eps}, max_iter={iters}, tol=0; made by tools/make_pot_fixtures.py\n")
            write_block(f, "params", [[eps, iters]])
            write_block(f, "D_Y", d1)
            write_block(f, "D_X", d2)
            write_block(f, "p", p[:, None])
            write_block(f, "q", q[:, None])
            write_block(f, "plan", plan)
            write_block(f, "gw", [[log["gw_dist"]]])
        print(f"wrote {os.path.relpath(path)}  gw={log['gw_dist']:.6g}", file=sys.stderr)


if __name__ == "__main__":
    main()
