"""Units of the learned tasks: metres, checked before the native call.

The motion prior learned bodies in metres. A motion on the canonical
skeleton built from centimetre arrays, or tracker positions in millimetres,
would run and give nonsense; these checks refuse them with
:class:`InputError` saying what the numbers look like and how to convert.
A body's size may differ from the canonical one (a child, a tall adult):
what is refused is a size no unit of metres allows.
"""

from __future__ import annotations

import numpy as np
import numpy.typing as npt

from ._native import InputError, Motion, Skeleton, canonical_skeleton

# Legs (hip joint → knee → ankle) of a human as a multiple of the canonical
# skeleton's: a small child to a tall adult, with margin.
LEG_RANGE = (0.45, 1.6)
# Distances between observed joints, over the canonical rest's: poses move
# them, a unit moves them by far more.
DISTANCE_RANGE = (0.3, 3.0)

_LEG = (("UpperLeg_L", "LowerLeg_L", "Foot_L"), ("UpperLeg_R", "LowerLeg_R", "Foot_R"))


def _rest_positions(skeleton: Skeleton) -> npt.NDArray[np.float64]:
    par = skeleton.parents
    off = skeleton.offsets.astype(np.float64)
    pos = np.zeros_like(off)
    for j in range(len(par)):
        pos[j] = off[j] + (pos[par[j]] if par[j] >= 0 else 0.0)
    return pos


def _leg(skeleton: Skeleton) -> float | None:
    names = skeleton.names
    if not all(j in names for chain in _LEG for j in chain):
        return None
    pos = _rest_positions(skeleton)
    total = 0.0
    for chain in _LEG:
        i = [names.index(j) for j in chain]
        total += float(np.linalg.norm(pos[i[1]] - pos[i[0]]) + np.linalg.norm(pos[i[2]] - pos[i[1]]))
    return total / 2


def _unit_hint(ratio: float) -> str:
    for name, factor in (("centimetres", 100.0), ("millimetres", 1000.0), ("inches", 1 / 0.0254), ("feet", 1 / 0.3048)):
        if 0.6 <= ratio / factor <= 1.6:
            return f" They look like {name}: multiply by {1 / factor:.4g}."
    return ""


def check_motion(motion: Motion, what: str = "motion") -> None:
    """Refuses a motion whose skeleton or root translations are clearly not
    in metres (:class:`InputError`); other skeletons are left to the native
    call's own checks."""
    leg = _leg(motion.skeleton)
    canon = _leg(canonical_skeleton())
    if leg is None or canon is None:
        return
    ratio = leg / canon
    lo, hi = LEG_RANGE
    if not (lo <= ratio <= hi):
        raise InputError(
            f"{what}: its legs are {leg:.4g} long, {ratio:.3g}× the canonical skeleton's {canon:.2f} m; "
            "lengths must be metres (to_canonical or retarget onto canonical_skeleton() gives metres)."
            + _unit_hint(ratio)
        )
    if motion.frames:
        height = float(np.median(np.abs(motion.global_positions()[:, 0, 1])))
        if height > 20.0 * leg:
            raise InputError(
                f"{what}: its root is {height:.4g} above the ground while its legs are {leg:.2f} m long; "
                "root translations must be metres like the skeleton." + _unit_hint(height / (1.2 * canon))
            )


def check_positions(positions: npt.ArrayLike, what: str = "positions") -> None:
    """Refuses ``(F, 21, 3)`` canonical joint positions whose distances are
    clearly not metres (:class:`InputError`); NaN marks a joint not seen.
    Arrays of another shape are left to the native call's checks."""
    p = np.asarray(positions, dtype=np.float64)
    canon = canonical_skeleton()
    if p.ndim != 3 or p.shape[1:] != (len(canon.names), 3):
        return
    rest = _rest_positions(canon)
    want = np.linalg.norm(rest[:, None] - rest[None], axis=-1)  # (21, 21)
    ratios = []
    step = max(1, p.shape[0] // 50)  # 50 frames are plenty
    for frame in p[::step]:
        seen = np.isfinite(frame).all(axis=1)
        if seen.sum() < 2:
            continue
        q = frame[seen]
        have = np.linalg.norm(q[:, None] - q[None], axis=-1)
        w = want[np.ix_(seen, seen)]
        pair = np.triu(w > 0.1, 1)
        ratios.append(have[pair] / w[pair])
    if not ratios:
        return
    r = float(np.median(np.concatenate(ratios)))
    lo, hi = DISTANCE_RANGE
    if not (lo <= r <= hi):
        raise InputError(
            f"{what}: the joints are {r:.3g}× as far apart as the canonical skeleton's (in metres); "
            "positions must be metres." + _unit_hint(r)
        )
