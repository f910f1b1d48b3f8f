"""gpbrdf.gallery: the Mitsuba rendering of ``gp-train gallery``'s fifteen tiles. The grid has the
shape of gp-train's; a measured tile, rendered by Mitsuba through the plugin from the key's name,
equals the same scene rendered with a plain-Python BSDF doing its own nearest-bin lookup in that
material's MERL file (test_mitsuba.py's reference), with the same seed and cosine sampling; and
every tile's mean colour lies within a stated tolerance of gp-train's own render of it."""

import json
import os
import subprocess
import sys

import numpy as np
import pytest

# As test_mitsuba.py: a missing Mitsuba is a skip, except under CI=true, where it is a failure.
if os.environ.get("CI") == "true":
    import mitsuba as mi
else:
    mi = pytest.importorskip("mitsuba")

from conftest import gp_train  # noqa: E402
from test_mitsuba import ReferenceBSDF  # noqa: E402,F401  (registers "merl_reference")

import gpbrdf.gallery  # noqa: E402

SIZE = 16


@pytest.fixture(scope="module")
def drawn(database, tmp_path_factory):
    """(database folder, model, gallery folder with gp-train's and Mitsuba's grids)."""
    db, model_path, _ = database
    out = tmp_path_factory.mktemp("gallery")
    gp_train("gallery", model_path, "--out", out, "--size", SIZE, "--classifier-points", 12, "--seed", 4)
    run = subprocess.run([sys.executable, "-m", "gpbrdf.gallery", str(model_path), str(out),
                          "--size", str(SIZE), "--spp", "32"], capture_output=True, text=True, timeout=900)
    assert run.returncode == 0, run.stderr
    assert "rendered 15 tiles" in run.stdout
    return db, model_path, out


def tiles(image):
    return [image[r * SIZE:(r + 1) * SIZE, c * SIZE:(c + 1) * SIZE].astype(np.float64)
            for r in range(gpbrdf.gallery.ROWS) for c in range(gpbrdf.gallery.COLUMNS)]


def test_the_grid_has_gp_trains_shape(drawn):
    _, _, out = drawn
    ours = np.array(mi.Bitmap(str(out / "gallery-mitsuba.png")))
    theirs = np.array(mi.Bitmap(str(out / "gallery.png")))
    assert ours.shape == theirs.shape == (3 * SIZE, 5 * SIZE, 3)
    assert all(t.max() > 0 for t in tiles(ours))


def test_a_measured_tile_is_its_merl_file(drawn):
    db, model_path, out = drawn
    key = json.loads((out / "key.json").read_text())
    entry = next(e for e in key if e["kind"] == "measured")
    bsdf = gpbrdf.gallery.tile_bsdf(model_path, entry, interpolation="nearest", sampling="cosine")
    ours = gpbrdf.gallery.render(bsdf, SIZE, 8, 3)
    theirs = gpbrdf.gallery.render({"type": "merl_reference", "filename": str(db / f"{entry['name']}.binary")},
                                   SIZE, 8, 3)
    rmse = np.sqrt(np.mean((ours - theirs) ** 2)) / np.sqrt(np.mean(theirs ** 2))
    print(f"tile {entry['tile']} ({entry['name']}) against the plain-Python MERL lookup: relative RMSE {rmse:.2e}")
    assert rmse <= 1e-4


def test_tiles_look_like_gp_trains(drawn):
    """The same spheres under the same lights and dome, both integrated by importance sampling
    (gp-train's of the BRDF, 16 directions per sub-pixel; Mitsuba's at its spp), Mitsuba
    interpolating the dome's texels, so the tone-mapped means of a tile
    agree within 12 of 255 levels per channel, and the tiles' brightnesses go together."""
    _, _, out = drawn
    ours = tiles(np.array(mi.Bitmap(str(out / "gallery-mitsuba.png"))))
    theirs = tiles(np.array(mi.Bitmap(str(out / "gallery.png"))))
    a = np.array([t.reshape(-1, 3).mean(axis=0) for t in ours])
    b = np.array([t.reshape(-1, 3).mean(axis=0) for t in theirs])
    print("largest difference of tile means:", np.abs(a - b).max(), "levels")
    assert np.abs(a - b).max() <= 12.0
    assert np.corrcoef(a.sum(axis=1), b.sum(axis=1))[0, 1] >= 0.95
