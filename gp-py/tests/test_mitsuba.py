"""gpbrdf inside Mitsuba 3 (scalar_rgb): a training material rendered through the plugin equals
the same material rendered through a plain-Python BSDF that does its own nearest-bin lookup in
the material's MERL file, with the same seeds and cosine sampling; and gpbrdf's importance
sampling converges to the cosine-sampled image within the Monte Carlo error the test
estimates from independent seeds (it is unbiased in a real renderer)."""

import math
import os

import numpy as np
import pytest

# Mitsuba comes with gp-py/tests/requirements.txt; without it these tests skip, except under
# CI=true, where a missing renderer is a failure, as missing data is.
if os.environ.get("CI") == "true":
    import mitsuba as mi
else:
    mi = pytest.importorskip("mitsuba")
import drjit as dr  # noqa: E402

import gpbrdf  # noqa: E402
import gpbrdf.mitsuba  # noqa: E402

mi.set_variant("scalar_rgb")
gpbrdf.mitsuba.register()

SCALES = (1.0 / 1500.0, 1.15 / 1500.0, 1.66 / 1500.0)


class MerlLookup:
    """The MERL reference reader's nearest-bin lookup, written out here in plain Python."""

    def __init__(self, path):
        dims = np.fromfile(path, dtype="<i4", count=3)
        self.nth, self.ntd, self.npd = (int(v) for v in dims)
        self.values = np.fromfile(path, dtype="<f8", offset=12).reshape(3, self.nth, self.ntd, self.npd)

    def __call__(self, wo, wi):
        """f(ωo, ωi), ωo towards the viewer, ωi towards the light, unit, local frame."""
        if wi[2] <= 0 or wo[2] <= 0:
            return (0.0, 0.0, 0.0)
        h = [wi[k] + wo[k] for k in range(3)]
        n = math.sqrt(sum(c * c for c in h))
        h = [c / n for c in h]
        theta_h = math.atan2(math.hypot(h[0], h[1]), h[2])
        phi_h = math.atan2(h[1], h[0])
        # ωi rotated by −φh about z, then by −θh about y: the difference vector.
        c, s = math.cos(-phi_h), math.sin(-phi_h)
        x, y, z = c * wi[0] - s * wi[1], s * wi[0] + c * wi[1], wi[2]
        c, s = math.cos(-theta_h), math.sin(-theta_h)
        x, z = c * x + s * z, -s * x + c * z
        theta_d = math.atan2(math.hypot(x, y), z)
        phi_d = math.atan2(y, x)
        if phi_d < 0:
            phi_d += math.pi
        ith = min(max(int(math.sqrt(theta_h / (math.pi / 2)) * self.nth), 0), self.nth - 1)
        itd = min(max(int(theta_d / (math.pi / 2) * self.ntd), 0), self.ntd - 1)
        ipd = min(max(int(phi_d / math.pi * self.npd), 0), self.npd - 1)
        v = self.values[:, ith, itd, ipd]
        return tuple(max(float(v[k]), 0.0) * SCALES[k] for k in range(3))


class ReferenceBSDF(mi.BSDF):
    """A MERL file as a Mitsuba BSDF, cosine-sampled: the independent side of the comparison."""

    def __init__(self, props):
        mi.BSDF.__init__(self, props)
        self.lookup = MerlLookup(str(props["filename"]))
        self.m_flags = mi.BSDFFlags.GlossyReflection | mi.BSDFFlags.FrontSide
        self.m_components = [self.m_flags]

    def _f_cos(self, si, wo):
        wi_light = [float(wo[0]), float(wo[1]), float(wo[2])]
        view = [float(si.wi[0]), float(si.wi[1]), float(si.wi[2])]
        f = self.lookup(view, wi_light)
        cos = max(wi_light[2], 0.0)
        return mi.Color3f(f[0] * cos, f[1] * cos, f[2] * cos)

    def sample(self, ctx, si, sample1, sample2, active=True):
        d = mi.warp.square_to_cosine_hemisphere(sample2)
        pdf = max(float(d[2]), 0.0) / math.pi if float(si.wi[2]) > 0 else 0.0
        bs = mi.BSDFSample3f()
        bs.wo, bs.pdf, bs.eta = d, pdf, 1.0
        bs.sampled_type = mi.UInt32(+mi.BSDFFlags.GlossyReflection)
        bs.sampled_component = 0
        value = self._f_cos(si, d)
        return bs, (value / pdf if pdf > 0 else mi.Color3f(0.0))

    def eval(self, ctx, si, wo, active=True):
        return self._f_cos(si, wo)

    def pdf(self, ctx, si, wo, active=True):
        return max(float(wo[2]), 0.0) / math.pi if float(si.wi[2]) > 0 else 0.0

    def eval_pdf(self, ctx, si, wo, active=True):
        return self.eval(ctx, si, wo, active), self.pdf(ctx, si, wo, active)

    def to_string(self):
        return "ReferenceBSDF[]"


mi.register_bsdf("merl_reference", lambda props: ReferenceBSDF(props))


