"""The albedo attachment against the albedo of the material itself, at random points between
pairs of training materials, through the Python package (`pip install ./gp-py`):

    python bench/albedo_gap.py MODEL.gpb [--points 16] [--seed 1]

The material's albedo is integrated here, independently of gp-train, with the rule `fit` uses
(midpoints in u = sqrt(θh / (π/2)) and φh ∈ [0, π], 192 × 96, over half vectors) from batch
`eval` calls. Prints the largest difference over angles and channels relative to the material's
largest albedo: mean, median and largest over the points. Lookups clamp negative values, as a
renderer's do, so in the linear space the gap includes the clamping.
"""

import argparse

import numpy as np

import gpbrdf

ANGLES, THETA_STEPS, PHI_STEPS = 16, 192, 96


def albedo(material):
    """[t · 3 + c]: the directional albedo at the attachment's 16 outgoing angles."""
    u = (np.arange(THETA_STEPS) + 0.5) / THETA_STEPS
    phi = (np.arange(PHI_STEPS) + 0.5) * np.pi / PHI_STEPS
    th, ph = np.meshgrid(u * u * np.pi / 2, phi, indexing="ij")
    jacobian = (np.pi * u[:, None] / THETA_STEPS * np.sin(th) * np.pi / PHI_STEPS).ravel()
    h = np.stack([np.sin(th) * np.cos(ph), np.sin(th) * np.sin(ph), np.cos(th)], -1).reshape(-1, 3)
    out = []
    for t in range(ANGLES):
        theta_o = (t + 0.5) * (np.pi / 2) / ANGLES
        wo = np.array([np.sin(theta_o), 0.0, np.cos(theta_o)])
        oh = h @ wo
        wi = 2 * oh[:, None] * h - wo
        ok = (oh > 0) & (wi[:, 2] > 0)
        f = material.eval(np.broadcast_to(wo, (int(ok.sum()), 3)), wi[ok])
        weight = 2 * jacobian[ok] * 4 * oh[ok] * wi[ok, 2]
        out.append((weight[:, None] * f).sum(axis=0))
    return np.concatenate(out)


def main():
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("model")
    p.add_argument("--points", type=int, default=16)
    p.add_argument("--seed", type=int, default=1)
    a = p.parse_args()
    model = gpbrdf.Model(a.model)
    x = model.latent
    rng = np.random.default_rng(a.seed)
    gaps = []
    for _ in range(a.points):
        i, j = rng.choice(len(x), 2, replace=False)
        t = rng.random()
        m = model.material(latent=(1 - t) * x[i] + t * x[j])
        own = albedo(m)
        gaps.append(np.abs(m.attachment("albedo") - own).max() / np.abs(own).max())
    print(f"albedo gap over {a.points} points: mean {np.mean(gaps):.3g}, "
          f"median {np.median(gaps):.3g}, max {np.max(gaps):.3g}")


if __name__ == "__main__":
    main()
