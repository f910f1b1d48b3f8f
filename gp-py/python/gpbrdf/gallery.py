"""The gallery of ``gp-train gallery`` rendered by Mitsuba 3 (``scalar_rgb``) through the
``gpbrdf`` BSDF: the same fifteen tiles, in the same 5 x 3 grid, as DIR/gallery-mitsuba.png.

    python -m gpbrdf.gallery MODEL.gpb DIR [--size 128] [--spp 64] [--seed 1]

DIR holds the ``key.json`` that ``gp-train gallery MODEL --out DIR`` wrote. Each tile is a
unit sphere seen by an orthographic camera down -z (+y up, +z towards the camera) that fills
the tile, as gp-train's renderer sees it, lit like gp-train's view: the two studio lights as
directional emitters and the built-in overcast ``dome`` (the same 64 x 32 latitude-longitude
radiance, which Mitsuba's ``envmap`` maps to directions as gp-train does, interpolating between
texels where gp-train takes the nearest) as an environment. Lookups are
trilinear, as gp-train's tiles are. Radiance is tone-mapped as gp-train's ``tone_map`` does:
``x / (1 + x)``, then gamma 1/2.2, to 8 bits.
"""

import argparse
import json
import pathlib

import numpy as np

COLUMNS, ROWS = 5, 3

# gp-train's studio lights: unit direction towards the light (world frame) and irradiance.
STUDIO_LIGHTS = (((-0.5, 0.6, 0.8), 3.0), ((0.7, 0.2, 0.4), 1.0))


def dome_texels(width=64, height=32):
    """gp-train's built-in ``dome`` (picture/environments.rs), texel for texel: (height, width, 3)
    linear radiance, row 0 straight up: the CIE overcast gradient 1.2 (1 + 2 sin e) / 3 at
    elevation e, slightly cool, over a ground of 0.08."""
    y, _ = np.mgrid[0:height, 0:width].astype(np.float64)
    elevation = 90.0 - (y + 0.5) * 180.0 / height
    level = (1.2 * (1.0 + 2.0 * np.sin(np.radians(elevation))) / 3.0)[..., None]
    img = level * np.array([0.97, 0.99, 1.03])
    img[elevation < 0.0] = [0.08, 0.08, 0.08]
    return img.astype(np.float32)


def scene(bsdf, size, spp):
    """A Mitsuba scene dict: one unit sphere with ``bsdf``, filling a ``size`` x ``size`` image,
    under gp-train's studio lights and dome."""
    import mitsuba as mi

    d = {
        "type": "scene",
        "integrator": {"type": "path", "max_depth": 2, "hide_emitters": True},
        "sensor": {
            "type": "orthographic",
            "to_world": mi.ScalarTransform4f().look_at(origin=[0, 0, 5], target=[0, 0, 0], up=[0, 1, 0]),
            "film": {"type": "hdrfilm", "width": size, "height": size, "rfilter": {"type": "box"}},
            "sampler": {"type": "independent", "sample_count": spp},
        },
        "sphere": {"type": "sphere", "bsdf": bsdf},
        "dome": {"type": "envmap", "bitmap": mi.Bitmap(dome_texels())},
    }
    for k, (towards, irradiance) in enumerate(STUDIO_LIGHTS):
        n = np.linalg.norm(towards)
        d[f"light{k}"] = {
            "type": "directional",
            "direction": [-c / n for c in towards],
            "irradiance": {"type": "rgb", "value": [irradiance] * 3},
        }
    return d


def tile_bsdf(model_path, entry, **options):
    """The ``gpbrdf`` BSDF of one key.json entry: a measured tile by name, a manifold tile at its
    latent point; trilinear lookups unless ``options`` say otherwise."""
    bsdf = {"type": "gpbrdf", "model": str(model_path), "interpolation": "trilinear", **options}
    if entry["kind"] == "measured":
        bsdf["material"] = entry["name"]
    else:
        bsdf["latent"] = ",".join(repr(float(v)) for v in entry["latent"])
    return bsdf


def render(bsdf, size, spp, seed):
    """Linear radiance (size, size, 3) of ``scene(bsdf, size, spp)``."""
    import mitsuba as mi

    return np.array(mi.render(mi.load_dict(scene(bsdf, size, spp)), seed=seed), dtype=np.float64)


def tone_map(radiance):
    """gp-train's tone mapping: Reinhard ``x / (1 + x)``, gamma 1/2.2, 8-bit."""
    x = np.where(np.isfinite(radiance), np.maximum(radiance, 0.0), 0.0)
    return np.clip(np.round((x / (1.0 + x)) ** (1.0 / 2.2) * 255.0), 0, 255).astype(np.uint8)


def gallery(model_path, directory, size=128, spp=64, seed=1):
    """Renders every tile of ``directory/key.json`` and writes ``directory/gallery-mitsuba.png``
    (5 x 3 tiles of ``size`` pixels, row by row). Returns the (3 size, 5 size, 3) uint8 image."""
    import mitsuba as mi

    if not mi.variant():
        mi.set_variant("scalar_rgb")
    import gpbrdf.mitsuba

    gpbrdf.mitsuba.register()
    directory = pathlib.Path(directory)
    key = json.loads((directory / "key.json").read_text())
    if len(key) != COLUMNS * ROWS:
        raise ValueError(f"{directory / 'key.json'}: {len(key)} tiles, not {COLUMNS * ROWS}")
    image = np.zeros((ROWS * size, COLUMNS * size, 3), np.uint8)
    for entry in key:
        k = int(entry["tile"])
        row, col = divmod(k, COLUMNS)
        tile = tone_map(render(tile_bsdf(model_path, entry), size, spp, seed + k))
        image[row * size:(row + 1) * size, col * size:(col + 1) * size] = tile
    out = directory / "gallery-mitsuba.png"
    mi.Bitmap(image).write(str(out))
    return image


def main():
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("model")
    p.add_argument("dir")
    p.add_argument("--size", type=int, default=128, help="pixels per tile")
    p.add_argument("--spp", type=int, default=64, help="samples per pixel")
    p.add_argument("--seed", type=int, default=1)
    a = p.parse_args()
    gallery(a.model, a.dir, a.size, a.spp, a.seed)
    print(f"rendered {COLUMNS * ROWS} tiles at {a.size}px, {a.spp} spp, to "
          f"{pathlib.Path(a.dir) / 'gallery-mitsuba.png'}")


if __name__ == "__main__":
    main()
