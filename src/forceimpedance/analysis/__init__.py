"""Closed-loop analysis of the force-impedance controller (python-control)."""

from forceimpedance.analysis.closed_loop import (
    ClosedLoop,
    admittance,
    closed_loop,
    closed_loop_equal,
    gx,
    impedance_poly,
    static_force,
)
from forceimpedance.analysis.continuous import (
    characteristic_split,
    closed_loop_poles,
    kf_bound_eq16,
    kf_bound_ke_independent,
    kf_max,
    kf_max_general,
    routh_stable,
    routh_table,
)
from forceimpedance.analysis.design import design_contact
from forceimpedance.analysis.impact import approach_peak, contact_model, contact_response
from forceimpedance.analysis.loop_model import LoopModel, sampled_kf_max
from forceimpedance.analysis.stability import check_controller_stability, checked_controller
from forceimpedance.analysis.verdict import stability_verdict

__all__ = [
    "LoopModel",
    "check_controller_stability",
    "checked_controller",
    "design_contact",
    "sampled_kf_max",
    "stability_verdict",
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
