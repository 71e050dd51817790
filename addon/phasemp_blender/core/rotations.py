"""Vectorised quaternion and Euler helpers (numpy, no bpy).

Quaternions are ``(..., 4)`` arrays in ``(w, x, y, z)`` order, as Blender
stores ``rotation_quaternion``. Euler angles are ``(..., 3)`` arrays of
``(x, y, z)`` angles in radians, as Blender stores ``rotation_euler``; the
order string (``"XYZ"``, ``"ZXY"``, ...) is Blender's ``rotation_mode``: the
rotation about the first axis is applied first, so ``"XYZ"`` is
``R = Rz · Ry · Rx``.
"""

from __future__ import annotations

import numpy as np
import numpy.typing as npt

Array = npt.NDArray[np.float64]

EULER_ORDERS = ("XYZ", "XZY", "YXZ", "YZX", "ZXY", "ZYX")
_AXIS = {"X": 0, "Y": 1, "Z": 2}


def qmul(a: Array, b: Array) -> Array:
    """Hamilton product ``a · b`` (broadcasting)."""
    aw, ax, ay, az = np.moveaxis(a, -1, 0)
    bw, bx, by, bz = np.moveaxis(b, -1, 0)
    return np.stack(
        [
            aw * bw - ax * bx - ay * by - az * bz,
            aw * bx + ax * bw + ay * bz - az * by,
            aw * by - ax * bz + ay * bw + az * bx,
            aw * bz + ax * by - ay * bx + az * bw,
        ],
        axis=-1,
    )


def qconj(q: Array) -> Array:
    """Conjugate (the inverse of a unit quaternion)."""
    return q * np.array([1.0, -1.0, -1.0, -1.0])


def qnormalize(q: Array) -> Array:
    n = np.linalg.norm(q, axis=-1, keepdims=True)
    return q / np.where(n > 1e-12, n, 1.0)


def qrotate(q: Array, v: Array) -> Array:
    """Rotates vectors ``v`` (..., 3) by unit quaternions ``q`` (..., 4)."""
    w = q[..., :1]
    u = q[..., 1:]
    t = 2.0 * np.cross(u, v)
    return v + w * t + np.cross(u, t)


def quat_from_matrix(m: Array) -> Array:
    """Unit quaternions from rotation matrices ``(..., 3, 3)`` (w ≥ 0)."""
    m = np.asarray(m, dtype=np.float64)
    shape = m.shape[:-2]
    m = m.reshape(-1, 3, 3)
    out = np.empty((m.shape[0], 4))
    tr = m[:, 0, 0] + m[:, 1, 1] + m[:, 2, 2]
    for i in range(m.shape[0]):
        r = m[i]
        if tr[i] > 0:
            s = np.sqrt(tr[i] + 1.0) * 2
            q = [0.25 * s, (r[2, 1] - r[1, 2]) / s, (r[0, 2] - r[2, 0]) / s, (r[1, 0] - r[0, 1]) / s]
        elif r[0, 0] > r[1, 1] and r[0, 0] > r[2, 2]:
            s = np.sqrt(1.0 + r[0, 0] - r[1, 1] - r[2, 2]) * 2
            q = [(r[2, 1] - r[1, 2]) / s, 0.25 * s, (r[0, 1] + r[1, 0]) / s, (r[0, 2] + r[2, 0]) / s]
        elif r[1, 1] > r[2, 2]:
            s = np.sqrt(1.0 + r[1, 1] - r[0, 0] - r[2, 2]) * 2
            q = [(r[0, 2] - r[2, 0]) / s, (r[0, 1] + r[1, 0]) / s, 0.25 * s, (r[1, 2] + r[2, 1]) / s]
        else:
            s = np.sqrt(1.0 + r[2, 2] - r[0, 0] - r[1, 1]) * 2
            q = [(r[1, 0] - r[0, 1]) / s, (r[0, 2] + r[2, 0]) / s, (r[1, 2] + r[2, 1]) / s, 0.25 * s]
        out[i] = q
    out = qnormalize(out)
    out[out[:, 0] < 0] *= -1
    return out.reshape(*shape, 4)


