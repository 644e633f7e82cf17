"""Before an RCID run: is its normal force loop stable at the rates it will run at?

The check itself is :func:`forceimpedance.analysis.check_controller_stability` (the one
implementation of the pre-run check, its bound, messages, warning and strict refusal; the
1-dof demo task calls it directly). This module is its adapter for a built RCID scenario:
it reads the run's controller, surface stiffness, device and rates off the
:class:`~forceimpedance.sim.rcid.RCIDRun` and checks the axis the surface's stiffness acts
along, the normal axis z, on the RCID axis model
(:func:`~forceimpedance.analysis.rcid_axis.kf_max_rcid`: the axis with its actuators, force
feedforward and observer). A gain at or beyond the bound is a
:class:`~forceimpedance.errors.StabilityWarning`, or with ``strict`` a
:class:`~forceimpedance.errors.StabilityError` (``fic run --strict``: exit status 3). (This
lives in ``studies/``, the layer that has both the simulators and the analysis; the runners
of ``sim/`` instead report what the run did, ``result.contact_status``.)
"""

from __future__ import annotations

from forceimpedance.analysis.loop_model import LoopModel, sampled_kf_max
from forceimpedance.analysis.stability import check_controller_stability
from forceimpedance.sim.rcid import RCIDRun

RCID_NORMAL_AXIS = 2  # z: the axis pressed into the surface


def _loop(run: RCIDRun) -> LoopModel:
    return LoopModel.for_plant("rcid", run.rates.controller_dt, run.rates.inner_dt,
                               rcid_params=run.device)  # fmt: skip


def rcid_bound(run: RCIDRun) -> float:
    """The RCID axis model's largest stable KF for this run's normal axis [1/s].

    Parameters
    ----------
    run : RCIDRun
        The run (its gains, surface stiffness, device and rates).

    Returns
    -------
    float
        :func:`~forceimpedance.analysis.loop_model.sampled_kf_max` of the normal axis on
        the RCID axis model [1/s].
    """
    return sampled_kf_max(run.free, run.contact, run.surface.stiffness, _loop(run),
                          RCID_NORMAL_AXIS)  # fmt: skip


def check_rcid(run: RCIDRun, strict: bool = False, stacklevel: int | None = None) -> bool:
    """Check an RCID run's normal force loop against the RCID axis model's sampled bound.

    Only a law whose force loop is the fixed-gain push integrator the model holds is
    checked (:attr:`Law.kf_bound <forceimpedance.laws.Law.kf_bound>`: the force-impedance
    controller; not the baselines' force loops nor the adaptive law's scheduled gain).

    Parameters
    ----------
    run : RCIDRun
        The run.
    strict : bool
        Raise instead of warning.
    stacklevel : int, optional
        Where the warning points, counted from the caller; default: the first line outside
        forceimpedance.

    Returns
    -------
    bool
        True when the normal axis is inside its bound (or the controller is a baseline, or
        has no force loop on the normal axis).

    Raises
    ------
    StabilityError
        With ``strict``, when the gain is at or beyond the bound.

    Warns
    -----
    StabilityWarning
        Without ``strict``, when the gain is at or beyond the bound.
    """
    if not run.law.law.kf_bound:  # the model's loop is the fixed-KF push integrator
        return True
    ctrl = run.law.build(run.rates.controller_dt, run.free, run.contact)
    return check_controller_stability(
        ctrl, run.surface.stiffness, stacklevel=None if stacklevel is None else stacklevel + 1,
        inner_dt=run.rates.inner_dt,
        plant="rcid", rcid_params=run.device, axes=(RCID_NORMAL_AXIS,),
        on_unstable="raise" if strict else "warn",
    )  # fmt: skip
