#!/usr/bin/env python3
"""What a batch call costs from Python: Material.sample, Material.pdf and (a control)
Material.eval on n direction pairs, in ns per pair, medians of alternated rounds.

With `--against PATH/_gpbrdf.abi3.so`, another build of the extension module is loaded into
the same process and timed round for round against the installed one, so both see the same
load on a shared machine; the ratios of the medians are printed. This is how the batch C calls
(gpb_material_sample_batch / gpb_material_pdf_batch, one call per batch) were measured against
a build whose sample and pdf make one C call per row:

    gp-train synth --out db --count 24 --resolution half && gp-train fit db --out m.gpb --dim 3
    maturin build --release -m gp-py/Cargo.toml -o wheels-old       # at the older commit
    python -m venv old && old/bin/pip install numpy wheels-old/*.whl
    pip install ./gp-py                                             # this tree
    python bench/py_batch.py m.gpb --against old/lib/python3*/site-packages/gpbrdf/_gpbrdf.abi3.so

eval makes the same single C call in both builds, so its ratio shows what the machine's noise
alone does. `--per-row K` also times a Python loop of K one-row calls (what a caller without
batches pays) against the batch call, per pair.
"""

import argparse
import importlib.machinery
import importlib.util
import statistics
import time

import numpy as np

import gpbrdf._gpbrdf as installed


def load(path):
    """The extension module at `path`, loaded beside the installed one."""
    loader = importlib.machinery.ExtensionFileLoader("_gpbrdf", path)
    module = importlib.util.module_from_spec(
        importlib.util.spec_from_file_location("_gpbrdf", path, loader=loader))
    loader.exec_module(module)
    return module


def directions(n, rng):
    """n unit directions in the upper hemisphere."""
    v = rng.normal(size=(n, 3))
    v[:, 2] = np.abs(v[:, 2]) + 1e-3
    return (v / np.linalg.norm(v, axis=1, keepdims=True)).astype(np.float32)


def calls(ext, model_path, bake, wo, u):
    """{name: a function making that batch call} on a material of module `ext`."""
    model = ext.Model(model_path)
    m = model.material(latent=0.5 * (model.latent[0] + model.latent[1]), bake=bake)
    wi = m.sample(wo, u)[0]  # also builds the sampling table before the clock starts
    return {"sample": lambda: m.sample(wo, u), "pdf": lambda: m.pdf(wo, wi),
            "eval": lambda: m.eval(wo, wi)}


def main():
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("model")
    p.add_argument("--n", type=int, default=200_000, help="pairs per call")
    p.add_argument("--rounds", type=int, default=15)
    p.add_argument("--bake", default="none", help='"none", "full" or "lazy"')
    p.add_argument("--against", help="another build's _gpbrdf extension module (a path)")
    p.add_argument("--per-row", type=int, default=0, metavar="K",
                   help="also time K one-row calls from a Python loop")
    args = p.parse_args()

    rng = np.random.default_rng(1)
    wo, u = directions(args.n, rng), rng.random((args.n, 2), dtype=np.float32)
    builds = {"installed": calls(installed, args.model, args.bake, wo, u)}
    if args.against:
        builds["against"] = calls(load(args.against), args.model, args.bake, wo, u)
    times = {(b, k): [] for b in builds for k in builds[b]}
    for _ in range(args.rounds):
        for k in builds["installed"]:
            for b, fs in builds.items():
                t = time.perf_counter()
                fs[k]()
                times[b, k].append(time.perf_counter() - t)
    ns = {key: statistics.median(v) / args.n * 1e9 for key, v in times.items()}
    print(f"{args.model}, n = {args.n}, bake = {args.bake}, medians of {args.rounds} "
          f"alternated rounds, ns per pair:")
    for k in builds["installed"]:
        line = f"  {k:6s} installed {ns['installed', k]:8.1f}"
        if args.against:
            line += (f"   against {ns['against', k]:8.1f}   "
                     f"speed-up {ns['against', k] / ns['installed', k]:.2f}x")
        print(line)
    if args.per_row:
        k = args.per_row
        model = installed.Model(args.model)
        m = model.material(latent=0.5 * (model.latent[0] + model.latent[1]), bake=args.bake)
        wi = m.sample(wo, u)[0]
        loops = {"sample": lambda: [m.sample(wo[i], u[i]) for i in range(k)],
                 "pdf": lambda: [m.pdf(wo[i], wi[i]) for i in range(k)],
                 "eval": lambda: [m.eval(wo[i], wi[i]) for i in range(k)]}
        print(f"  a Python loop of {k} one-row calls, ns per pair (medians of 5):")
        for name, f in loops.items():
            rounds = []
            for _ in range(5):
                t = time.perf_counter()
                f()
                rounds.append(time.perf_counter() - t)
            per = statistics.median(rounds) / k * 1e9
            print(f"  {name:6s} per row {per:8.1f}   batch {ns['installed', name]:8.1f}   "
                  f"batch speed-up {per / ns['installed', name]:.1f}x")


if __name__ == "__main__":
    main()
