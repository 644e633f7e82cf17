"""Transducer models: additive Gaussian noise (pre-drawn from a seeded generator) then
quantisation to the sensor's resolution."""

from __future__ import annotations

import numpy as np

from forceimpedance.plants.rcid.params import Sensors


def sensor_table(s: Sensors) -> np.ndarray:
    """(noise, resolution) rows for legs, linear acc., angular acc., force, torque.

    Parameters
    ----------
    s : Sensors

    Returns
    -------
    np.ndarray
        Shape (5, 2), in [m], [m/s^2], [rad/s^2], [N], [N m]; zeros when the sensors are
        disabled.
    """
    if not s.enabled:
        return np.zeros((5, 2))
    return np.array(
        [
            [s.leg_noise, s.leg_resolution],
            [s.acc_noise, s.acc_resolution],
            [s.angacc_noise, s.angacc_resolution],
            [s.force_noise, s.force_resolution],
            [s.torque_noise, s.torque_resolution],
        ]
    )


def draw_noise(seed: int, n_samples: int) -> np.ndarray:
    """Standard normal draws for every transducer channel.

    Scaled by each sensor's noise level inside the simulator.

    Parameters
    ----------
    seed : int
        Seed of ``numpy.random.default_rng``.
    n_samples : int
        Number of samples.

    Returns
    -------
    np.ndarray
        Shape (n_samples, 18): legs 0-5, accelerations 6-11, force/torque 12-17.
    """
    rng = np.random.default_rng(seed)
    return rng.standard_normal((n_samples, 18))
