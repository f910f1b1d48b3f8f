"""Type stubs of the extension module behind ``gpbrdf``."""

from os import PathLike
from typing import List, Optional, Sequence, Tuple, TypedDict, Union

import numpy as np
import numpy.typing as npt

_Path = Union[str, PathLike]
_Array = npt.ArrayLike

__version__: str

class _Neighbour(TypedDict):
    name: str
    index: int
    distance: float

class _Projection(TypedDict):
    """What ``Model.project`` returns: the keys of ``gp-train project --json``."""

    input: str
    latent: npt.NDArray[np.float64]
    error: float
    data_space_latent: npt.NDArray[np.float64]
    data_space_error: float
    nearest_material: str
    nearest_error: float
    neighbours: List[_Neighbour]
    outside_valid: float
    unmeasured: float

class Model:
    """A model file, memory-mapped. Raises OSError if it cannot be read, ValueError if it is
    not a valid model."""

    def __init__(self, path: _Path) -> None: ...
    @property
    def latent_dim(self) -> int: ...
    @property
    def names(self) -> list[str]: ...
    @property
    def latent(self) -> npt.NDArray[np.float64]:
        """(N, d) latent points of the training materials."""
    @property
    def attachment_names(self) -> list[str]: ...
    @property
    def table_shape(self) -> Tuple[int, int, int]: ...
    def material(
        self,
        latent: Optional[Sequence[float]] = None,
        name: Optional[str] = None,
        capacity: Optional[int] = None,
        threshold: Optional[float] = None,
        interpolation: Optional[str] = None,
        clamp_negative: Optional[bool] = None,
        bake: Optional[str] = None,
        use_rows: Optional[bool] = None,
    ) -> "Material":
        """The material at ``latent`` or at training material ``name`` (exactly one). Options,
        None for the library's default: ``capacity`` most rows kept (1 to 256; default every
        row, up to 256); ``threshold`` drops rows with |weight| at or below it (finite, ≥ 0;
        default 1e-6); ``interpolation`` "nearest" (default) or "trilinear";
        ``clamp_negative`` (default True); ``bake`` "none" (default), "full" or "lazy" (a baked
        table always clamps); ``use_rows`` reads a basis model's exact rows instead of its basis
        (default False; ValueError for a model written without them). ValueError for a wrong
        latent dimension, NaN, an unknown name or an option out of range."""
    def project(self, table: _Array, evals: int = 400) -> _Projection:
        """Places a measured table in the manifold with gp-train's own projection (what
        ``gp-train project`` runs). ``table`` is laid out as ``read_merl`` returns it: (3, θh,
        θd, φd) physical values with the model's table shape, negative where unmeasured;
        ``evals`` Hooke–Jeeves evaluations per start. Returns the keys of ``gp-train project
        --json`` (``input`` is "table"): ``latent`` ((d,) float64) and ``error``, the physical
        cosine-weighted relative RMSE of the BRDF there over the bins both measure;
        ``data_space_latent`` ((d,) float64) and ``data_space_error``, the Gram search's
        optimum and its data-space error; ``nearest_material``, ``nearest_error``;
        ``neighbours`` (3 dicts of ``name``, ``index``, ``distance``); ``outside_valid``;
        ``unmeasured``. Releases the GIL. ValueError for a wrong shape, NaN, a closed model or
        a model file replaced since it was opened; OSError if a file cannot be written or
        read."""
    def close(self) -> None:
        """Releases the model; its materials keep working."""

class Material:
    """A material at a latent point. Batch calls take (n, 3) arrays (f32 or f64) and release
    the GIL; ValueError for other shapes and for NaN."""

    def eval(self, wo: _Array, wi: _Array) -> npt.NDArray[np.float32]:
        """(n, 3) RGB BRDF values, sr⁻¹, for wo (towards the viewer) and wi (towards the light),
        wo first as in sample and pdf."""
    def sample(
        self, wo: _Array, u: _Array
    ) -> Tuple[npt.NDArray[np.float32], npt.NDArray[np.float32], npt.NDArray[np.float32]]:
        """(wi (n, 3), pdf (n,), weight (n, 3)) for u (n, 2) in [0, 1): one batch C call."""
    def pdf(self, wo: _Array, wi: _Array) -> npt.NDArray[np.float32]:
        """(n,) density over solid angle of sampling wi for wo: one batch C call."""
    def bake(self) -> npt.NDArray[np.float32]:
        """(3, θh, θd, φd) physical table, −1 where the model has no data."""
    def attachment(self, name: str) -> npt.NDArray[np.float32]:
        """Attachment ``name`` at this point, (K,)."""
    def attachment_error_bound(self, name: str) -> float:
        """Bound on the error the dropped rows cause at any value of attachment ``name``."""
    def write_merl(self, path: _Path) -> None:
        """Writes the baked table as a MERL .binary file, atomically."""
    @property
    def row_count(self) -> int:
        """Rows of the model the material kept."""
    @property
    def error_bound_max(self) -> float:
        """Bound on the error the dropped rows cause at any bin, sr⁻¹."""
    @property
    def error_bound_rms(self) -> float:
        """Bound on the RMS over the bins of the error the dropped rows cause, sr⁻¹."""

def read_merl(path: _Path) -> npt.NDArray[np.float64]:
    """(3, θh, θd, φd) physical values of a MERL .binary file, negative where unmeasured."""

def write_merl(path: _Path, table: _Array) -> None:
    """Writes a (3, θh, θd, φd) physical table as a MERL .binary file, atomically."""
