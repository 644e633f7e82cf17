"""Before a run: is its force loop stable at the rates it will actually run at?

The continuous-time bounds (eq. 16, :func:`~forceimpedance.analysis.kf_max`) ignore the
sampling; the simulators do not. These checks use the sampled loops of the analysis, built
from the very controller kernel the simulator steps: on the 1-dof plant
:func:`~forceimpedance.analysis.discrete.kf_max_discrete` (controller period, inner-loop
model ``Gaa(s)`` and period, optional computation delay), on the RCID
:func:`~forceimpedance.analysis.rcid_axis.kf_max_rcid` (the normal axis with its actuators,
force feedforward and observer, at the run's controller and inner-loop periods). A gain at
or beyond the bound is a :class:`~forceimpedance.errors.StabilityWarning`, or with
``strict`` a :class:`~forceimpedance.errors.StabilityError`. (This lives in ``studies/``,
the layer that has both the simulators and the analysis; the runners of ``sim/`` instead
report what the run did, ``result.contact_status``.)
"""

from __future__ import annotations

import warnings

from forceimpedance.analysis.discrete import kf_max_discrete
from forceimpedance.analysis.rcid_axis import kf_max_rcid
from forceimpedance.controllers.base import Controller
from forceimpedance.controllers.gains import ForceLoop
from forceimpedance.errors import StabilityError, StabilityWarning
from forceimpedance.plants.onedof.inner_loop import InnerLoop
from forceimpedance.sim.rates import Rates
from forceimpedance.sim.rcid import RCIDRun

RCID_NORMAL_AXIS = 2  # z: the axis pressed into the surface


def _report(problems: list[str], strict: bool, stacklevel: int) -> bool:
    if not problems:
        return True
    if strict:
        raise StabilityError("; ".join(problems) + " (refused: strict checking)")
    for text in problems:
        warnings.warn(text, StabilityWarning, stacklevel=stacklevel + 1)
    return False


def _problem(KF: float, bound: float, where: str, Ke: float, at: str) -> str | None:
    if bound <= 0.0:
        return (f"no positive KF is stable on {where} at Ke={Ke:g} N/m at the real rates "
                f"({at}): the impedance alone is unstable in contact there")  # fmt: skip
    if KF >= bound:
        return (f"KF={KF:g} 1/s on {where} is at or beyond the sampled-loop bound "
                f"{bound:.4g} 1/s for Ke={Ke:g} N/m at the real rates ({at}): the contact "
                "will oscillate")  # fmt: skip
    return None


def check_1dof(
    controller: Controller,
    Ke: float,
    rates: Rates,
    inner_loop: InnerLoop | None = None,
    delay: bool = False,
    strict: bool = False,
    stacklevel: int = 2,
) -> bool:
    """Check a 1-dof run's force loop against the sampled-loop bound, axis by axis.

    Parameters
    ----------
    controller : Controller
        The controller to run; one without a force loop is not checked.
    Ke : float
        Surface stiffness [N/m], > 0.
    rates : Rates
        The run's periods (controller and inner-loop periods [s] are used).
    inner_loop : InnerLoop, optional
        The inner-loop model of the run (default: ideal).
    delay : bool
        One inner period of computation delay (the simulator has none; for a device that
        has).
    strict : bool
        Raise instead of warning.
    stacklevel : int
        Where the warning points, counted from the caller.

    Returns
    -------
    bool
        True when every axis is inside its bound.

    Raises
    ------
    StabilityError
        With ``strict``, when an axis is at or beyond its bound.

    Warns
    -----
    StabilityWarning
        Without ``strict``, for each axis at or beyond its bound.

    Examples
    --------
    >>> import forceimpedance as fi
    >>> from forceimpedance.studies.stability_check import check_1dof
    >>> ctrl = fi.ForceImpedanceController(2e-3, fi.paper_impedance(1), KF=40.0)
    >>> check_1dof(ctrl, 2e6, fi.Rates(), fi.InnerLoop("ideal"))  # bound 52 1/s
    True
    """
    if controller.force_loop is None:
        return True
    inner = inner_loop or InnerLoop("ideal")
    at = (f"controller {rates.controller_dt * 1e3:g} ms, {inner.kind} inner loop"
          + ("" if inner.kind == "ideal" else f" at {inner.bandwidth:g} rad/s")
          + f" sampled every {rates.inner_dt * 1e3:g} ms"
          + (", one inner period of delay" if delay else ""))  # fmt: skip
    problems = []
    for i in range(controller.n_axes):
        bound = kf_max_discrete(controller.free, controller.contact, Ke, rates.controller_dt,
                                rates.inner_dt, inner, delay, axis=i)  # fmt: skip
        text = _problem(float(controller.force_loop.KF[i]), bound, f"axis {i}", Ke, at)
        if text:
            problems.append(text)
    return _report(problems, strict, stacklevel)


def rcid_bound(run: RCIDRun) -> float:
    """The RCID axis model's largest stable KF for this run's normal axis [1/s].

    Parameters
    ----------
    run : RCIDRun
        The run (its gains, surface stiffness, device and rates).

    Returns
    -------
    float
        :func:`~forceimpedance.analysis.rcid_axis.kf_max_rcid` of the normal axis [1/s].
    """
    return kf_max_rcid(run.free, run.contact, run.surface.stiffness, run.device,
                       run.rates.controller_dt, run.rates.inner_dt, RCID_NORMAL_AXIS)  # fmt: skip


def check_rcid(run: RCIDRun, strict: bool = False, stacklevel: int = 2) -> bool:
    """Check an RCID run's normal force loop against the RCID axis model's sampled bound.

    Only the force-impedance controller is checked (the baselines' force loops are not
    the push integrator the model holds).

    Parameters
    ----------
    run : RCIDRun
        The run.
    strict : bool
        Raise instead of warning.
    stacklevel : int
        Where the warning points, counted from the caller.

    Returns
    -------
    bool
        True when the normal axis is inside its bound (or the controller is a baseline).

    Raises
    ------
    StabilityError
        With ``strict``, when the gain is at or beyond the bound.

    Warns
    -----
    StabilityWarning
        Without ``strict``, when the gain is at or beyond the bound.
    """
    if run.controller != "force_impedance":
        return True
    kf = ForceLoop(run.KF, run.alpha).broadcast(6).KF[RCID_NORMAL_AXIS]
    if kf == 0.0:
        return True  # no force loop on the normal axis: nothing to bound
    at = (f"RCID axis model: controller {run.rates.controller_dt * 1e3:g} ms, inner loop "
          f"{run.rates.inner_dt * 1e3:g} ms")  # fmt: skip
    text = _problem(float(kf), rcid_bound(run), "the normal axis (z)", run.surface.stiffness, at)
    return _report([text] if text else [], strict, stacklevel)
