"""Model.material's options (those of Rust's MaterialOptions and C's GpbMaterialOptions), each
against libgpbrdf's C API made with the same options through ctypes: the same rows, bounds and
values, bit for bit."""

import math

import numpy as np
import pytest

import gpbrdf
from conftest import directions


def bits(a):
    return np.ascontiguousarray(a, dtype=np.float32).view(np.uint32)


def equal_to_c(m, c, c_api, n=3000, seed=0):
    """m (Python) and c (ctypes) agree on rows, bounds, eval, sample and pdf, bit for bit."""
    assert m.row_count == c_api.lib.gpb_material_row_count(c)
    assert m.error_bound_max == c_api.lib.gpb_material_error_bound_max(c)
    assert m.error_bound_rms == c_api.lib.gpb_material_error_bound_rms(c)
    assert m.attachment_error_bound("albedo") == c_api.lib.gpb_material_attachment_error_bound(c, 0)
    wi, wo = directions(n, seed + 1), directions(n, seed + 2)
    assert np.array_equal(bits(m.eval(wo, wi)), bits(c_api.eval(c, wo, wi)))
    u = np.random.default_rng(seed + 3).random((n, 2), dtype=np.float32)
    got, want = m.sample(wo, u), c_api.sample(c, wo, u)
    for g, w in zip(got, want):
        assert np.array_equal(bits(g), bits(w))
    assert np.array_equal(bits(m.pdf(wo, got[0])), bits(c_api.pdf(c, wo, got[0])))


OPTIONS = [
    {"capacity": 3},
    {"threshold": 0.3},
    {"threshold": 0.0},
    {"interpolation": "trilinear"},
    {"clamp_negative": False},
    {"clamp_negative": False, "bake": "full"},
    {"capacity": 4, "threshold": 0.01, "interpolation": "trilinear", "clamp_negative": False,
     "bake": "lazy"},
]


@pytest.mark.parametrize("options", OPTIONS, ids=lambda o: ",".join(f"{k}={v}" for k, v in o.items()))
@pytest.mark.parametrize("which", ["default", "linear"])
def test_each_option_equals_the_c_api_at_the_same_option(database, c_api, options, which):
    _, model_path, linear_path = database
    path = model_path if which == "default" else linear_path
    model = gpbrdf.Model(path)
    # Outside the training points, where the weights spread and the linear model goes negative.
    latent = 1.8 * model.latent[0] - 0.9 * model.latent[4]
    m = model.material(latent=latent, **options)
    c = c_api.material(path, latent, **options)
    try:
        equal_to_c(m, c, c_api)
    finally:
        c_api.lib.gpb_material_free(c)


def test_the_options_change_what_they_say(database):
    """Each option does something at this point, so the comparisons above test it."""
    _, _, linear_path = database
    model = gpbrdf.Model(linear_path)
    latent = 1.8 * model.latent[0] - 0.9 * model.latent[4]
    wi, wo = directions(20000, 5), directions(20000, 6)
    default = model.material(latent=latent)
    # threshold: rows with small weights are dropped (the default, 1e-6, already drops the far
    # material's), and the bound says by how much.
    every = model.material(latent=latent, threshold=0.0)
    assert every.row_count == 6 and every.error_bound_max == 0.0 and every.error_bound_rms == 0.0
    assert every.attachment_error_bound("albedo") == 0.0
    assert default.row_count == 5 and 0 < default.error_bound_max < 1e-3
    dropped = model.material(latent=latent, threshold=0.3)
    assert dropped.row_count == 4 and dropped.error_bound_max > default.error_bound_max
    assert 0 < dropped.error_bound_rms <= dropped.error_bound_max
    assert dropped.attachment_error_bound("albedo") > 0
    unclamped_every = model.material(latent=latent, threshold=0.0, clamp_negative=False)
    err = np.abs(model.material(latent=latent, threshold=0.3, clamp_negative=False).eval(wo, wi)
                 - unclamped_every.eval(wo, wi)).max()
    assert 0 < err <= dropped.error_bound_max * (1 + 1e-5)
    # capacity: at most that many rows.
    assert model.material(latent=latent, capacity=3).row_count == 3
    # clamp_negative: between materials the linear model has negative values; clamping hides them.
    unclamped = model.material(latent=latent, clamp_negative=False).eval(wo, wi)
    clamped = default.eval(wo, wi)
    assert (unclamped < 0).any() and (clamped >= 0).all()
    assert np.array_equal(np.maximum(unclamped, 0), clamped)
    # A baked table always clamps.
    assert (model.material(latent=latent, clamp_negative=False, bake="full").eval(wo, wi) >= 0).all()
    # interpolation: trilinear blends neighbouring bins.
    assert not np.array_equal(model.material(latent=latent, interpolation="trilinear").eval(wo, wi),
                              clamped)


def test_given_defaults_are_the_defaults(database):
    _, model_path, _ = database
    model = gpbrdf.Model(model_path)
    latent = 0.3 * model.latent[1] + 0.7 * model.latent[2]
    wi, wo = directions(2000, 8), directions(2000, 9)
    want = model.material(latent=latent).eval(wo, wi)
    explicit = model.material(latent=latent, capacity=256, threshold=1e-6, interpolation="nearest",
                              clamp_negative=True, bake="none")
    assert np.array_equal(bits(explicit.eval(wo, wi)), bits(want))


@pytest.mark.parametrize("options, error, match", [
    ({"threshold": -0.1}, ValueError, "threshold"),
    ({"threshold": math.nan}, ValueError, "threshold"),
    ({"threshold": math.inf}, ValueError, "threshold"),
    ({"capacity": 0}, ValueError, "capacity"),
    ({"capacity": 257}, ValueError, "capacity"),
    ({"capacity": -1}, OverflowError, None),
    ({"interpolation": "cubic"}, ValueError, "interpolation"),
    ({"bake": "sometimes"}, ValueError, "bake"),
    ({"clamp_negative": "no"}, TypeError, None),
])
def test_bad_options_raise(database, options, error, match):
    _, model_path, _ = database
    model = gpbrdf.Model(model_path)
    with pytest.raises(error, match=match):
        model.material(latent=[0.0, 0.0], **options)
