"""Closed-loop analysis of the force-impedance controller (python-control)."""

from .closed_loop import (
    ClosedLoop,
    admittance,
    closed_loop,
    closed_loop_equal,
    gx,
    impedance_poly,
    static_force,
)
from .impact import approach_peak, contact_model, contact_response
from .stability import (
    characteristic_split,
    closed_loop_poles,
    kf_bound_eq16,
    kf_bound_ke_independent,
    kf_max,
    kf_max_general,
    routh_stable,
    routh_table,
)

__all__ = [
    "ClosedLoop",
    "admittance",
    "approach_peak",
    "contact_model",
    "contact_response",
    "closed_loop",
    "closed_loop_equal",
    "characteristic_split",
    "closed_loop_poles",
    "gx",
    "impedance_poly",
    "kf_bound_eq16",
    "kf_bound_ke_independent",
    "kf_max",
    "kf_max_general",
    "routh_stable",
    "routh_table",
    "static_force",
]