def matrix_from_quat(q: Array) -> Array:
    """Rotation matrices ``(..., 3, 3)`` from unit quaternions."""
    w, x, y, z = np.moveaxis(np.asarray(q, dtype=np.float64), -1, 0)
    return np.stack(
        [
            np.stack([1 - 2 * (y * y + z * z), 2 * (x * y - w * z), 2 * (x * z + w * y)], -1),
            np.stack([2 * (x * y + w * z), 1 - 2 * (x * x + z * z), 2 * (y * z - w * x)], -1),
            np.stack([2 * (x * z - w * y), 2 * (y * z + w * x), 1 - 2 * (x * x + y * y)], -1),
        ],
        -2,
    )


def _axis_quat(axis: int, angle: Array) -> Array:
    q = np.zeros(angle.shape + (4,))
    q[..., 0] = np.cos(angle / 2)
    q[..., 1 + axis] = np.sin(angle / 2)
    return q


def euler_to_quat(angles: Array, order: str) -> Array:
    """Blender Euler angles ``(..., 3)`` (x, y, z) in mode ``order`` → quaternions."""
    angles = np.asarray(angles, dtype=np.float64)
    i, j, k = (_AXIS[c] for c in order)
    qi = _axis_quat(i, angles[..., i])
    qj = _axis_quat(j, angles[..., j])
    qk = _axis_quat(k, angles[..., k])
    return qmul(qk, qmul(qj, qi))


def _wrap_near(a: Array, ref: Array) -> Array:
    """``a`` moved by multiples of 2π to lie within π of ``ref``."""
    return a + 2 * np.pi * np.round((ref - a) / (2 * np.pi))


def quat_to_euler(q: Array, order: str, ref: Array | None = None) -> Array:
    """Quaternions → Blender Euler angles ``(..., 3)`` in mode ``order``.

    With ``ref`` (same shape as the result), each triple is the equivalent one
    (of the two Euler solutions, moved by multiples of 2π) closest to ``ref``,
    so that curves stay continuous with the angles they replace.
    """
    i, j, k = (_AXIS[c] for c in order)
    parity = 1.0 if (i, j, k) in ((0, 1, 2), (1, 2, 0), (2, 0, 1)) else -1.0
    r = matrix_from_quat(q)
    s = parity
    b = np.arcsin(np.clip(-s * r[..., k, i], -1.0, 1.0))
    a = np.arctan2(s * r[..., k, j], r[..., k, k])
    c = np.arctan2(s * r[..., j, i], r[..., i, i])
    out = np.empty(r.shape[:-2] + (3,))
    out[..., i], out[..., j], out[..., k] = a, b, c
    if ref is None:
        return out
    ref = np.asarray(ref, dtype=np.float64)
    alt = np.empty_like(out)
    alt[..., i], alt[..., j], alt[..., k] = a + np.pi, np.pi - b, c + np.pi
    out = _wrap_near(out, ref)
    alt = _wrap_near(alt, ref)
    pick_alt = np.abs(alt - ref).sum(-1) < np.abs(out - ref).sum(-1)
    return np.where(pick_alt[..., None], alt, out)


def align_hemisphere(q: Array, ref: Array) -> Array:
    """``q`` with each quaternion's sign flipped where it points away from ``ref``."""
    d = (q * ref).sum(-1, keepdims=True)
    return np.where(d < 0, -q, q)


# Blender is Z up, PhaseMP (and BVH) Y up: this rotation (−90° about X) takes
# Blender armature space to PhaseMP space, (x, y, z) → (x, z, −y). It is the
# inverse of the axis conversion Blender's BVH importer applies.
Z_UP_TO_Y_UP = np.array([[1.0, 0.0, 0.0], [0.0, 0.0, 1.0], [0.0, -1.0, 0.0]])
