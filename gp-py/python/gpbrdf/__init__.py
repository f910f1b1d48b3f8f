"""gpbrdf: measured-BRDF manifolds (Soler, Subr & Nowrouzezahrai 2018) from Python.

A model (``.gpb``, written by ``gp-train fit``) holds N measured materials placed in a latent
space; any latent point is a material. Evaluate and sample it in batches from numpy::

    import numpy as np, gpbrdf
    model = gpbrdf.Model("model.gpb")
    m = model.material(latent=model.latent[0] * 0.5 + model.latent[1] * 0.5)
    wo, wi = np.array([[0.2, -0.1, 0.97]]), np.array([[0, 0.3, 0.95]])
    rgb = m.eval(wo, wi)                                        # (1, 3) float32
    wi, pdf, weight = m.sample(wo, np.random.rand(1, 2))

Directions are in the local shading frame (z = normal): ``wo`` towards the viewer, ``wi``
towards the light, and every call takes ``wo`` first: ``eval(wo, wi)``, ``sample(wo, u)``,
``pdf(wo, wi)``. Every call goes through libgpbrdf's C API, so the values are those a C or
C++ renderer gets. ``gpbrdf.mitsuba.register()`` adds a Mitsuba 3 BSDF of type ``"gpbrdf"``.
"""

from ._gpbrdf import Material, Model, __version__, read_merl, write_merl

__all__ = ["Model", "Material", "read_merl", "write_merl", "__version__"]
