"""Type stubs of the extension module behind ``gpbrdf``."""

from os import PathLike
from typing import Optional, Sequence, Tuple, Union

import numpy as np
import numpy.typing as npt

_Path = Union[str, PathLike]
_Array = npt.ArrayLike

__version__: str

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
        bake: Optional[str] = None,
        interpolation: Optional[str] = None,
    ) -> "Material":
        """The material at ``latent`` or at training material ``name``. ``bake``: "none",
        "full" or "lazy"; ``interpolation``: "nearest" or "trilinear". ValueError for a wrong
        latent dimension, NaN, an unknown name or option."""
    def close(self) -> None:
        """Releases the model; its materials keep working."""

class Material:
    """A material at a latent point. Batch calls take (n, 3) arrays (f32 or f64) and release
    the GIL; ValueError for other shapes and for NaN."""

    def eval(self, wi: _Array, wo: _Array) -> npt.NDArray[np.float32]:
        """(n, 3) RGB BRDF values, sr⁻¹."""
    def sample(
        self, wo: _Array, u: _Array
    ) -> Tuple[npt.NDArray[np.float32], npt.NDArray[np.float32], npt.NDArray[np.float32]]:
        """(wi (n, 3), pdf (n,), weight (n, 3)) for u (n, 2) in [0, 1)."""
    def pdf(self, wo: _Array, wi: _Array) -> npt.NDArray[np.float32]:
        """(n,) density over solid angle of sampling wi for wo."""
    def bake(self) -> npt.NDArray[np.float32]:
        """(3, θh, θd, φd) physical table, −1 where the model has no data."""
    def attachment(self, name: str) -> npt.NDArray[np.float32]:
        """Attachment ``name`` at this point, (K,)."""
    def write_merl(self, path: _Path) -> None: ...
    @property
    def row_count(self) -> int: ...
    @property
    def error_bound(self) -> float: ...

def read_merl(path: _Path) -> npt.NDArray[np.float64]:
    """(3, θh, θd, φd) physical values of a MERL .binary file, negative where unmeasured."""

def write_merl(path: _Path, table: _Array) -> None:
    """Writes a (3, θh, θd, φd) physical table as a MERL .binary file, atomically."""
