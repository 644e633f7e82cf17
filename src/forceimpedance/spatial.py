"""Cartesian quantities with named frames: poses (position + unit quaternion), twists and
wrenches, the orientation error the arm's controller uses, and the transport of a wrench
between frames (the adjoint).

The rotation algebra is scipy's (:class:`scipy.spatial.transform.Rotation`, a dependency
already): it is maintained, vectorised and handles quaternion sign and normalisation, which
is all this needs; spatialmath or pinocchio would add a dependency for the same few
operations.

Frame names: ``base`` (the robot's base, MuJoCo's world), ``tool`` (the tool centre point,
at the tip), ``sensor`` (the F/T sensor's measuring frame, at the flange), ``task`` (the
surface frame of the scenarios: x along the sliding direction, z along the inward normal),
``platform`` (the RCID's moving platform, at its centre of mass). One quaternion order
throughout the package, scipy's (x, y, z, w); the RCID's compiled kernels and MuJoCo keep
theirs (w, x, y, z) inside, converted at their boundary
(:func:`forceimpedance.plants.rcid.device.wxyz`).
A name like ``R_base_tool`` is the rotation taking tool coordinates to base coordinates.

Orientation error: ``e = log(R_task_tool R_task_ref^T)``, the rotation vector (axis times
angle [rad]) of the rotation that carries the reference orientation onto the actual one,
expressed in the task frame. Its time derivative equals the angular velocity (in the task
frame) to first order in ``|e|``; it is unique for ``|e| < pi`` and the arm's controller
treats it as three independent small angles, which holds to 1 % of the angle for
``|e| < 0.17 rad`` (the neglected term is ``|e|^2 / 12`` relative).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
from scipy.spatial.transform import Rotation

from forceimpedance.errors import ParameterError

FRAMES = ("base", "tool", "sensor", "task", "platform")


def _frame(name: str, what: str) -> str:
    if name not in FRAMES:
        raise ParameterError(f"{what} must be one of {', '.join(FRAMES)}, got {name!r}")
    return name


def _vec(name: str, value, n: int) -> np.ndarray:
    a = np.asarray(value, dtype=float)
    if a.shape != (n,) or not np.all(np.isfinite(a)):
        raise ParameterError(f"{name} must be {n} finite numbers, got {np.shape(value)}")
    return a


@dataclass(frozen=True)
class Pose:
    """Pose of frame ``child`` in frame ``parent``: position [m] and unit quaternion
    (scalar last, x y z w, scipy's order).

    Parameters
    ----------
    position : array_like, shape (3,)
        Origin of ``child`` in ``parent`` coordinates [m].
    quaternion : array_like, shape (4,)
        Orientation, normalised on construction (a zero quaternion is an error).
    parent, child : str
        Frame names of :data:`FRAMES`.
    """

    position: np.ndarray
    quaternion: np.ndarray
    parent: str = "base"
    child: str = "tool"

    def __post_init__(self):
        p = _vec("position", self.position, 3)
        q = _vec("quaternion", self.quaternion, 4)
        n = float(np.linalg.norm(q))
        if n < 1e-12:
            raise ParameterError("quaternion must be nonzero, got (0, 0, 0, 0)")
        object.__setattr__(self, "position", p)
        object.__setattr__(self, "quaternion", q / n)
        _frame(self.parent, "parent")
        _frame(self.child, "child")

    @classmethod
    def from_matrix(cls, position, rotation, parent="base", child="tool") -> Pose:
        """A pose from a position and a rotation matrix.

        Parameters
        ----------
        position : array_like, shape (3,)
            Origin of ``child`` in ``parent`` [m].
        rotation : array_like, shape (3, 3)
            Rotation taking ``child`` coordinates to ``parent``.
        parent, child : str
            Frame names.

        Returns
        -------
        Pose
        """
        return cls(position, Rotation.from_matrix(np.asarray(rotation, float)).as_quat(),
                   parent, child)  # fmt: skip

    @property
    def rotation(self) -> np.ndarray:
        """The 3x3 rotation matrix taking ``child`` coordinates to ``parent``."""
        return Rotation.from_quat(self.quaternion).as_matrix()

    def inverse(self) -> Pose:
        """The pose of ``parent`` in ``child``."""
        r = self.rotation.T
        return Pose.from_matrix(-r @ self.position, r, self.child, self.parent)

    def __matmul__(self, other: Pose) -> Pose:
        """Composition: ``(a @ b)`` is the pose of ``b.child`` in ``a.parent``; needs
        ``a.child == b.parent``."""
        if self.child != other.parent:
            raise ParameterError(
                f"cannot compose a pose in frame {other.parent!r} with one of frame "
                f"{self.child!r}: the frames must match"
            )
        r = self.rotation
        return Pose.from_matrix(self.position + r @ other.position, r @ other.rotation,
                                self.parent, other.child)  # fmt: skip


def orientation_error(r_task_tool: np.ndarray, r_task_ref: np.ndarray) -> np.ndarray:
    """Orientation error ``log(R_task_tool R_task_ref^T)`` as a rotation vector [rad] in
    the task frame (module docstring: meaning and limits).

    Parameters
    ----------
    r_task_tool, r_task_ref : (3, 3) array
        Actual and reference orientations of the tool in the task frame.

    Returns
    -------
    np.ndarray
        Shape (3,), axis times angle [rad], angle in [0, pi].

    Notes
    -----
    Below 3 rad the logarithm is taken in closed form, ``theta / (2 sin theta)`` times the
    skew part of the rotation (5 us, against 40 us for scipy's conversion per call at the
    controller's 500 Hz); nearer pi, where that form loses precision, scipy's.
    """
    r = np.asarray(r_task_tool) @ np.asarray(r_task_ref).T
    c = 0.5 * (r[0, 0] + r[1, 1] + r[2, 2] - 1.0)
    if c > -0.98:  # angle below 2.94 rad
        theta = math.acos(min(1.0, c))
        scale = 0.5 if theta < 1e-6 else 0.5 * theta / math.sin(theta)
        return scale * np.array([r[2, 1] - r[1, 2], r[0, 2] - r[2, 0], r[1, 0] - r[0, 1]])
    return Rotation.from_matrix(r).as_rotvec()


def cross(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """``a x b`` of two 3-vectors (numpy's ``cross`` costs 20 us a call in the 1 kHz loop,
    this one 2 us).

    Parameters
    ----------
    a, b : (3,) array
        The vectors.

    Returns
    -------
    np.ndarray
        Shape (3,).
    """
    return np.array([a[1] * b[2] - a[2] * b[1], a[2] * b[0] - a[0] * b[2],
                     a[0] * b[1] - a[1] * b[0]])  # fmt: skip


def skew(v: np.ndarray) -> np.ndarray:
    """The cross-product matrix ``[v]x`` with ``[v]x w = v x w``.

    Parameters
    ----------
    v : (3,) array
        A vector.

    Returns
    -------
    np.ndarray
        Shape (3, 3).
    """
    return np.array([[0.0, -v[2], v[1]], [v[2], 0.0, -v[0]], [-v[1], v[0], 0.0]])


def wrench_adjoint(rotation: np.ndarray, offset: np.ndarray) -> np.ndarray:
    """The 6x6 map moving a wrench (force [N], moment [N m]) from frame a to frame b.

    With ``rotation`` = ``R_b_a`` and ``offset`` the origin of a in b coordinates [m]:
    ``f_b = R f_a``, ``m_b = R m_a + offset x (R f_a)`` (the transpose of the twist
    adjoint, so power is frame-independent).

    Parameters
    ----------
    rotation : (3, 3) array
        ``R_b_a``.
    offset : (3,) array
        Position of frame a's origin in frame b [m].

    Returns
    -------
    np.ndarray
        Shape (6, 6).
    """
    r = np.asarray(rotation, float)
    ad = np.zeros((6, 6))
    ad[:3, :3] = r
    ad[3:, 3:] = r
    ad[3:, :3] = skew(np.asarray(offset, float)) @ r
    return ad


def transport_wrench(wrench: np.ndarray, pose_a_in_b: Pose) -> np.ndarray:
    """A wrench given in frame a (at a's origin), expressed in frame b at b's origin.

    Parameters
    ----------
    wrench : (6,) array
        Force [N] then moment [N m], in frame ``pose_a_in_b.child``.
    pose_a_in_b : Pose
        Pose of frame a (``child``) in frame b (``parent``).

    Returns
    -------
    np.ndarray
        Shape (6,), in frame ``pose_a_in_b.parent``.
    """
    w = _vec("wrench", wrench, 6)
    return wrench_adjoint(pose_a_in_b.rotation, pose_a_in_b.position) @ w
