"""The arm plant: the Kinova Jaco (shipped with dm_control) in MuJoCo with a tool on a wrist
force/torque sensor, a MuJoCo contact surface, and F/T preprocessing."""

from forceimpedance.plants.arm.ft import FTPreprocessor, Payload, identify_payload
from forceimpedance.plants.arm.params import INTERFACES, ArmParams

__all__ = ["INTERFACES", "ArmParams", "FTPreprocessor", "Payload", "identify_payload"]
