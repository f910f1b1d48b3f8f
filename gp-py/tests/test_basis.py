"""Basis models through Python like any other model: ``gp-train convert --basis K`` of the
session's models. At K = N − 1 a material equals the exact model's to f32 rounding; at every K
it equals libgpbrdf's C API made with the same options, bit for bit; ``use_rows`` reads the kept
rows (the exact model's values, bit for bit) and is a ValueError without them."""

import numpy as np
import pytest

import gpbrdf
from conftest import directions, gp_train
from test_options import bits, equal_to_c


@pytest.fixture(scope="module")
def basis_models(database, tmp_path_factory):
    """(exact model path, {K: basis model path without rows}, K = N − 1 with its rows kept)."""
    _, model_path, _ = database
    root = tmp_path_factory.mktemp("basis")
    n = len(gpbrdf.Model(model_path).names)
    paths = {}
    for k in (2, n - 1):
        paths[k] = root / f"b{k}.gpb"
        gp_train("convert", model_path, "--out", paths[k], "--basis", k)
    kept = root / "kept.gpb"
    gp_train("convert", model_path, "--out", kept, "--basis", 2, "--keep-rows")
    return model_path, paths, kept


def test_the_full_basis_is_the_exact_model(basis_models):
    exact_path, paths, _ = basis_models
    exact = gpbrdf.Model(exact_path)
    full = gpbrdf.Model(paths[max(paths)])
    wi, wo = directions(4000, 21), directions(4000, 22)
    for latent in (exact.latent[0], 0.4 * exact.latent[1] + 0.6 * exact.latent[3]):
        want = exact.material(latent=latent).eval(wo, wi)
        got = full.material(latent=latent).eval(wo, wi)
        scale = np.abs(want).max()
        assert np.abs(got - want).max() <= 1e-5 * scale


@pytest.mark.parametrize("options", [{}, {"interpolation": "trilinear"}, {"bake": "full"}],
                         ids=["default", "trilinear", "baked"])
def test_a_basis_material_equals_the_c_api(basis_models, c_api, options):
    _, paths, _ = basis_models
    path = paths[2]
    model = gpbrdf.Model(path)
    latent = 0.5 * model.latent[0] + 0.5 * model.latent[2]
    m = model.material(latent=latent, **options)
    c = c_api.material(path, latent, **options)
    try:
        equal_to_c(m, c, c_api)
    finally:
        c_api.lib.gpb_material_free(c)


def test_use_rows_reads_the_kept_rows(basis_models):
    exact_path, paths, kept_path = basis_models
    exact, kept = gpbrdf.Model(exact_path), gpbrdf.Model(kept_path)
    latent = 0.3 * exact.latent[1] + 0.7 * exact.latent[4]
    wi, wo = directions(3000, 31), directions(3000, 32)
    want = exact.material(latent=latent).eval(wo, wi)
    assert np.array_equal(bits(kept.material(latent=latent, use_rows=True).eval(wo, wi)), bits(want))
    assert not np.array_equal(bits(kept.material(latent=latent).eval(wo, wi)), bits(want))
    with pytest.raises(ValueError, match="rows"):
        gpbrdf.Model(paths[2]).material(latent=latent, use_rows=True)
