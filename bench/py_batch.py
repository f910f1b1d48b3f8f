#!/usr/bin/env python3
"""What one batch call costs from Python: Material.sample, Material.pdf and (for reference)
Material.eval on n direction pairs, medians of several alternated rounds, in ns per pair.

Run it with two installs of the package to compare two builds, e.g. the batch C calls
(gpb_material_sample_batch / gpb_material_pdf_batch, one call per batch) against a build whose
sample and pdf make one C call per element:

    gp-train synth --out db --count 24 --resolution half && gp-train fit db --out m.gpb --dim 3
    maturin build --release -m gp-py/Cargo.toml -o wheels-a      # at each of the two commits
    python -m venv a && a/bin/pip install numpy wheels-a/*.whl
    a/bin/python bench/py_batch.py m.gpb --json a.json
    b/bin/python bench/py_batch.py m.gpb --json b.json --against a.json

The machine may be shared: the figures are medians; `--against` prints the ratio of medians.
"""

import argparse
import json
import statistics
import time

import numpy as np

import gpbrdf


def directions(n, rng):
    """n unit directions in the upper hemisphere."""
    v = rng.normal(size=(n, 3))
    v[:, 2] = np.abs(v[:, 2]) + 1e-3
    return (v / np.linalg.norm(v, axis=1, keepdims=True)).astype(np.float32)


def main():
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("model")
    p.add_argument("--n", type=int, default=200_000, help="pairs per call")
    p.add_argument("--rounds", type=int, default=7)
    p.add_argument("--bake", default="none", help='"none", "full" or "lazy"')
    p.add_argument("--json", help="write the medians (ns per pair) here")
    p.add_argument("--against", help="a --json file of another build: print the ratios")
    args = p.parse_args()

    model = gpbrdf.Model(args.model)
    m = model.material(latent=0.5 * (model.latent[0] + model.latent[1]), bake=args.bake)
    rng = np.random.default_rng(1)
    wo, u = directions(args.n, rng), rng.random((args.n, 2), dtype=np.float32)
    wi = m.sample(wo, u)[0]  # also builds the sampling table before the clock starts
    calls = {
        "sample": lambda: m.sample(wo, u),
        "pdf": lambda: m.pdf(wo, wi),
        "eval": lambda: m.eval(wi, wo),
    }
    times = {k: [] for k in calls}
    for _ in range(args.rounds):
        for k, f in calls.items():
            t = time.perf_counter()
            f()
            times[k].append(time.perf_counter() - t)
    medians = {k: statistics.median(v) / args.n * 1e9 for k, v in times.items()}
    print(f"gpbrdf {gpbrdf.__version__}, {args.model}, n = {args.n}, bake = {args.bake}, "
          f"medians of {args.rounds} rounds:")
    for k, v in medians.items():
        print(f"  {k:6s} {v:8.1f} ns per pair ({v * args.n / 1e6:.1f} ms per call)")
    if args.json:
        with open(args.json, "w") as f:
            json.dump({"n": args.n, "bake": args.bake, "ns_per_pair": medians}, f)
    if args.against:
        with open(args.against) as f:
            other = json.load(f)["ns_per_pair"]
        for k, v in medians.items():
            print(f"  {k:6s} {args.against}: {other[k]:.1f} ns, this build {v:.1f} ns: "
                  f"speed-up {other[k] / v:.2f}x")


if __name__ == "__main__":
    main()
