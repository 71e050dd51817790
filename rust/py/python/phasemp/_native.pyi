"""Type stubs of the native module ``phasemp._native`` (see ``phasemp``)."""

import os
from collections.abc import Callable, Sequence
from typing import final

import numpy as np
import numpy.typing as npt

__version__: str
__all__ = [
    "BoneMapError",
    "BvhError",
    "CancelToken",
    "Cancelled",
    "InputError",
    "ModelError",
    "Motion",
    "PhaseMPError",
    "Skeleton",
    "__version__",
    "_panic_for_tests",
    "bezier",
    "butterworth",
    "bvh_string",
    "canonical_required",
    "canonical_skeleton",
    "detect_preset",
    "interp",
    "load_bvh",
    "parse_bvh",
    "preset_bone_map",
    "preset_scale",
    "preset_scores",
    "presets",
    "resample",
    "retarget",
    "save_bvh",
    "savgol",
    "to_canonical",
    "validate_bone_map",
]

_Progress = Callable[[float], None]
_ArrayLike = npt.ArrayLike

class PhaseMPError(Exception):
    """Base class of every error raised by phasemp."""

class BvhError(PhaseMPError):
    """A BVH file could not be read, parsed or written."""

class BoneMapError(PhaseMPError):
    """A bone map names joints a skeleton lacks, misses required joints, or no preset fits."""

class ModelError(PhaseMPError):
    """Model weights are missing, corrupt or do not fit the network."""

class InputError(PhaseMPError):
    """Arrays or arguments that do not fit: shape, dtype, non-finite values, range."""

class Cancelled(PhaseMPError):
    """The work was cancelled through its CancelToken."""

@final
class CancelToken:
    """A thread-safe flag that asks running work to stop."""

    def __new__(cls) -> CancelToken: ...
    def cancel(self) -> None: ...
    @property
    def cancelled(self) -> bool: ...

@final
class Skeleton:
    """Joint names, parents (-1 for the root, parents first) and rest offsets (metres)."""

    def __new__(cls, names: Sequence[str], parents: Sequence[int], offsets: _ArrayLike) -> Skeleton: ...
    @property
    def names(self) -> list[str]: ...
    @property
    def parents(self) -> npt.NDArray[np.int32]:
        """(J,) int32."""
    @property
    def offsets(self) -> npt.NDArray[np.float32]:
        """(J, 3) float32, metres."""
    def index(self, name: str) -> int: ...
    def __len__(self) -> int: ...

@final
class Motion:
    """A clip: skeleton, fps, local translations (F, J, 3) and rotations (F, J, 4) as (w, x, y, z)."""

    def __new__(cls, skeleton: Skeleton, translations: _ArrayLike, rotations: _ArrayLike, fps: float) -> Motion: ...
    @property
    def skeleton(self) -> Skeleton: ...
    @property
    def names(self) -> list[str]: ...
    @property
    def parents(self) -> npt.NDArray[np.int32]: ...
    @property
    def offsets(self) -> npt.NDArray[np.float32]: ...
    @property
    def translations(self) -> npt.NDArray[np.float32]:
        """(F, J, 3) float32, metres."""
    @property
    def rotations(self) -> npt.NDArray[np.float32]:
        """(F, J, 4) float32 unit quaternions (w, x, y, z)."""
    @property
    def fps(self) -> float: ...
    @property
    def frames(self) -> int: ...
    @property
    def joints(self) -> int: ...
    def global_positions(self) -> npt.NDArray[np.float32]:
        """(F, J, 3) float32 by forward kinematics."""
    def global_rotations(self) -> npt.NDArray[np.float32]:
        """(F, J, 4) float32 (w, x, y, z)."""
    def slice(self, start: int, end: int) -> Motion: ...
    def __len__(self) -> int: ...

def _panic_for_tests(message: str) -> None: ...
def load_bvh(path: str | os.PathLike[str], scale: float = 0.01) -> Motion: ...
def parse_bvh(data: str | bytes, scale: float = 0.01) -> Motion: ...
def save_bvh(motion: Motion, path: str | os.PathLike[str], scale: float = 100.0, precision: int = 6) -> None: ...
def bvh_string(motion: Motion, scale: float = 100.0, precision: int = 6) -> str: ...
def presets() -> list[str]: ...
def detect_preset(names: Sequence[str]) -> str | None: ...
def preset_scores(names: Sequence[str]) -> list[tuple[str, float, list[str]]]: ...
def preset_bone_map(preset: str, names: Sequence[str] | None = None) -> dict[str, str]: ...
def preset_scale(preset: str) -> float: ...
def canonical_skeleton() -> Skeleton: ...
def canonical_required() -> list[str]: ...
def validate_bone_map(bone_map: dict[str, str], source: Skeleton, target: Skeleton) -> None: ...
def retarget(motion: Motion, bone_map: dict[str, str], target: Skeleton) -> Motion: ...
def to_canonical(motion: Motion, preset: str | None = None) -> Motion: ...
def resample(motion: Motion, fps: float) -> Motion: ...
def interp(
    motion: Motion, known: _ArrayLike, *, progress: _Progress | None = None, cancel: CancelToken | None = None
) -> Motion: ...
def bezier(
    motion: Motion, known: _ArrayLike, *, progress: _Progress | None = None, cancel: CancelToken | None = None
) -> Motion: ...
def butterworth(
    motion: Motion,
    cutoff_hz: float = 3.0,
    order: int = 4,
    *,
    progress: _Progress | None = None,
    cancel: CancelToken | None = None,
) -> Motion: ...
def savgol(
    motion: Motion,
    window: int = 9,
    order: int = 3,
    *,
    progress: _Progress | None = None,
    cancel: CancelToken | None = None,
) -> Motion: ...
