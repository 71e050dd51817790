"""Type stubs of the native module ``phasemp._native`` (see ``phasemp``)."""

import os
from collections.abc import Callable, Sequence
from typing import Any, final

import numpy as np
import numpy.typing as npt

__version__: str
__all__ = [
    "BoneMapError",
    "BvhError",
    "Camera",
    "CancelToken",
    "Cancelled",
    "Fit",
    "InputError",
    "Model",
    "ModelError",
    "Motion",
    "PhaseMPError",
    "PhaseTrack",
    "Skeleton",
    "__version__",
    "_check_take_options",
    "_model_with_network",
    "_panic_for_tests",
    "bezier",
    "butterworth",
    "bvh_string",
    "canonical_required",
    "canonical_skeleton",
    "denoise",
    "detect_preset",
    "extract_phase",
    "find_takes",
    "fit_positions",
    "inbetween",
    "interp",
    "lift2d",
    "load_bvh",
    "load_keypoints",
    "load_positions",
    "parse_bvh",
    "preset_bone_map",
    "preset_scale",
    "preset_scores",
    "presets",
    "process_take",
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
    """A BVH file (or an ASF/AMC take) could not be read, parsed or written."""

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
def load_bvh(
    path: str | os.PathLike[str],
    scale: float | None = None,
    skeleton: str | os.PathLike[str] | None = None,
) -> Motion: ...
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

@final
class Model:
    """The completion network, the motion prior and its phase model:
    ``Model()`` / ``Model("phase")`` the embedded default, ``Model("nophase")``
    the no-phase prior, ``Model.load(dir)`` a network trained by ``phasemp
    train completion`` or a prior trained by ``phasemp train prior``."""
    def __new__(cls, name: str = "phase", *, network: str | os.PathLike[str] | None = None) -> Model: ...
    @staticmethod
    def load(directory: str | os.PathLike[str]) -> Model: ...
    @property
    def network(self) -> str:
        """``"embedded"`` or the completion network's folder."""
    @property
    def uses_phase(self) -> bool: ...
    @property
    def fps(self) -> float: ...
    @property
    def phase_features(self) -> int: ...

@final
class Camera:
    """A pinhole camera (Y up, looking down −Z); the default is the benchmark's."""
    def __new__(
        cls,
        focal: float = 1000.0,
        principal: tuple[float, float] = ...,  # (960.0, 540.0)
        size: tuple[int, int] = ...,  # (1920, 1080)
        position: tuple[float, float, float] = ...,  # (0.0, 1.2, 8.0)
        rotation: tuple[float, float, float, float] = ...,  # (w, x, y, z), default (1, 0, 0, 0)
    ) -> Camera: ...
    @property
    def focal(self) -> float: ...
    @property
    def principal(self) -> tuple[float, float]: ...
    @property
    def size(self) -> tuple[int, int]: ...
    @property
    def position(self) -> tuple[float, float, float]: ...
    @property
    def rotation(self) -> tuple[float, float, float, float]: ...

@final
class Fit:
    """The result of a learned task: the motion and per-frame diagnostics."""
    @property
    def motion(self) -> Motion: ...
    @property
    def contacts(self) -> npt.NDArray[np.float32]:
        """``(F, 2)`` toe contacts (left, right): probabilities (quality), 0/1 (fast)."""
    @property
    def phase(self) -> npt.NDArray[np.float32]:
        """``(F, P)`` phase features the prior read."""
    @property
    def clips(self) -> list[dict[str, Any]]: ...
    @property
    def diverged(self) -> bool: ...
    @property
    def start(self) -> str:
        """``"network"`` or ``"classical"``: where the result came from."""
    @property
    def network_share(self) -> float | None:
        """Denoising: the network's share of the answer (1: its own, 0:
        Butterworth's, between: blended where it is unsure); ``None`` otherwise."""
    @property
    def candidates(self) -> list[dict[str, Any]]:
        """Quality mode's starts: ``start``, ``energy``, ``diverged`` each."""

@final
class PhaseTrack:
    """Per-frame phase of the PAE's channels, each array ``(F, channels)``."""
    @property
    def shift(self) -> npt.NDArray[np.float32]: ...
    @property
    def frequency(self) -> npt.NDArray[np.float32]: ...
    @property
    def amplitude(self) -> npt.NDArray[np.float32]: ...
    @property
    def offset(self) -> npt.NDArray[np.float32]: ...
    @property
    def channels(self) -> int: ...
    @property
    def fps(self) -> float: ...
    @property
    def frames(self) -> int: ...

def inbetween(
    motion: Motion,
    known: _ArrayLike,
    *,
    mode: str = "fast",
    model: Model | None = None,
    curve: str = "interp",
    iterations: int | None = None,
    progress: _Progress | None = None,
    cancel: CancelToken | None = None,
) -> Fit: ...
def denoise(
    motion: Motion,
    *,
    mode: str = "fast",
    model: Model | None = None,
    cutoff_hz: float = 3.0,
    iterations: int | None = None,
    progress: _Progress | None = None,
    cancel: CancelToken | None = None,
) -> Fit: ...
def fit_positions(
    positions: _ArrayLike,
    weights: _ArrayLike | None = None,
    *,
    task: str = "fill",
    fps: float = 30.0,
    mode: str = "fast",
    model: Model | None = None,
    stage1_only: bool = False,
    iterations: int | None = None,
    progress: _Progress | None = None,
    cancel: CancelToken | None = None,
) -> Fit: ...
def lift2d(
    keypoints: _ArrayLike,
    confidence: _ArrayLike | None = None,
    *,
    camera: Camera | None = None,
    layout: str = "canonical",
    fps: float = 30.0,
    mode: str = "fast",
    model: Model | None = None,
    stage1_only: bool = False,
    iterations: int | None = None,
    progress: _Progress | None = None,
    cancel: CancelToken | None = None,
) -> Fit: ...
def extract_phase(motion: Motion, *, model: Model | None = None) -> PhaseTrack: ...
def load_positions(
    path: str | os.PathLike[str],
) -> tuple[npt.NDArray[np.float32], npt.NDArray[np.float32], float]: ...
def load_keypoints(
    path: str | os.PathLike[str],
) -> tuple[npt.NDArray[np.float32], npt.NDArray[np.float32], Camera, float]: ...
def find_takes(folder: str | os.PathLike[str]) -> list[str]: ...
def process_take(
    task: str,
    input_dir: str | os.PathLike[str],
    take: str,
    output_dir: str | os.PathLike[str],
    *,
    every: int | None = None,
    fps: float | None = None,
    bone_map: str | dict[str, str] | None = None,
    scale: float | None = None,
    model: Model | None = None,
    iterations: int | None = None,
    mode: str = "fast",
    overwrite: bool = False,
) -> dict[str, Any]: ...
def _check_take_options(
    task: str,
    *,
    every: int | None = None,
    fps: float | None = None,
    bone_map: str | dict[str, str] | None = None,
    scale: float | None = None,
    iterations: int | None = None,
    mode: str = "fast",
) -> None: ...
def _model_with_network(name: str, network: str | os.PathLike[str]) -> Model: ...
