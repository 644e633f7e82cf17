"""The RCID: a 6-dof Gough-Stewart mini-manipulator carried by an industrial robot.

Parameters (:mod:`.params`), the device object over the compiled model (:mod:`.device`),
the profiled contact surface (:mod:`.surface`), the sensors' tables (:mod:`.sensors`) and
the velocity observer's design (:mod:`.observer`).
"""

from forceimpedance.plants.rcid.device import RCID, Pose
from forceimpedance.plants.rcid.params import (
    Actuators,
    Geometry,
    InnerLoop,
    MassProperties,
    Observer,
    RCIDParams,
    Sensors,
)
from forceimpedance.plants.rcid.surface import Surface

__all__ = [
    "RCID",
    "Actuators",
    "Geometry",
    "InnerLoop",
    "MassProperties",
    "Observer",
    "Pose",
    "RCIDParams",
    "Sensors",
    "Surface",
]
