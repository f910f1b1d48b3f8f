"""Spheres of a few points of a gpbrdf model, rendered by Mitsuba 3 with gpbrdf's importance
sampling under an environment light (a procedural sky with a sun, so nothing is downloaded).

    python examples/mitsuba/render.py MODEL.gpb OUT.png [--latent a,b,...]... [--size 96] [--spp 32]

Without --latent it draws the first two training materials, their midpoint and a blend of the
first three. Needs `pip install ./gp-py mitsuba`.
"""

import argparse

import numpy as np
import mitsuba as mi

mi.set_variant("scalar_rgb")

import gpbrdf  # noqa: E402
import gpbrdf.mitsuba  # noqa: E402


def sky(width=256, height=128):
    """A latitude-longitude sky: blue above, warm at the horizon, dark ground, a bright sun."""
    v, u = np.mgrid[0:height, 0:width].astype(np.float32)
    theta = (v + 0.5) / height * np.pi          # 0 = up
    phi = (u + 0.5) / width * 2 * np.pi
    up = np.cos(theta)
    img = np.zeros((height, width, 3), np.float32)
    above = np.clip(up, 0, 1)[..., None]
    img += above * np.array([0.25, 0.45, 0.9]) + (1 - above) * np.array([0.9, 0.75, 0.6]) * (up > 0)[..., None]
    img[up <= 0] = [0.08, 0.07, 0.06]
    sun = np.array([np.sin(0.9) * np.cos(2.2), np.cos(0.9), np.sin(0.9) * np.sin(2.2)])
    d = np.stack([np.sin(theta) * np.cos(phi), np.cos(theta), np.sin(theta) * np.sin(phi)], -1)
    img += (d @ sun > np.cos(0.06))[..., None] * 400.0
    return mi.Bitmap(img)


def main():
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("model")
    p.add_argument("out")
    p.add_argument("--latent", action="append", help="a latent point a,b,... (repeatable)")
    p.add_argument("--size", type=int, default=96, help="pixels per sphere")
    p.add_argument("--spp", type=int, default=32)
    a = p.parse_args()

    gpbrdf.mitsuba.register()
    model = gpbrdf.Model(a.model)
    x = model.latent
    points = a.latent or [
        ",".join(f"{v:.6f}" for v in x[0]),
        ",".join(f"{v:.6f}" for v in x[1]),
        ",".join(f"{v:.6f}" for v in 0.5 * (x[0] + x[1])),
        ",".join(f"{v:.6f}" for v in (x[0] + x[1] + x[2]) / 3),
    ]
    k = len(points)
    scene = {
        "type": "scene",
        "integrator": {"type": "path", "max_depth": 3},
        "sensor": {
            "type": "orthographic",
            "to_world": mi.ScalarTransform4f().look_at(origin=[0, 0, 5], target=[0, 0, 0], up=[0, 1, 0])
            @ mi.ScalarTransform4f().scale([1.1 * k, 1.1 * k, 1]),
            "film": {"type": "hdrfilm", "width": a.size * k, "height": a.size, "rfilter": {"type": "box"}},
            "sampler": {"type": "independent", "sample_count": a.spp},
        },
        "sky": {"type": "envmap", "bitmap": sky()},
    }
    for i, latent in enumerate(points):
        scene[f"sphere{i}"] = {
            "type": "sphere",
            "center": [2.2 * (i - (k - 1) / 2), 0, 0],
            "radius": 1.0,
            "bsdf": {"type": "gpbrdf", "model": a.model, "latent": latent},
        }
    img = mi.render(mi.load_dict(scene), seed=1)
    mi.util.write_bitmap(a.out, img)
    print(f"rendered {k} spheres at {a.size}px, {a.spp} spp, to {a.out}")


if __name__ == "__main__":
    main()