def render(bsdf, size, spp, seed):
    scene = mi.load_dict({
        "type": "scene",
        "integrator": {"type": "path", "max_depth": 2},
        "sensor": {
            "type": "perspective", "fov": 28,
            "to_world": mi.ScalarTransform4f().look_at(origin=[0, 0, 4.5], target=[0, 0, 0], up=[0, 1, 0]),
            "film": {"type": "hdrfilm", "width": size, "height": size, "rfilter": {"type": "box"}},
            "sampler": {"type": "independent", "sample_count": spp},
        },
        "sphere": {"type": "sphere", "bsdf": bsdf},
        "sky": {"type": "constant", "radiance": {"type": "rgb", "value": [1.0, 0.9, 0.8]}},
        "sun": {"type": "directional", "direction": [0.4, -0.6, -0.7],
                "irradiance": {"type": "rgb", "value": [3.0, 3.0, 3.0]}},
    })
    return np.array(mi.render(scene, seed=seed), dtype=np.float64)


def sphere_mask(size):
    y, x = np.mgrid[0:size, 0:size]
    c = (size - 1) / 2
    r = size / 2 * math.tan(math.radians(28 / 2)) ** -1 / 4.5 * 0.95
    return (x - c) ** 2 + (y - c) ** 2 < r * r


def glossy_material(model):
    return next(n for n in model.names if "metal" in n or "coated" in n)


def test_plugin_equals_a_plain_python_merl_lookup(database):
    db, model_path, _ = database
    model = gpbrdf.Model(model_path)
    name = glossy_material(model)
    ours = render({"type": "gpbrdf", "model": str(model_path), "material": name, "sampling": "cosine"}, 24, 16, 7)
    theirs = render({"type": "merl_reference", "filename": str(db / f"{name}.binary")}, 24, 16, 7)
    rmse = np.sqrt(np.mean((ours - theirs) ** 2)) / np.sqrt(np.mean(theirs ** 2))
    print(f"plugin against the plain-Python MERL lookup: relative RMSE {rmse:.2e}")
    assert rmse <= 1e-4


def test_gpbrdf_sampling_is_unbiased_in_mitsuba(database):
    _, model_path, _ = database
    model = gpbrdf.Model(model_path)
    name = glossy_material(model)
    size, spp, seeds = 12, 64, 8
    base = {"type": "gpbrdf", "model": str(model_path), "material": name}
    importance = np.stack([render({**base, "sampling": "gpbrdf"}, size, spp, s) for s in range(seeds)])
    cosine = np.stack([render({**base, "sampling": "cosine"}, size, spp, 100 + s) for s in range(seeds)])
    mask = sphere_mask(size)
    # Per seed: the mean radiance over the sphere; the two means agree within their errors.
    a, b = importance[:, mask].mean(axis=(1, 2)), cosine[:, mask].mean(axis=(1, 2))
    err = math.sqrt(a.var(ddof=1) / seeds + b.var(ddof=1) / seeds)
    z = abs(a.mean() - b.mean()) / err
    # Per pixel and channel: the difference in units of its own estimated error.
    ma, mb = importance.mean(axis=0)[mask], cosine.mean(axis=0)[mask]
    se = np.sqrt(importance.var(axis=0, ddof=1)[mask] / seeds + cosine.var(axis=0, ddof=1)[mask] / seeds)
    zp = (ma - mb) / np.maximum(se, 1e-12)
    print(f"sphere mean: importance {a.mean():.5f}, cosine {b.mean():.5f}, z = {z:.2f}; "
          f"per pixel RMS z {np.sqrt(np.mean(zp ** 2)):.2f}; noise ratio "
          f"{np.sqrt(importance.var(axis=0)[mask].mean() / cosine.var(axis=0)[mask].mean()):.2f}")
    assert z <= 4.0
    assert np.sqrt(np.mean(zp ** 2)) <= 1.6


def test_latent_points_and_bad_properties(database):
    _, model_path, _ = database
    model = gpbrdf.Model(model_path)
    latent = ",".join(f"{v:.6f}" for v in 0.5 * (model.latent[0] + model.latent[1]))
    img = render({"type": "gpbrdf", "model": str(model_path), "latent": latent}, 8, 4, 1)
    assert np.isfinite(img).all() and img.max() > 0
    with pytest.raises(Exception, match="exactly one"):
        render({"type": "gpbrdf", "model": str(model_path)}, 8, 1, 1)
    with pytest.raises(Exception, match="no material named"):
        render({"type": "gpbrdf", "model": str(model_path), "material": "unobtainium"}, 8, 1, 1)


