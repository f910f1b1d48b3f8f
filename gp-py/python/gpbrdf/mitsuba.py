"""A Mitsuba 3 BSDF of type ``"gpbrdf"``: any point of a gpbrdf model in a real renderer.

::

    import mitsuba as mi
    mi.set_variant("scalar_rgb")
    import gpbrdf.mitsuba
    gpbrdf.mitsuba.register()
    bsdf = {"type": "gpbrdf", "model": "model.gpb", "material": "gold-metallic-paint"}
    # or "latent": "0.1,-0.4"; optional, as Model.material takes them: "capacity" (int),
    # "threshold" (float), "interpolation" ("nearest", "trilinear"), "clamp_negative" (bool)
    # and "bake" ("none", "full", "lazy"); and "sampling" ("gpbrdf", the default, or "cosine").

Mitsuba's conventions are translated: its ``si.wi`` points towards the viewer (gpbrdf's ωo),
the direction it samples or evaluates points towards the light (gpbrdf's ωi), both in the
local frame, and its ``eval`` includes the cosine foreshortening, as its sample weight does.

Variants: in ``scalar_rgb`` every call is one direction pair. In the JIT variants
(``llvm_ad_rgb``, ``cuda_ad_rgb``) the BSDF works in wavefront mode: it converts the whole
wavefront to numpy and makes one batch call into libgpbrdf per method (``eval_pdf`` converts
its directions once for both), which needs symbolic calls and loops off,
``dr.set_flag(dr.JitFlag.SymbolicCalls, False)`` and ``dr.set_flag(dr.JitFlag.SymbolicLoops,
False)`` (``register`` sets both when the variant is a JIT one). gpbrdf's values are not
differentiable.
"""

import numpy as np

import gpbrdf


def _is_jit(mi):
    return not mi.variant().startswith("scalar")


def _rows(v, width):
    """A Mitsuba vector (scalar or wavefront) as an (n, width) float32 array."""
    a = np.asarray(v, dtype=np.float32)
    if a.ndim == 1:
        return a.reshape(1, width)
    return np.ascontiguousarray(a.reshape(width, -1).T)


def _cosine_pdf(light):
    """The density of cosine-weighted hemisphere sampling at the (n, 3) directions ``light``."""
    return np.maximum(light[:, 2], 0.0) / np.pi


def _bool(v):
    """A boolean property: a bool, or the strings "true" and "false" (as XML writes them)."""
    if isinstance(v, str):
        if v.lower() not in ("true", "false"):
            raise ValueError(f'gpbrdf BSDF: a boolean is "true" or "false", not {v!r}')
        return v.lower() == "true"
    return bool(v)


# Model.material's options as BSDF properties, each with what converts Mitsuba's value.
_OPTIONS = {"capacity": int, "threshold": float, "interpolation": str, "clamp_negative": _bool,
            "bake": str}


def register():
    """Registers the ``"gpbrdf"`` BSDF with Mitsuba (a variant must be set first)."""
    import drjit as dr
    import mitsuba as mi

    if _is_jit(mi):
        for flag in ("SymbolicCalls", "SymbolicLoops", "VCallRecord", "LoopRecord"):
            if hasattr(dr.JitFlag, flag):
                dr.set_flag(getattr(dr.JitFlag, flag), False)

    class GpbrdfBSDF(mi.BSDF):
        """A gpbrdf material as a Mitsuba BSDF (see the module's docs)."""

        def __init__(self, props):
            mi.BSDF.__init__(self, props)
            path = str(props["model"])
            self._model = gpbrdf.Model(path)
            options = {k: kind(props[k]) for k, kind in _OPTIONS.items() if k in props}
            if ("material" in props) == ("latent" in props):
                raise ValueError('gpbrdf BSDF: give exactly one of "material" and "latent"')
            if "material" in props:
                point = {"name": str(props["material"])}
            else:
                point = {"latent": [float(x) for x in str(props["latent"]).split(",")]}
            self._material = self._model.material(**point, **options)
            self._sampling = str(props["sampling"]) if ("sampling" in props) else "gpbrdf"
            if self._sampling not in ("gpbrdf", "cosine"):
                raise ValueError('gpbrdf BSDF: "sampling" is "gpbrdf" or "cosine"')
            self.m_flags = mi.BSDFFlags.GlossyReflection | mi.BSDFFlags.FrontSide
            self.m_components = [self.m_flags]
            self._jit = _is_jit(mi)

        def _out(self, rgb):
            if self._jit:
                return mi.Color3f(rgb[:, 0], rgb[:, 1], rgb[:, 2])
            return mi.Color3f(float(rgb[0, 0]), float(rgb[0, 1]), float(rgb[0, 2]))

        def _scalar(self, v):
            return mi.Float(v) if self._jit else float(v[0])

        def _f_cos(self, view, light):
            """f(ωo = view, ωi = light) · cos θ(light), (n, 3) rows: Mitsuba's eval."""
            rgb = self._material.eval(view, light)
            cos = np.maximum(light[:, 2], 0.0) * (view[:, 2] > 0)
            return rgb * cos[:, None]

        def _pdf(self, view, light):
            """The density of ``sample`` drawing ``light`` for ``view``, (n, 3) rows."""
            if self._sampling == "cosine":
                return (_cosine_pdf(light) * (view[:, 2] > 0)).astype(np.float32)
            return self._material.pdf(view, light)

        def sample(self, ctx, si, sample1, sample2, active=True):
            view = _rows(si.wi, 3)
            u = _rows(sample2, 2)
            if self._sampling == "cosine":
                d = mi.warp.square_to_cosine_hemisphere(sample2)
                light = _rows(d, 3)
                pdf = _cosine_pdf(light)
                f_cos = self._f_cos(view, light)
                with np.errstate(divide="ignore", invalid="ignore"):
                    weight = np.where(pdf[:, None] > 0, f_cos / pdf[:, None], 0.0)
            else:
                light, pdf, weight = self._material.sample(view, u)
            pdf = pdf * (view[:, 2] > 0)
            weight = weight * (pdf[:, None] > 0)
            bs = mi.BSDFSample3f()
            if self._jit:
                bs.wo = mi.Vector3f(light[:, 0], light[:, 1], light[:, 2])
            else:
                bs.wo = mi.Vector3f(float(light[0, 0]), float(light[0, 1]), float(light[0, 2]))
            bs.pdf = self._scalar(pdf.astype(np.float32))
            bs.eta = 1.0
            bs.sampled_type = mi.UInt32(+mi.BSDFFlags.GlossyReflection)
            bs.sampled_component = 0
            return bs, self._out(weight.astype(np.float32))

        def eval(self, ctx, si, wo, active=True):
            return self._out(self._f_cos(_rows(si.wi, 3), _rows(wo, 3)).astype(np.float32))

        def pdf(self, ctx, si, wo, active=True):
            return self._scalar(self._pdf(_rows(si.wi, 3), _rows(wo, 3)))

        def eval_pdf(self, ctx, si, wo, active=True):
            view, light = _rows(si.wi, 3), _rows(wo, 3)
            f_cos = self._f_cos(view, light).astype(np.float32)
            return self._out(f_cos), self._scalar(self._pdf(view, light))

        def to_string(self):
            return "GpbrdfBSDF[]"

    mi.register_bsdf("gpbrdf", lambda props: GpbrdfBSDF(props))
