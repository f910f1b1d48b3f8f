"""Shared fixtures: a small synthetic database and its model, made with the repository's own
gp-train (``$GPBRDF_GP_TRAIN``, else target/release or target/debug), and libgpbrdf's shared
library for comparisons through ctypes (``$GPBRDF_LIB``, else found the same way)."""

import ctypes
import os
import pathlib
import subprocess

import numpy as np
import pytest

ROOT = pathlib.Path(__file__).resolve().parents[2]


def _built(name, env):
    if os.environ.get(env):
        return pathlib.Path(os.environ[env])
    for profile in ("release", "debug"):
        p = ROOT / "target" / profile / name
        if p.exists():
            return p
    pytest.fail(f"{name} is not built: run `cargo build --release -p gp-train -p gp-ffi` or set {env}")


def gp_train(*args):
    out = subprocess.run([str(_built("gp-train", "GPBRDF_GP_TRAIN")), "--quiet", *map(str, args)],
                         capture_output=True, text=True)
    assert out.returncode == 0, out.stderr
    return out.stdout


@pytest.fixture(scope="session")
def database(tmp_path_factory):
    """(folder of 6 synthetic MERL tables at 16x16x32, the default model of them, its linear twin)."""
    root = tmp_path_factory.mktemp("gpbrdf")
    db = root / "db"
    gp_train("synth", "--out", db, "--count", "6", "--seed", "3", "--resolution", "16x16x32")
    model = root / "m.gpb"
    gp_train("fit", db, "--out", model, "--dim", "2", "--max-evals", "300")
    linear = root / "lin.gpb"
    gp_train("fit", db, "--out", linear, "--dim", "2", "--max-evals", "300", "--space", "linear",
             "--placement-weight", "none")
    return db, model, linear


class Options(ctypes.Structure):
    """GpbMaterialOptions, as include/gpbrdf.h declares it."""

    _fields_ = [("struct_size", ctypes.c_size_t), ("capacity", ctypes.c_size_t),
                ("threshold", ctypes.c_double),
                ("interpolation", ctypes.c_uint32), ("bake", ctypes.c_uint32),
                ("clamp_negative", ctypes.c_bool), ("use_rows", ctypes.c_bool),
                ("reserved", ctypes.c_uint8 * 6)]


BAKES = {"none": 0, "full": 1, "lazy": 2}
INTERPOLATIONS = {"nearest": 0, "trilinear": 1}


class CApi:
    """libgpbrdf through ctypes: the reference the Python calls must equal bit for bit."""

    def __init__(self):
        lib = ctypes.CDLL(str(_built("libgpbrdf.so", "GPBRDF_LIB")))
        P = ctypes.c_void_p
        F = ctypes.POINTER(ctypes.c_float)
        D = ctypes.POINTER(ctypes.c_double)
        Z = ctypes.c_size_t
        lib.gpb_model_open.argtypes = [ctypes.c_char_p, ctypes.POINTER(P)]
        lib.gpb_model_open.restype = ctypes.c_uint32
        lib.gpb_model_free.argtypes = [P]
        lib.gpb_material_options_init.argtypes = [ctypes.POINTER(Options), Z]
        lib.gpb_material_options_init.restype = ctypes.c_uint32
        lib.gpb_material_new.argtypes = [P, D, Z, ctypes.POINTER(Options), ctypes.POINTER(P)]
        lib.gpb_material_new.restype = ctypes.c_uint32
        lib.gpb_material_free.argtypes = [P]
        lib.gpb_material_eval_batch.argtypes = [P, ctypes.c_size_t, F, F, F]
        lib.gpb_material_eval_batch.restype = ctypes.c_uint32
        lib.gpb_material_sample.argtypes = [P, F, F, F, F, F]
        lib.gpb_material_sample.restype = ctypes.c_uint32
        lib.gpb_material_pdf.argtypes = [P, F, F]
        lib.gpb_material_pdf.restype = ctypes.c_float
        lib.gpb_material_row_count.argtypes = [P]
        lib.gpb_material_row_count.restype = Z
        for bound in ("max", "rms"):
            f = getattr(lib, f"gpb_material_error_bound_{bound}")
            f.argtypes, f.restype = [P], ctypes.c_double
        lib.gpb_material_attachment_error_bound.argtypes = [P, Z]
        lib.gpb_material_attachment_error_bound.restype = ctypes.c_double
        self.lib = lib

    @staticmethod
    def ptr(a):
        return a.ctypes.data_as(ctypes.POINTER(ctypes.c_float))

    def material(self, model_path, latent, bake="none", interpolation="nearest", **fields):
        """The material at ``latent`` with the default options but those given (``fields``:
        ``capacity``, ``threshold``, ``clamp_negative``, set as they are)."""
        model = ctypes.c_void_p()
        assert self.lib.gpb_model_open(str(model_path).encode(), ctypes.byref(model)) == 0
        latent = np.ascontiguousarray(latent, dtype=np.float64)
        options = Options()
        assert self.lib.gpb_material_options_init(ctypes.byref(options), ctypes.sizeof(Options)) == 0
        options.bake = BAKES[bake]
        options.interpolation = INTERPOLATIONS[interpolation]
        for field, value in fields.items():
            setattr(options, field, value)
        m = ctypes.c_void_p()
        status = self.lib.gpb_material_new(model, latent.ctypes.data_as(ctypes.POINTER(ctypes.c_double)),
                                           len(latent), ctypes.byref(options),
                                           ctypes.byref(m))
        assert status == 0
        self.lib.gpb_model_free(model)
        return m

    def eval(self, m, wo, wi):
        wo, wi = (np.ascontiguousarray(a, dtype=np.float32) for a in (wo, wi))
        out = np.zeros_like(wo)
        assert self.lib.gpb_material_eval_batch(m, len(wo), self.ptr(wo), self.ptr(wi), self.ptr(out)) == 0
        return out

    def sample(self, m, wo, u):
        wo, u = (np.ascontiguousarray(a, dtype=np.float32) for a in (wo, u))
        wi, pdf, weight = np.zeros_like(wo), np.zeros(len(wo), np.float32), np.zeros_like(wo)
        for k in range(len(wo)):
            assert self.lib.gpb_material_sample(m, self.ptr(wo[k]), self.ptr(u[k]), self.ptr(wi[k]),
                                                self.ptr(pdf[k:k + 1]), self.ptr(weight[k])) == 0
        return wi, pdf, weight

    def pdf(self, m, wo, wi):
        wo, wi = (np.ascontiguousarray(a, dtype=np.float32) for a in (wo, wi))
        return np.array([self.lib.gpb_material_pdf(m, self.ptr(wo[k]), self.ptr(wi[k]))
                         for k in range(len(wo))], dtype=np.float32)


@pytest.fixture(scope="session")
def c_api():
    return CApi()


def directions(n, seed):
    """n random unit directions in the upper hemisphere, and some below it and at grazing angles."""
    rng = np.random.default_rng(seed)
    v = rng.normal(size=(n, 3))
    v[:, 2] = np.abs(v[:, 2])
    v[: n // 20, 2] *= -1.0
    v[n // 20: n // 10, 2] = 1e-4
    return (v / np.linalg.norm(v, axis=1, keepdims=True)).astype(np.float32)
