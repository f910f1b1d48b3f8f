#!/usr/bin/env python3
"""GPy's GPLVM next to `gp-train fit` on the same data, latent dimension and kernel.

Both maximise the GP log-likelihood of docs/DESIGN.md section 2,

    L(X) = -D/2 log|K| - 1/2 tr(K^-1 G) - N D/2 log(2 pi),  K = RBF(X) + nugget I,

which depends on the data only through the N x N centred Gram matrix G. GPy wants data Y; with
Y Y^T = G N/D (Y = V sqrt(lambda N/D) from G's eigendecomposition, N columns) its likelihood is
(N/D) (-D/2 log|K| - 1/2 tr(K^-1 G)) - N^2/2 log(2 pi): the same function of X up to a positive
factor and a constant, so both optimisers chase the same optimum. The script converts GPy's value
back, and recomputes L at both final X with numpy, independently of either program.

GPy's RBF variance and lengthscale are fixed at 1 and its Gaussian noise at the nugget, so the
kernels are identical. Each optimiser starts from its own PCA.

Usage:
    pip install GPy            # when installable; the script says so when it is not
    cargo build --release -p gp-train
    python3 bench/gpy_baseline.py DIR_OF_MERL_FILES [--dim 5] [--max-evals 20000]
"""

import argparse
import json
import math
import os
import re
import subprocess
import sys
import tempfile
import time

import numpy as np


def log_likelihood(x, g, d, nugget):
    """L(X) by the definition, in numpy (Cholesky for log|K| and K^-1 G)."""
    n = g.shape[0]
    sq = np.sum((x[:, None, :] - x[None, :, :]) ** 2, axis=2)
    k = np.exp(-0.5 * sq) + nugget * np.eye(n)
    c = np.linalg.cholesky(k)
    logdet = 2.0 * np.sum(np.log(np.diag(c)))
    kinv_g = np.linalg.solve(k, g)
    return -0.5 * d * logdet - 0.5 * np.trace(kinv_g) - 0.5 * n * d * math.log(2 * math.pi)


def run(cmd):
    out = subprocess.run(cmd, check=True, capture_output=True, text=True)
    return out.stdout


def main():
    p = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    p.add_argument("inputs", nargs="+", help="MERL .binary files or folders")
    p.add_argument("--dim", type=int, default=5)
    p.add_argument("--nugget", type=float, default=1e-4)
    p.add_argument("--max-evals", type=int, default=20000, help="gp-train's likelihood evaluations")
    p.add_argument("--gpy-iters", type=int, default=2000, help="GPy's L-BFGS-B iterations")
    p.add_argument("--gp-train", default=os.path.join(os.path.dirname(__file__), "..", "target", "release", "gp-train"))
    a = p.parse_args()

    with tempfile.TemporaryDirectory() as tmp:
        gram_path = os.path.join(tmp, "gram.npy")
        text = run([a.gp_train, "--quiet", "gram", *a.inputs, "--out", gram_path])
        n, d = (int(v) for v in re.search(r"N = (\d+) D = (\d+)", text).groups())
        g = np.load(gram_path)
        print(f"data: N = {n}, D = {d}, latent dimension {a.dim}, nugget {a.nugget}")

        model = os.path.join(tmp, "m.gpb")
        t0 = time.perf_counter()
        text = run([a.gp_train, "--quiet", "fit", *a.inputs, "--out", model, "--dim", str(a.dim),
                    "--nugget", str(a.nugget), "--max-evals", str(a.max_evals)])
        ours_wall = time.perf_counter() - t0
        ours_opt = float(re.search(r"optimising ([0-9.]+) s", text).group(1))
        info = json.loads(run([a.gp_train, "inspect", model, "--json"]))
        x_ours = np.array([m["latent"] for m in info["materials"]])
        ours_l = info["log_likelihood"]

    try:
        import GPy  # noqa: N813
    except ImportError:
        print(f"gp-train: L = {ours_l:.9e} after {a.max_evals} evaluations, "
              f"optimising {ours_opt:.2f} s (whole fit {ours_wall:.1f} s)")
        print("GPy is not installed (pip install GPy); no side-by-side run.")
        return 0

    lam, v = np.linalg.eigh(g)
    y = v * np.sqrt(np.clip(lam, 0.0, None) * n / d)
    kern = GPy.kern.RBF(a.dim, variance=1.0, lengthscale=1.0)
    m = GPy.models.GPLVM(y, a.dim, kernel=kern)
    m.kern.variance.fix()
    m.kern.lengthscale.fix()
    m.likelihood.variance = a.nugget
    m.likelihood.variance.fix()
    t0 = time.perf_counter()
    m.optimize(messages=False, max_iters=a.gpy_iters)
    gpy_time = time.perf_counter() - t0
    x_gpy = np.asarray(m.X)
    # GPy's value, converted back to ours: L = D/N (L_gpy + N^2/2 log 2 pi) - N D/2 log 2 pi.
    gpy_converted = d / n * (float(m.log_likelihood()) + 0.5 * n * n * math.log(2 * math.pi)) \
        - 0.5 * n * d * math.log(2 * math.pi)

    print(f"{'':10} {'optimiser time':>15} {'final L (own)':>17} {'final L (numpy)':>17}")
    print(f"{'gp-train':10} {ours_opt:>13.2f} s {ours_l:>17.9e} {log_likelihood(x_ours, g, d, a.nugget):>17.9e}")
    print(f"{'GPy':10} {gpy_time:>13.2f} s {gpy_converted:>17.9e} {log_likelihood(x_gpy, g, d, a.nugget):>17.9e}")
    print(f"time ratio GPy / gp-train: {gpy_time / max(ours_opt, 1e-9):.2f}; "
          f"L difference (numpy, gp-train - GPy): {log_likelihood(x_ours, g, d, a.nugget) - log_likelihood(x_gpy, g, d, a.nugget):.6e}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
