"""Plants driven by the controllers' acceleration reference."""

from .inner_loop import InnerLoop

__all__ = ["InnerLoop"]
