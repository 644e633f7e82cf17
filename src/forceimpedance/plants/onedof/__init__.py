"""The 1-dof plant: one task axis, its inner acceleration loop, surface and force sensor."""

from forceimpedance.plants.onedof.inner_loop import InnerLoop, discretize
from forceimpedance.plants.onedof.sensor import ForceSensor
from forceimpedance.plants.onedof.surface import ElasticSurface, Surface

__all__ = ["ElasticSurface", "ForceSensor", "InnerLoop", "Surface", "discretize"]
