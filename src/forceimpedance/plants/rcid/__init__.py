"""The RCID: a 6-dof Gough-Stewart mini-manipulator carried by an industrial robot.

Parameters (:mod:`.params`), the device object over the compiled model (:mod:`.device`),
the profiled contact surface (:mod:`.surface`), the sensors' tables (:mod:`.sensors`) and
the velocity observer's design (:mod:`.observer`).
"""

from forceimpedance.plants.rcid.device import RCID, platform_from_rotvec, platform_pose
from forceimpedance.plants.rcid.params import (
    AccelerationLoop,
    Actuators,
    Geometry,
    MassProperties,
    Observer,
    RCIDParams,
    Sensors,
)
from forceimpedance.plants.rcid.surface import ProfiledSurface

__all__ = [
    "RCID",
    "Actuators",
    "Geometry",
    "AccelerationLoop",
    "MassProperties",
    "Observer",
    "platform_from_rotvec",
    "platform_pose",
    "RCIDParams",
    "Sensors",
    "ProfiledSurface",
]
