"""The RCID model as a Python object: kinematics, dynamics, energy (wrappers of the kernels)."""

from __future__ import annotations

import numpy as np
from scipy.spatial.transform import Rotation

from forceimpedance.errors import ParameterError, SimulationError
from forceimpedance.kernels import rcid_model as k
from forceimpedance.kernels.linalg import quat_to_rot
from forceimpedance.kernels.rcid_workspace import make_work
from forceimpedance.plants.rcid.params import RCIDParams, pack_mass
from forceimpedance.spatial import Pose


def platform_pose(position, quaternion_wxyz) -> Pose:
    """The platform's pose in the base frame from the RCID kernels' (and MuJoCo's)
    quaternion order, scalar first.

    Parameters
    ----------
    position : (3,) array_like
        Centre-of-mass position [m].
    quaternion_wxyz : (4,) array_like
        Unit quaternion (w, x, y, z).

    Returns
    -------
    Pose
        Frames ``base`` (parent) and ``platform`` (child); quaternion in scipy's order.
    """
    return Pose(position, np.roll(np.asarray(quaternion_wxyz, dtype=float), -1), "base",
                "platform")  # fmt: skip


def platform_from_rotvec(position, rotvec=(0.0, 0.0, 0.0)) -> Pose:
    """The platform's pose in the base frame from a position and a rotation vector.

    Parameters
    ----------
    position : (3,) array_like
        Centre-of-mass position [m].
    rotvec : (3,) array_like
        Rotation vector (axis times angle) [rad].

    Returns
    -------
    Pose
    """
    xyzw = Rotation.from_rotvec(np.asarray(rotvec, dtype=float)).as_quat()
    return Pose(position, xyzw, "base", "platform")


def wxyz(pose: Pose) -> np.ndarray:
    """The pose's quaternion in the kernels' (and MuJoCo's) order.

    Parameters
    ----------
    pose : Pose
        A pose (quaternion in scipy's order, x y z w).

    Returns
    -------
    (4,) array
        (w, x, y, z).
    """
    return np.roll(pose.quaternion, 1)


def _rotation(pose: Pose) -> np.ndarray:
    """The rotation matrix (3, 3) of the pose by the kernels' own conversion (platform to
    base; the arithmetic of the compiled model)."""
    rot = np.empty((3, 3))
    quat_to_rot(wxyz(pose), rot)
    return rot