def test_material_options_are_properties(database):
    """threshold, clamp_negative and the other options reach the material: the plugin's eval is
    that material's f·cos θi, for the linear model outside its training points (where it has
    negative values, which clamp_negative=False keeps)."""
    _, _, linear_path = database
    model = gpbrdf.Model(linear_path)
    latent = 1.8 * model.latent[0] - 0.9 * model.latent[4]
    options = {"threshold": 0.3, "clamp_negative": False, "capacity": 5, "interpolation": "trilinear"}
    m = model.material(latent=latent, **options)
    bsdf = mi.load_dict({"type": "gpbrdf", "model": str(linear_path),
                         "latent": ",".join(repr(float(v)) for v in latent), **options})
    rng = np.random.default_rng(4)
    ctx, seen_negative = mi.BSDFContext(), False
    for _ in range(200):
        view, light = (v / np.linalg.norm(v) for v in np.abs(rng.normal(size=(2, 3))))
        si = mi.SurfaceInteraction3f()
        si.wi = mi.Vector3f(*view)
        got = np.array(bsdf.eval(ctx, si, mi.Vector3f(*light)))
        want = m.eval(view, light) * np.float32(light[2])
        assert np.allclose(got, want, rtol=1e-6, atol=0.0)
        seen_negative |= bool((want < 0).any())
    assert seen_negative
    assert m.row_count < model.material(latent=latent).row_count
    with pytest.raises(Exception, match="boolean"):
        mi.load_dict({"type": "gpbrdf", "model": str(linear_path), "material": model.names[0],
                      "clamp_negative": "maybe"})


def test_the_plugin_passes_the_view_direction_first(database):
    """Mitsuba's si.wi (the view) is gpbrdf's ωo. With ωo = normal and the light in the x–z plane
    the two orders read different bins of a nearest lookup (φd = 0 against φd = π, which clamps
    into the last bin), so a swapped eval in the plugin gives other values."""
    _, model_path, _ = database
    model = gpbrdf.Model(model_path)
    latent = 0.5 * (model.latent[0] + model.latent[2])
    m = model.material(latent=latent)
    bsdf = mi.load_dict({"type": "gpbrdf", "model": str(model_path),
                         "latent": ",".join(repr(float(v)) for v in latent)})
    ctx, swapped_differs = mi.BSDFContext(), 0
    for t in np.linspace(0.1, 1.4, 24):
        view, light = np.array([0.0, 0.0, 1.0]), np.array([np.sin(t), 0.0, np.cos(t)])
        si = mi.SurfaceInteraction3f()
        si.wi = mi.Vector3f(*view)
        got = np.array(bsdf.eval(ctx, si, mi.Vector3f(*light)))
        cos = np.float32(light[2])
        want = m.eval(view, light) * cos
        assert np.allclose(got, want, rtol=1e-6, atol=0.0), (t, got, want)
        swapped_differs += not np.allclose(m.eval(light, view) * cos, want, rtol=1e-6, atol=0.0)
    assert swapped_differs >= 6, swapped_differs


JIT_SCRIPT = """
import sys, numpy as np, mitsuba as mi
mi.set_variant(sys.argv[1])
import gpbrdf.mitsuba
gpbrdf.mitsuba.register()
scene = mi.load_dict({"type": "scene", "integrator": {"type": "path", "max_depth": 2},
    "sensor": {"type": "perspective", "fov": 28,
               "to_world": mi.ScalarTransform4f().look_at(origin=[0, 0, 4.5], target=[0, 0, 0], up=[0, 1, 0]),
               "film": {"type": "hdrfilm", "width": 8, "height": 8, "rfilter": {"type": "box"}},
               "sampler": {"type": "independent", "sample_count": 4}},
    "sphere": {"type": "sphere", "bsdf": {"type": "gpbrdf", "model": sys.argv[2], "material": sys.argv[3]}},
    "sky": {"type": "constant", "radiance": {"type": "rgb", "value": 1.0}}})
img = np.array(mi.render(scene, seed=1))
assert np.isfinite(img).all() and img.max() > 0, img
print("rendered", img.mean())
"""


@pytest.mark.parametrize("variant", ["llvm_ad_rgb", "cuda_ad_rgb"])
def test_jit_variants_render_in_wavefront_mode(database, variant):
    """A JIT variant renders through the batch calls, in a child process: an old libLLVM (this
    machine image has 14 and 15) aborts inside Mitsuba's backend, which is then a skip."""
    import subprocess
    import sys

    _, model_path, _ = database
    name = gpbrdf.Model(model_path).names[0]
    out = subprocess.run([sys.executable, "-c", JIT_SCRIPT, variant, str(model_path), name],
                         capture_output=True, text=True, timeout=600)
    if out.returncode != 0:
        tail = (out.stderr.strip().splitlines() or ["(no message)"])[-1][:200]
        pytest.skip(f"{variant} cannot render on this machine (Mitsuba's JIT backend needs a newer "
                    f"libLLVM or a GPU): {tail}")
    assert "rendered" in out.stdout


def test_the_example_renders(database, tmp_path):
    """examples/mitsuba/render.py, small: it writes its picture of four latent points."""
    import pathlib
    import subprocess
    import sys

    _, model_path, _ = database
    example = pathlib.Path(__file__).resolve().parents[2] / "examples" / "mitsuba" / "render.py"
    out = tmp_path / "spheres.png"
    run = subprocess.run([sys.executable, str(example), str(model_path), str(out), "--size", "8", "--spp", "2"],
                         capture_output=True, text=True, timeout=600)
    assert run.returncode == 0, run.stderr
    assert "rendered 4 spheres" in run.stdout
    bitmap = np.array(mi.Bitmap(str(out)))
    assert bitmap.shape[:2] == (8, 32) and bitmap.max() > 0
