"""Contact environments."""

from .surface import ElasticSurface

__all__ = ["ElasticSurface"]
