"""Every parameter of the simulated RCID, in one place (reasons in docs/rcid.md).

SI units throughout. Frames: the task/surface frame W has x along the surface (the sliding
direction) and z along the inward surface normal (the tool approaches along +z, so a pushing
contact force is positive, as in the 1-dof convention). The RCID base frame B is carried by
the industrial robot with the orientation of W (the robot translates it); the platform frame
P has its origin at the centre of mass of platform + force sensor + tool.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field, fields

import numpy as np

from forceimpedance import _validate as v
from forceimpedance._validate import strict_kwargs


def _check_positive(obj, names):
    for name in names:
        object.__setattr__(obj, name, v.positive(name, getattr(obj, name)))


def _check_range(obj, names, low, high, unit, why):
    for name in names:
        object.__setattr__(obj, name, v.bounded(name, getattr(obj, name), low, high, unit, why))


# Physical ranges of the device's masses and inertias: a Gough-Stewart platform from a
# micro-positioner's (grams) to a motion simulator's (a tonne).
MASS_RANGE = (1e-3, 1e3)  # kg
INERTIA_RANGE = (1e-9, 1e3)  # kg m^2: a gram at 1 mm to a tonne at 1 m
_WHY = "a Gough-Stewart platform from a micro-positioner to a motion simulator"


def _check_nonneg(obj, names):
    for name in names:
        object.__setattr__(obj, name, v.nonnegative(name, getattr(obj, name)))


@strict_kwargs
@dataclass(frozen=True)
class Geometry:
    """6-UPS Gough-Stewart geometry (semi-regular hexagons).

    Parameters
    ----------
    base_radius : float
        Radius of the circle of the base universal joints [m], > 0.
    base_half_angle_deg : float
        Half the angle between the two joints of a base pair [deg], in (0, 60).
    platform_radius : float
        Radius of the circle of the platform spherical joints [m], > 0.
    platform_half_angle_deg : float
        Half the angle between the two joints of a platform pair [deg], in (0, 60).
    home_height : float
        Base joint plane to platform joint plane at the home pose [m], > 0.
    joint_plane_offset : float
        Platform joint plane behind the platform's centre of mass [m], >= 0.
    tool_length : float
        Centre of mass to tool tip along the platform z axis [m], > 0.
    stroke : float
        Leg travel each side of its home length [m], > 0.

    Raises
    ------
    ParameterError
        If a value is out of its range.
    """

    base_radius: float = 0.100  # m, circle of the base universal joints
    base_half_angle_deg: float = 12.0  # deg, half the angle between the two joints of a pair
    platform_radius: float = 0.070  # m, circle of the platform spherical joints
    platform_half_angle_deg: float = 12.0  # deg
    home_height: float = 0.100  # m, base joint plane to platform joint plane
    joint_plane_offset: float = 0.010  # m, platform joint plane behind the centre of mass
    tool_length: float = 0.060  # m, centre of mass to tool tip along the platform z axis
    stroke: float = 0.015  # m, leg travel each side of its home length

    def __post_init__(self):
        _check_positive(self, [f.name for f in fields(self) if f.name != "joint_plane_offset"])
        _check_nonneg(self, ["joint_plane_offset"])
        if not self.base_half_angle_deg < 60.0 or not self.platform_half_angle_deg < 60.0:
            raise v.ParameterError("joint half angles must be < 60 deg")

    def base_points(self) -> np.ndarray:
        """Base joint centres b_i in B [m], shape (6, 3)."""
        out = np.zeros((6, 3))
        d = math.radians(self.base_half_angle_deg)
        for k in range(3):
            c = math.radians(120.0 * k)
            for j, s in enumerate((-1.0, 1.0)):
                a = c + s * d
                out[2 * k + j] = (self.base_radius * math.cos(a), self.base_radius * math.sin(a), 0)
        return out

    def platform_points(self) -> np.ndarray:
        """Platform joint centres p_i in P [m], shape (6, 3); leg i joins b_i to p_i."""
        out = np.zeros((6, 3))
        d = math.radians(self.platform_half_angle_deg)
        r = self.platform_radius
        # Leg 2k+j goes from the base pair at 120k deg to the neighbouring platform pairs at
        # 120k -+ 60 deg, which makes the legs cross over in the usual Stewart pattern.
        for k in range(3):
            for j, s in enumerate((-1.0, 1.0)):
                c = math.radians(120.0 * k + s * 60.0)
                a = c - s * d
                out[2 * k + j] = (r * math.cos(a), r * math.sin(a), -self.joint_plane_offset)
        return out

    def home_position(self) -> np.ndarray:
        """Platform centre of mass in B at the home pose [m]."""
        return np.array([0.0, 0.0, self.home_height + self.joint_plane_offset])

    def tool_offset(self) -> np.ndarray:
        """Tool tip in P [m]."""
        return np.array([0.0, 0.0, self.tool_length])


@strict_kwargs
@dataclass(frozen=True)
class MassProperties:
    """Moving platform (with force sensor and tool) and two-body legs.

    Parameters
    ----------
    platform_mass : float
        Platform with force sensor and tool [kg], in [1e-3, 1e3].
    platform_inertia : sequence of 3 float
        Principal inertias about P's axes at the centre of mass [kg m^2], in [1e-9, 1e3].
    lower_leg_mass : float
        Actuator stator, pivoting about the base joint [kg], in [1e-3, 1e3].
    lower_leg_com : float
        Its centre of mass from the base joint along the leg [m], > 0.
    lower_leg_inertia : float
        Its transverse inertia about its centre of mass [kg m^2], in [1e-9, 1e3].
    upper_leg_mass : float
        Actuator rod, sliding in the stator [kg], in [1e-3, 1e3].
    upper_leg_com : float
        Its centre of mass from the platform joint back along the leg [m], > 0.
    upper_leg_inertia : float
        Its transverse inertia about its centre of mass [kg m^2], in [1e-9, 1e3].
    leg_damping : float
        Viscous friction of each prismatic joint [N s/m], >= 0.

    The ranges of masses and inertias span Gough-Stewart platforms from a
    micro-positioner's (grams) to a motion simulator's (a tonne).

    Raises
    ------
    ParameterError
        If a value is out of its range.
    """

    platform_mass: float = 1.5  # kg
    platform_inertia: tuple = (4.0e-3, 4.0e-3, 6.0e-3)  # kg m^2 about P's axes at the CoM
    lower_leg_mass: float = 0.25  # kg, actuator stator, pivots about the base joint
    lower_leg_com: float = 0.040  # m, from the base joint along the leg
    lower_leg_inertia: float = 1.5e-4  # kg m^2, transverse, about its CoM
    upper_leg_mass: float = 0.12  # kg, actuator rod, slides in the stator
    upper_leg_com: float = 0.040  # m, from the platform joint back along the leg
    upper_leg_inertia: float = 6.0e-5  # kg m^2, transverse, about its CoM
    leg_damping: float = 10.0  # N s/m, viscous friction of each prismatic joint

    def __post_init__(self):
        _check_positive(self, ["lower_leg_com", "upper_leg_com"])
        _check_range(self, ["platform_mass", "lower_leg_mass", "upper_leg_mass"], *MASS_RANGE,
                     "kg", _WHY)  # fmt: skip
        _check_range(self, ["lower_leg_inertia", "upper_leg_inertia"], *INERTIA_RANGE,
                     "kg m^2", _WHY)  # fmt: skip
        _check_nonneg(self, ["leg_damping"])

        def inertia(name, value):
            return v.bounded(name, value, *INERTIA_RANGE, "kg m^2", _WHY)

        object.__setattr__(
            self, "platform_inertia",
            tuple(v.axis_vector("platform_inertia", self.platform_inertia, inertia, 3)),
        )  # fmt: skip


@strict_kwargs
@dataclass(frozen=True)
class Actuators:
    """Voice-coil force actuators behind current amplifiers, commanded through a DAC.

    Parameters
    ----------
    bandwidth : float
        Force response of amplifier and voice coil, first order [rad/s], > 0.
    force_max : float
        Saturation of each leg force [N], > 0.
    dac_bits : int
        Resolution of the DAC over [-force_max, force_max] [bit], 4..32.

    Raises
    ------
    ParameterError
        If a value is out of its range.
    """

    bandwidth: float = 2500.0  # rad/s, force response of amplifier + voice coil (first order)
    force_max: float = 250.0  # N, saturation of each leg force
    dac_bits: int = 16  # over [-force_max, force_max]

    def __post_init__(self):
        _check_positive(self, ["bandwidth", "force_max"])
        if not 4 <= int(self.dac_bits) <= 32:
            raise v.ParameterError(f"dac_bits must be in 4..32, got {self.dac_bits!r}")


@strict_kwargs
@dataclass(frozen=True)
class Sensors:
    """Noise (standard deviation) and quantisation step of each transducer.

    Every noise and resolution is >= 0 (0: none).

    Parameters
    ----------
    leg_noise, leg_resolution : float
        Leg length sensors (optical linear encoders) [m].
    acc_noise, acc_resolution : float
        Linear accelerometers [m/s^2].
    angacc_noise, angacc_resolution : float
        Angular acceleration from accelerometer pairs [rad/s^2].
    force_noise, force_resolution : float
        Force channels of the 6-axis force/torque sensor [N].
    torque_noise, torque_resolution : float
        Its torque channels [N m].
    force_range : float
        Measuring range of the force channels [N], > 0; readings are clipped to it and
        flagged to the controller as saturated.
    enabled : bool
        False: ideal sensors (no noise, no quantisation, no range).

    Raises
    ------
    ParameterError
        If a value is out of its range.
    """

    leg_noise: float = 0.2e-6  # m, leg length sensors (optical linear encoders)
    leg_resolution: float = 0.5e-6  # m
    acc_noise: float = 0.02  # m/s^2, linear accelerometers
    acc_resolution: float = 2e-3  # m/s^2
    angacc_noise: float = 0.2  # rad/s^2, angular acceleration from accelerometer pairs
    angacc_resolution: float = 0.01  # rad/s^2
    force_noise: float = 0.1  # N, 6-axis force/torque sensor
    force_resolution: float = 0.05  # N
    torque_noise: float = 3e-3  # N m
    torque_resolution: float = 2e-3  # N m
    # N, measuring range of the force channels (a mini 6-axis F/T cell's normal range);
    # readings are clipped to it and flagged to the controller as saturated
    force_range: float = 1000.0
    enabled: bool = True  # False: ideal sensors (no noise, no quantisation, no range)

    def __post_init__(self):
        _check_nonneg(self, [f.name for f in fields(self) if f.name != "enabled"])
        if not self.force_range > 0:
            raise v.ParameterError(f"force_range must be > 0 [N], got {self.force_range!r}")

    def force_sigma(self) -> float:
        """Standard deviation [N] of a force reading: the noise and the quantisation step's
        uniform error, ``sqrt(force_noise^2 + force_resolution^2 / 12)`` (0 for ideal
        sensors).

        Returns
        -------
        float
        """
        if not self.enabled:
            return 0.0
        return (self.force_noise**2 + self.force_resolution**2 / 12.0) ** 0.5


@strict_kwargs
@dataclass(frozen=True)
class AccelerationLoop:
    """The 1 kHz task-space acceleration loop (model-based linearisation and decoupling).

    Parameters
    ----------
    period : float
        Sample period of the inner loop [s], in [1e-6, 1] (default 1 ms, the paper's
        1 kHz).
    integral_gain : float
        Integral action on the acceleration error [1/s], >= 0 (default 0: off, see
        docs/rcid.md).
    feedforward : float
        Share of the reference acceleration fed forward [-], >= 0.
    reference_filter : float
        Bandwidth of the first-order shaping of the reference [rad/s], >= 0 (0: none).

    Raises
    ------
    ParameterError
        If a value is out of its range.
    """

    period: float = 1e-3  # s
    integral_gain: float = 0.0  # 1/s, integral action on the acceleration error (off: see docs)
    feedforward: float = 1.0  # share of the reference acceleration fed forward
    reference_filter: float = 410.0  # rad/s, first-order shaping of the reference (0: none)

    def __post_init__(self):
        object.__setattr__(self, "period", v.period("period", self.period))
        _check_nonneg(self, ["integral_gain", "feedforward", "reference_filter"])


@strict_kwargs
@dataclass(frozen=True)
class Observer:
    """Velocity observer (position + measured acceleration), run at the inner-loop rate.

    Parameters
    ----------
    bandwidth : float
        Both poles of the estimation error [rad/s], > 0
        (:func:`forceimpedance.plants.rcid.observer.gains`).

    Raises
    ------
    ParameterError
        If ``bandwidth`` is not > 0.
    """

    bandwidth: float = 250.0  # rad/s, both poles of the estimation error

    def __post_init__(self):
        _check_positive(self, ["bandwidth"])


@strict_kwargs
@dataclass(frozen=True)
class RCIDParams:
    """The whole simulated device.

    Parameters
    ----------
    geometry : Geometry
        Joint positions, tool and leg stroke.
    mass : MassProperties
        Platform and legs.
    actuators : Actuators
        Leg force actuators.
    sensors : Sensors
        Transducer noise and resolution.
    inner_loop : AccelerationLoop
        The task-space acceleration loop.
    observer : Observer
        The velocity observer.
    gravity : float
        Gravitational acceleration along +z of W [m/s^2], >= 0 (the tool points down at
        the surface).

    Raises
    ------
    ParameterError
        If ``gravity`` is negative or not finite.
    """

    geometry: Geometry = field(default_factory=Geometry)
    mass: MassProperties = field(default_factory=MassProperties)
    actuators: Actuators = field(default_factory=Actuators)
    sensors: Sensors = field(default_factory=Sensors)
    inner_loop: AccelerationLoop = field(default_factory=AccelerationLoop)
    observer: Observer = field(default_factory=Observer)
    gravity: float = 9.81  # m/s^2, along +z of W (the tool points down at the surface)

    def __post_init__(self):
        object.__setattr__(self, "gravity", v.nonnegative("gravity", self.gravity))


def pack_mass(m: MassProperties) -> np.ndarray:
    """The mass properties as the row the compiled model reads.

    Parameters
    ----------
    m : MassProperties

    Returns
    -------
    np.ndarray
        Shape (11,): platform mass [kg], its inertias Ixx, Iyy, Izz [kg m^2], lower leg
        mass [kg], centre of mass [m] and inertia [kg m^2], the same for the upper leg, leg
        damping [N s/m].
    """
    ixx, iyy, izz = m.platform_inertia
    return np.array(
        [m.platform_mass, ixx, iyy, izz, m.lower_leg_mass, m.lower_leg_com, m.lower_leg_inertia,
         m.upper_leg_mass, m.upper_leg_com, m.upper_leg_inertia, m.leg_damping]
    )  # fmt: skip
