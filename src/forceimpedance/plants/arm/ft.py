"""Force/torque preprocessing: bias and payload identified by least squares from static
poses, tool gravity compensation, a first-order low-pass, and the saturation bit.

Sensor model (MuJoCo's force and torque sensors at the sensor site): the reading is the
wrench the wrist exerts on the tool, in the sensor frame, about the sensor origin, plus a
constant bias ``(b_f, b_t)``. Held still in free space at orientation ``R = R_base_sensor``
it reads ``f = b_f + w u``, ``t = b_t + c x (w u)`` with ``u = R^T e_z`` (the base's up in
sensor coordinates), ``w = m g`` the tool's weight [N] and ``c`` its centre of mass [m].
The forces of several poses give ``(w, b_f)`` linearly; with ``w`` known the torques give
``(c, b_t)`` linearly (``c x (w u) = -[w u]x c``). In contact, the compensated reading
``(f - b_f - w u, t - b_t - c x (w u))`` is the wrench the tool exerts on the environment
(the controller's ``fe``), about the sensor origin; the tool's own inertial forces are not
compensated (below 0.1 N at the scenarios' accelerations).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from forceimpedance.errors import ParameterError
from forceimpedance.kernels.controller import F_FORCE_SAT
from forceimpedance.spatial import cross, skew

GRAVITY = 9.81  # m/s^2, MuJoCo's default |g|


@dataclass(frozen=True)
class Payload:
    """The identified bias and tool gravity.

    Parameters
    ----------
    weight : float
        Tool weight ``m g`` [N].
    com : np.ndarray
        Centre of mass in the sensor frame [m].
    bias : np.ndarray
        Force then torque bias [N, N m], shape (6,).
    residual : float
        RMS of the force fit residual [N].
    """

    weight: float
    com: np.ndarray
    bias: np.ndarray
    residual: float

    @property
    def mass(self) -> float:
        """Tool mass [kg]."""
        return self.weight / GRAVITY


def identify_payload(forces: np.ndarray, torques: np.ndarray, rotations: np.ndarray) -> Payload:
    """Bias, weight and centre of mass by least squares from static readings (module
    docstring).

    Parameters
    ----------
    forces, torques : (n, 3) array
        Mean readings per pose [N], [N m], sensor frame.
    rotations : (n, 3, 3) array
        ``R_base_sensor`` per pose.

    Returns
    -------
    Payload

    Raises
    ------
    ParameterError
        With fewer than 4 poses, or poses whose up directions do not span 3 dimensions
        (the bias and the weight are then not separable).
    """
    f = np.asarray(forces, float)
    t = np.asarray(torques, float)
    r = np.asarray(rotations, float)
    n = f.shape[0]
    if n < 4 or f.shape != (n, 3) or t.shape != (n, 3) or r.shape != (n, 3, 3):
        raise ParameterError(f"identify_payload needs >= 4 poses of (3,) readings, got {n}")
    u = r[:, 2, :]  # R^T e_z: the third row of each R
    a = np.zeros((3 * n, 4))
    a[:, 0] = u.reshape(-1)
    a[:, 1:] = np.tile(np.eye(3), (n, 1))
    if np.linalg.matrix_rank(a) < 4 or np.linalg.svd(u, compute_uv=False)[-1] < 0.1:
        raise ParameterError("identify_payload needs poses whose up directions span 3-D")
    sol, *_ = np.linalg.lstsq(a, f.reshape(-1), rcond=None)
    weight, bias_f = float(sol[0]), sol[1:]
    res = float(np.sqrt(np.mean((a @ sol - f.reshape(-1)) ** 2)))
    b = np.zeros((3 * n, 6))
    for i in range(n):
        b[3 * i : 3 * i + 3, :3] = -skew(weight * u[i])
        b[3 * i : 3 * i + 3, 3:] = np.eye(3)
    sol2, *_ = np.linalg.lstsq(b, t.reshape(-1), rcond=None)
    return Payload(weight, sol2[:3], np.r_[bias_f, sol2[3:]], res)


class FTPreprocessor:
    """Tare, gravity compensation and low-pass of the wrist F/T readings, per sample.

    Parameters
    ----------
    payload : Payload or None
        The identified bias and tool (None: raw readings, no compensation).
    period : float
        Sample period [s], > 0.
    cutoff_hz : float
        Low-pass cut-off [Hz], > 0 (inf: no filter). Its delay at low frequency is
        ``1 / (2 pi cutoff)`` (:attr:`delay`).
    force_range : float
        Range of each force channel [N]; a raw reading at or beyond it sets ``F_FORCE_SAT``.
    """

    def __init__(self, payload: Payload | None, period: float, cutoff_hz: float,
                 force_range: float):  # fmt: skip
        if not period > 0.0:
            raise ParameterError(f"period must be > 0, got {period!r}")
        self.payload = payload
        self.alpha = (
            1.0 if math.isinf(cutoff_hz) else 1.0 - math.exp(-2 * math.pi * cutoff_hz * period)
        )
        self.delay = 0.0 if math.isinf(cutoff_hz) else 1.0 / (2 * math.pi * cutoff_hz)
        self.force_range = float(force_range)
        self.y = None
        self._x = np.zeros(6)  # this sample's compensated wrench (step's scratch buffer)

    def compensate(self, reading: np.ndarray, r_base_sensor: np.ndarray) -> np.ndarray:
        """The wrench the tool exerts on the environment, about the sensor origin, sensor
        frame (unfiltered).

        Parameters
        ----------
        reading : (6,) array
            Raw force [N] and torque [N m], sensor frame.
        r_base_sensor : (3, 3) array
            Sensor orientation.

        Returns
        -------
        np.ndarray
            Shape (6,) [N, N m]; the reading itself when there is no payload.
        """
        return self._compensate(np.array(reading, dtype=float), r_base_sensor)

    def _compensate(self, out: np.ndarray, r_base_sensor: np.ndarray) -> np.ndarray:
        # in place on out (a float64 copy of the reading): minus the bias, minus the tool's
        # weight w u (u = R^T e_z, the third row of R) and its moment c x (w u)
        p = self.payload
        if p is None:
            return out
        g = p.weight * r_base_sensor[2, :]
        out -= p.bias
        out[:3] -= g
        out[3:] -= cross(p.com, g)
        return out

    def step(self, reading: np.ndarray, r_base_sensor: np.ndarray) -> tuple[np.ndarray, int]:
        """One sample: compensated, filtered wrench and the health bits.

        Parameters
        ----------
        reading : (6,) array
            Raw force [N] and torque [N m], sensor frame.
        r_base_sensor : (3, 3) array
            Sensor orientation.

        Returns
        -------
        wrench : np.ndarray
            Shape (6,), sensor frame, about the sensor origin.
        health : int
            ``F_FORCE_SAT`` when a force channel is at the range, else 0.
        """
        fr = self.force_range
        health = (F_FORCE_SAT if abs(reading[0]) >= fr or abs(reading[1]) >= fr
                  or abs(reading[2]) >= fr else 0)  # fmt: skip
        x = self._x
        x[:] = reading
        np.minimum(np.maximum(x[:3], -fr, out=x[:3]), fr, out=x[:3])  # np.clip, in place
        self._compensate(x, r_base_sensor)
        y = self.y
        if y is None or not np.isfinite(y).all():
            self.y = x.copy()
        else:
            y += self.alpha * (x - y)
        return self.y, health
