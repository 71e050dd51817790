"""An armature's rest pose as arrays, and Blender pose channels ⇄ PhaseMP motion.

Blender poses a bone by its *basis* (``location``, rotation) relative to its
rest: ``pose_j = pose_parent · rest_parent⁻¹ · rest_j · basis_j``. PhaseMP's
``Motion`` uses BVH conventions instead: at rest every joint frame is aligned
with the world (Y up) and a joint's local rotation is relative to its parent.
With ``R_j`` the bone's rest orientation in PhaseMP space (armature space
turned Y up) and ``h_j`` its rest head, both conventions give the same global
pose when

* local rotation  ``L_j = R_j · q_j · R_j⁻¹`` (``q_j`` the basis quaternion),
* local translation ``t_j = (h_j − h_parent) + R_j · loc_j`` (root: ``h_j + R_j · loc_j``).

So global positions by PhaseMP's forward kinematics equal Blender's pose bone
heads (turned Y up), and the conversion inverts exactly (up to rounding).
No bpy here: the bridge reads the arrays from Blender.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import numpy.typing as npt

from .rotations import Z_UP_TO_Y_UP, qconj, qmul, qrotate, quat_from_matrix

SYNTHETIC_ROOT = "__phasemp_root__"


@dataclass(frozen=True)
class Rig:
    """An armature's hierarchy and rest pose in PhaseMP space.

    Joint order is parents first. When the armature has several root bones a
    synthetic root joint (``SYNTHETIC_ROOT``, at the origin) is added first.

    Shapes (``J`` joints): ``parents (J,)`` int, ``rest (J, 4)`` rest
    orientations as quaternions, ``heads (J, 3)`` rest heads in metres (Y up),
    ``bone (J,)`` index of each joint's bone in the armature's bone list
    (−1 for the synthetic root).
    """

    names: list[str]
    parents: npt.NDArray[np.int32]
    rest: npt.NDArray[np.float64]
    heads: npt.NDArray[np.float64]
    bone: npt.NDArray[np.int32]

    @property
    def offsets(self) -> npt.NDArray[np.float64]:
        """(J, 3) rest offset of each joint from its parent (the root's: its head)."""
        off = self.heads.copy()
        has = self.parents >= 0
        off[has] -= self.heads[self.parents[has]]
        return off


def build_rig(
    names: list[str],
    parents: list[str | None],
    matrices: npt.ArrayLike,
    heads: npt.ArrayLike,
    scale: float = 1.0,
    frame: npt.ArrayLike | None = None,
) -> Rig:
    """A rig from bone names, parent names (``None`` for roots), rest
    rotations ``(B, 3, 3)`` and heads ``(B, 3)`` in Blender armature space
    (``bone.matrix_local``, ``bone.head_local``); ``scale`` converts armature
    units to metres; ``frame (3, 3)`` turns armature space into PhaseMP's
    (default :data:`.rotations.Z_UP_TO_Y_UP`: an armature whose Z is up;
    :attr:`.units.RigUnits.rotation` includes the object's rotation)."""
    index = {n: i for i, n in enumerate(names)}
    children: dict[int, list[int]] = {i: [] for i in range(-1, len(names))}
    for i, p in enumerate(parents):
        children[index[p] if p is not None else -1].append(i)
    order: list[int] = []
    stack = list(reversed(children[-1]))
    while stack:
        b = stack.pop()
        order.append(b)
        stack.extend(reversed(children[b]))
    a = Z_UP_TO_Y_UP if frame is None else np.asarray(frame, dtype=np.float64)
    m = np.einsum("ij,bjk->bik", a, np.asarray(matrices, dtype=np.float64).reshape(-1, 3, 3))
    h = np.asarray(heads, dtype=np.float64).reshape(-1, 3) @ a.T * scale
    rest = quat_from_matrix(m)
    synthetic = len(children[-1]) > 1
    joint_of = {b: i + int(synthetic) for i, b in enumerate(order)}
    out_names = ([SYNTHETIC_ROOT] if synthetic else []) + [names[b] for b in order]
    out_parents = ([-1] if synthetic else []) + [
        joint_of[index[parents[b]]] if parents[b] is not None else (0 if synthetic else -1) for b in order
    ]
    ident = np.array([[1.0, 0.0, 0.0, 0.0]])
    zero = np.zeros((1, 3))
    return Rig(
        names=out_names,
        parents=np.asarray(out_parents, dtype=np.int32),
        rest=np.concatenate([ident, rest[order]]) if synthetic else rest[order],
        heads=np.concatenate([zero, h[order]]) if synthetic else h[order],
        bone=np.asarray(([-1] if synthetic else []) + order, dtype=np.int32),
    )


def pose_to_motion(
    rig: Rig, quats: npt.ArrayLike, locs: npt.ArrayLike, scale: float = 1.0
) -> tuple[npt.NDArray[np.float64], npt.NDArray[np.float64]]:
    """Basis quaternions ``(F, B, 4)`` and locations ``(F, B, 3)`` (bone
    order) → PhaseMP local translations ``(F, J, 3)`` and rotations
    ``(F, J, 4)`` (joint order)."""
    q = np.asarray(quats, dtype=np.float64)
    loc = np.asarray(locs, dtype=np.float64) * scale
    frames = q.shape[0]
    j = len(rig.names)
    rot = np.zeros((frames, j, 4))
    rot[..., 0] = 1.0
    trans = np.broadcast_to(rig.offsets, (frames, j, 3)).copy()
    real = rig.bone >= 0
    b = rig.bone[real]
    r = rig.rest[real]
    rot[:, real] = qmul(qmul(r, q[:, b]), qconj(r))
    trans[:, real] += qrotate(np.broadcast_to(r, (frames,) + r.shape), loc[:, b])
    return trans, rot


def motion_to_pose(
    rig: Rig, translations: npt.ArrayLike, rotations: npt.ArrayLike, scale: float = 1.0
) -> tuple[npt.NDArray[np.float64], npt.NDArray[np.float64]]:
    """The inverse of :func:`pose_to_motion`: PhaseMP local translations and
    rotations (joint order) → basis quaternions ``(F, B, 4)`` and locations
    ``(F, B, 3)`` (bone order; bones are those of the rig)."""
    t = np.asarray(translations, dtype=np.float64)
    rq = np.asarray(rotations, dtype=np.float64)
    frames = t.shape[0]
    real = rig.bone >= 0
    nb = int(real.sum())
    quats = np.zeros((frames, nb, 4))
    locs = np.zeros((frames, nb, 3))
    r = rig.rest[real]
    b = rig.bone[real]
    quats[:, b] = qmul(qmul(qconj(r), rq[:, real]), r)
    d = t[:, real] - rig.offsets[real]
    locs[:, b] = qrotate(np.broadcast_to(qconj(r), (frames,) + r.shape), d) / scale
    return quats, locs


def bone_layout(
    parents: npt.ArrayLike, offsets: npt.ArrayLike
) -> tuple[npt.NDArray[np.float64], npt.NDArray[np.float64]]:
    """Edit-bone heads and tails ``(J, 3)`` in Blender armature space (Z up)
    for a PhaseMP skeleton's rest pose (parents first; offsets in metres, Y up).

    A bone points at its first child that sits away from it; a leaf continues
    its parent's direction for a third of its own offset (at least 2 cm). The
    bones' rest orientations need no particular choice: :func:`pose_to_motion`
    and :func:`motion_to_pose` take them into account.
    """
    par = np.asarray(parents, dtype=np.int64)
    off = np.asarray(offsets, dtype=np.float64).reshape(-1, 3)
    j = len(par)
    pos = np.zeros((j, 3))
    for i in range(j):
        pos[i] = off[i] + (pos[par[i]] if par[i] >= 0 else 0.0)
    heads = pos @ Z_UP_TO_Y_UP  # Y up → Z up (the inverse rotation)
    tails = np.empty_like(heads)
    for i in range(j):
        kids = [c for c in range(j) if par[c] == i and np.linalg.norm(off[c]) > 1e-4]
        if kids:
            tails[i] = heads[kids[0]]
            continue
        d = off[i] @ Z_UP_TO_Y_UP
        n = np.linalg.norm(d)
        if n < 1e-4:
            tails[i] = heads[i] + np.array([0.0, 0.0, 0.05])
        else:
            tails[i] = heads[i] + d / n * max(n / 3, 0.02)
    return heads, tails
