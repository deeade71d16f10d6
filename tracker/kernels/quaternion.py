"""Quaternions (w, x, y, z) and the rotation-vector maps of SO(3)."""

import numpy as np

from tracker.kernels import no_refcount


@no_refcount
def quat_to_matrix(q, out):
    """Rotation matrix of quaternion ``q`` (normalised on the fly) into ``out`` (3, 3)."""
    w, x, y, z = q[0], q[1], q[2], q[3]
    n = w * w + x * x + y * y + z * z
    s = 2.0 / n if n > 0.0 else 0.0
    out[0, 0] = 1.0 - s * (y * y + z * z)
    out[0, 1] = s * (x * y - w * z)
    out[0, 2] = s * (x * z + w * y)
    out[1, 0] = s * (x * y + w * z)
    out[1, 1] = 1.0 - s * (x * x + z * z)
    out[1, 2] = s * (y * z - w * x)
    out[2, 0] = s * (x * z - w * y)
    out[2, 1] = s * (y * z + w * x)
    out[2, 2] = 1.0 - s * (x * x + y * y)


@no_refcount
def quat_product(w1, x1, y1, z1, w2, x2, y2, z2):
    """Hamilton product of (w1, x1, y1, z1) and (w2, x2, y2, z2), as a tuple."""
    return (
        w1 * w2 - x1 * x2 - y1 * y2 - z1 * z2,
        w1 * x2 + x1 * w2 + y1 * z2 - z1 * y2,
        w1 * y2 - x1 * z2 + y1 * w2 + z1 * x2,
        w1 * z2 + x1 * y2 - y1 * x2 + z1 * w2,
    )


@no_refcount
def quat_multiply(a, b, out):
    """Hamilton product a * b into ``out`` (w, x, y, z)."""
    out[0], out[1], out[2], out[3] = quat_product(a[0], a[1], a[2], a[3], b[0], b[1], b[2], b[3])


@no_refcount
def rotation_quaternion(u0, u1, u2):
    """Unit quaternion of rotation vector (u0, u1, u2), as a tuple."""
    th = np.sqrt(u0 * u0 + u1 * u1 + u2 * u2)
    if th < 1e-12:
        w, x, y, z = 1.0, 0.5 * u0, 0.5 * u1, 0.5 * u2
    else:
        s = np.sin(0.5 * th) / th
        w, x, y, z = np.cos(0.5 * th), s * u0, s * u1, s * u2
    n = np.sqrt(w**2 + x**2 + y**2 + z**2)
    return w / n, x / n, y / n, z / n


@no_refcount
def rotation_vector(w, x, y, z):
    """Rotation vector (angle in [0, pi]) of quaternion (w, x, y, z), as a tuple."""
    if w < 0.0:
        w, x, y, z = -w, -x, -y, -z
    s = np.sqrt(x * x + y * y + z * z)
    if s < 1e-12:
        return 2.0 * x, 2.0 * y, 2.0 * z
    k = 2.0 * np.arctan2(s, w) / s
    return k * x, k * y, k * z


@no_refcount
def quat_log(q, out):
    """Rotation vector (angle in [0, pi]) of quaternion ``q``."""
    out[0], out[1], out[2] = rotation_vector(q[0], q[1], q[2], q[3])


@no_refcount
def left_jacobian_inverse_rows(px, py, pz):
    """J_l^{-1}(phi) of SO(3) for phi = (px, py, pz), as a tuple of its nine entries, row
    by row: log(exp(u) exp(phi)) = phi + J_l^{-1}(phi) u + O(u^2)."""
    th2 = px * px + py * py + pz * pz
    th = np.sqrt(th2)
    if th < 1e-4:
        c = 1.0 / 12.0 + th2 / 720.0
    else:
        c = (1.0 - 0.5 * th / np.tan(0.5 * th)) / th2
    # I - 0.5 [phi]x + c [phi]x^2, with [phi]x^2 = phi phi^T - th2 I
    return (
        1.0 + c * (px * px - th2),
        0.5 * pz + c * px * py,
        -0.5 * py + c * px * pz,
        -0.5 * pz + c * px * py,
        1.0 + c * (py * py - th2),
        0.5 * px + c * py * pz,
        0.5 * py + c * px * pz,
        -0.5 * px + c * py * pz,
        1.0 + c * (pz * pz - th2),
    )