class RCID:
    """Constant model of the device (geometry, masses) with its algorithms: inverse and
    forward kinematics, the leg Jacobian, the dynamics terms, forward dynamics, energy (the
    compiled kernels of :mod:`forceimpedance.kernels.rcid_model`).

    Parameters
    ----------
    params : RCIDParams, optional
        The device (default: the paper's RCID, ``RCIDParams()``).
    """

    def __init__(self, params: RCIDParams | None = None):
        self.params = params or RCIDParams()
        g = self.params.geometry
        self.base = g.base_points()
        self.plat = g.platform_points()
        self.mp = pack_mass(self.params.mass)
        self.gravity = np.array([0.0, 0.0, self.params.gravity])
        self._ws = make_work()
        self.home = platform_pose(g.home_position(), np.array([1.0, 0.0, 0.0, 0.0]))
        self.home_lengths = self.inverse_kinematics(self.home)

    # -- kinematics -------------------------------------------------------------------
    def inverse_kinematics(self, pose: Pose) -> np.ndarray:
        """Leg lengths [m] (6,) at a pose.

        Parameters
        ----------
        pose : Pose
            Platform pose in the base frame.
        """
        out = np.empty(6)
        k.inverse_kinematics(
            np.asarray(pose.position, float), _rotation(pose), self.base, self.plat, out, self._ws
        )
        return out

    def jacobian(self, pose: Pose) -> np.ndarray:
        """The leg Jacobian J (6, 6): leg rates [m/s] = J (v [m/s], w [rad/s]).

        Parameters
        ----------
        pose : Pose
            Platform pose in the base frame.
        """
        r = np.empty((6, 3))
        u = np.empty((6, 3))
        ln = np.empty(6)
        k.leg_vectors(np.asarray(pose.position, float), _rotation(pose), self.base, self.plat,
                      r, u, ln)  # fmt: skip
        jac = np.empty((6, 6))
        k.jacobian_from_legs(r, u, jac)
        return jac

    def check_stroke(self, lengths: np.ndarray) -> None:
        """Every leg within its stroke about the home length.

        Parameters
        ----------
        lengths : (6,) array
            Leg lengths [m].

        Raises
        ------
        SimulationError
            Naming the first leg outside its stroke.
        """
        stroke = self.params.geometry.stroke
        dev = np.asarray(lengths) - self.home_lengths
        bad = np.flatnonzero(np.abs(dev) > stroke)
        if bad.size:
            i = int(bad[0])
            raise SimulationError(
                f"leg {i} length {lengths[i] * 1e3:.3f} mm is outside the stroke "
                f"{self.home_lengths[i] * 1e3:.3f} +- {stroke * 1e3:g} mm: "
                "pose outside the workspace"
            )

    def forward_kinematics(
        self, lengths, guess: Pose | None = None, tol: float = 1e-13, max_iter: int = 30
    ) -> Pose:
        """Pose from leg lengths by Newton-Raphson.

        Parameters
        ----------
        lengths : (6,) array_like
            Leg lengths [m], within the stroke.
        guess : Pose, optional
            Starting pose (default: home).
        tol : float
            Convergence tolerance on the leg lengths [m].
        max_iter : int
            Largest number of iterations.

        Raises
        ------
        ParameterError
            Lengths not 6 finite values.
        SimulationError
            A leg outside its stroke, a singular Jacobian, or no convergence.
        """
        lengths = np.asarray(lengths, dtype=float)
        if lengths.shape != (6,) or not np.all(np.isfinite(lengths)):
            raise ParameterError(f"lengths must be 6 finite values, got {lengths!r}")
        self.check_stroke(lengths)
        guess = guess or self.home
        c = np.array(guess.position, dtype=float)
        q = wxyz(guess)
        it = k.forward_kinematics(lengths, c, q, self.base, self.plat, tol, max_iter, self._ws)
        if it == -1:
            raise SimulationError("forward kinematics: singular Jacobian (pose at a singularity)")
        if it == -2:
            raise SimulationError(
                f"forward kinematics did not converge to {tol:g} m in {max_iter} iterations"
            )
        return platform_pose(c, q)

    # -- dynamics ---------------------------------------------------------------------
    def terms(self, pose: Pose, v, w, gravity=None):
        """The dynamics terms at a state: mass matrix M (6, 6), bias forces h (6,), gravity
        forces (6,), leg Jacobian J (6, 6) and leg rates (6,) [m/s], in the base frame.

        Parameters
        ----------
        pose : Pose
            Platform pose.
        v, w : (3,) array_like
            Platform linear [m/s] and angular [rad/s] velocity.
        gravity : (3,) array_like, optional
            Gravity [m/s^2] (default: the device's).
        """
        mass = np.empty((6, 6))
        bias = np.empty(6)
        grav = np.empty(6)
        jac = np.empty((6, 6))
        ldot = np.empty(6)
        g = self.gravity if gravity is None else np.asarray(gravity, float)
        k.dynamics_terms(np.asarray(pose.position, float), _rotation(pose),
                         np.asarray(v, float), np.asarray(w, float), self.base, self.plat,
                         self.mp, g, mass, bias, grav, jac, ldot, self._ws)  # fmt: skip
        return mass, bias, grav, jac, ldot

    def acceleration(self, pose: Pose, v, w, leg_force=None, wrench=None, gravity=None):
        """Twist rate (v' [m/s^2], w' [rad/s^2]) under leg forces and an external wrench.

        Parameters
        ----------
        pose : Pose
            Platform pose.
        v, w : (3,) array_like
            Platform linear [m/s] and angular [rad/s] velocity.
        leg_force : (6,) array_like, optional
            Actuator forces along the legs [N] (default 0).
        wrench : (6,) array_like, optional
            External force [N] and torque [N m] at the centre of mass (default 0).
        gravity : (3,) array_like, optional
            Gravity [m/s^2] (default: the device's).

        Raises
        ------
        SimulationError
            A singular mass matrix.
        """
        acc = np.empty(6)
        mass = np.empty((6, 6))
        g = self.gravity if gravity is None else np.asarray(gravity, float)
        f = np.zeros(6) if leg_force is None else np.asarray(leg_force, float)
        wr = np.zeros(6) if wrench is None else np.asarray(wrench, float)
        ok = k.forward_dynamics(np.asarray(pose.position, float), _rotation(pose),
                                np.asarray(v, float), np.asarray(w, float), self.base,
                                self.plat, self.mp, g, f, wr, acc, mass, self._ws)  # fmt: skip
        if not ok:
            raise SimulationError("mass matrix is singular")
        return acc

    def energy(self, pose: Pose, v, w, gravity=None) -> float:
        """Kinetic plus potential energy [J] (potential of gravity, zero at the base plane).

        Parameters
        ----------
        pose : Pose
            Platform pose.
        v, w : (3,) array_like
            Platform linear [m/s] and angular [rad/s] velocity.
        gravity : (3,) array_like, optional
            Gravity [m/s^2] (default: the device's).
        """
        g = self.gravity if gravity is None else np.asarray(gravity, float)
        mass, *_ = self.terms(pose, v, w, g)
        xi = np.concatenate([v, w])
        kinetic = 0.5 * xi @ mass @ xi
        mpar = self.params.mass
        rot = _rotation(pose)
        c = np.asarray(pose.position, float)
        pot = -mpar.platform_mass * g @ c
        for i in range(6):
            a = c + rot @ self.plat[i]
            d = a - self.base[i]
            u = d / np.linalg.norm(d)
            c1 = self.base[i] + mpar.lower_leg_com * u
            c2 = a - mpar.upper_leg_com * u
            pot -= mpar.lower_leg_mass * g @ c1 + mpar.upper_leg_mass * g @ c2
        return float(kinetic + pot)
