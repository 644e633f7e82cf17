"""The check a controller gets before a run: each axis's KF against the stability bound at
the real rates over a stiffness or a range (:func:`check_controller_stability`,
:func:`checked_controller`), and what an axis beyond it does (a warning, an error or
nothing). The bounds are :mod:`.continuous` (continuous time) and :mod:`.loop_model`
(the sampled loop)."""

from __future__ import annotations

import math
import warnings
from collections.abc import Sequence
from typing import TYPE_CHECKING

import numpy as np

from forceimpedance import _validate as v
from forceimpedance.analysis.continuous import kf_max
from forceimpedance.analysis.loop_model import LoopModel, sampled_kf_max, stiffness_grid
from forceimpedance.errors import ParameterError, StabilityError, StabilityWarning
from forceimpedance.plants.onedof.inner_loop import InnerLoop

if TYPE_CHECKING:
    from forceimpedance.controllers.base import Controller
    from forceimpedance.plants.rcid.params import RCIDParams  # (scipy.spatial: at use)

#: Exit status of ``fic stability`` and ``fic design`` when the loop is unstable at the
#: real rates or no stable choice exists (2 is bad input).
EXIT_UNSTABLE = 3

ON_UNSTABLE = ("warn", "raise", "ignore")


AXIS_NAMES = ("x", "y", "z", "rx", "ry", "rz")  # of a 6-axis (task-space) gain set


def check_controller_stability(
    controller: Controller, Ke: float | tuple[float, float], inner_loop: InnerLoop | None = None,
    stacklevel: int | None = None, *, inner_dt: float = 1e-3, delay: bool = False,
    plant: str = "1dof", rcid_params: RCIDParams | None = None, sampled: bool = True,
    on_unstable: str = "warn", n: int = 9, axes: Sequence[int] | None = None,
) -> bool:  # fmt: skip
    """Check each axis's force-loop gain against the stability bound at the real rates.

    By default the bound is that of the sampled loop (:func:`sampled_kf_max`): the
    controller's own period, the inner loop (``Gaa(s)`` on the 1-dof plant, or the RCID
    axis model) at ``inner_dt``, and the optional computation delay; ``sampled=False``
    uses the continuous-time bound :func:`kf_max` instead (the paper's eq. 16 and its
    general case, which the sampling can only lower). ``Ke`` may be one stiffness or a
    range, checked on ``n`` log-spaced points. This is the one pre-run check: the demo
    task and, through :func:`forceimpedance.studies.stability_check.check_rcid`, every RCID
    run of ``fic run`` and ``fic reproduce`` use it (``--strict``: ``on_unstable="raise"``).

    Parameters
    ----------
    controller : Controller
        Any controller; one without a force loop is not checked.
    Ke : float or (float, float)
        Environment stiffness [N/m], > 0, or a range ``(ke_min, ke_max)``.
    inner_loop : InnerLoop, optional
        The 1-dof inner-loop model (default: ideal).
    stacklevel : int, optional
        Where the warning points, as in :func:`warnings.warn` but counted from the caller:
        1 is the line calling this function, 2 the line calling that caller; default: the
        first line outside forceimpedance (the user's call, through any of its functions).
    inner_dt : float
        Inner-loop period [s] (default 1 ms); the controller's period must be a whole
        multiple of it.
    delay : bool
        One inner period of computation delay (1-dof plant).
    plant : {"1dof", "rcid"}
        Which model of the loop (:meth:`LoopModel.for_plant`); ``"rcid"`` checks the
        translational axes only.
    rcid_params : RCIDParams, optional
        The RCID's parameters (``plant="rcid"``).
    sampled : bool
        True (default): the sampled loop; False: continuous time.
    on_unstable : {"warn", "raise", "ignore"}
        What an axis beyond its bound does: a :class:`~forceimpedance.StabilityWarning`
        per axis (default), a :class:`~forceimpedance.StabilityError` naming every such
        axis (the command line's ``--strict``: exit status 3), or nothing (the return
        value only).
    n : int
        Points of a stiffness range, 2..400.
    axes : sequence of int, optional
        The axes to check (default: every axis; the RCID model: the translational ones).
        An RCID run checks its normal axis only, ``(2,)``: the surface's stiffness acts
        along it.

    Returns
    -------
    bool
        True when every axis is inside its bound at every stiffness checked.

    Raises
    ------
    ParameterError
        If ``Ke``, an axis or an option is out of range.
    StabilityError
        With ``on_unstable="raise"``, if an axis is at or beyond its bound.

    Warns
    -----
    StabilityWarning
        For each axis whose ``KF`` is at or beyond its bound (``on_unstable="warn"``),
        naming the bound, the stiffness and the rates.

    Examples
    --------
    >>> import warnings
    >>> import forceimpedance as fi
    >>> from forceimpedance.analysis import check_controller_stability
    >>> ctrl = fi.ForceImpedanceController(2e-3, fi.paper_impedance(1), KF=40.0)
    >>> check_controller_stability(ctrl, Ke=2e6)  # 40 < 52.04 1/s at 500 Hz / 1 kHz
    True
    >>> check_controller_stability(ctrl, Ke=2e6, sampled=False)  # 40 < 65.4 1/s (eq. 16)
    True
    >>> with warnings.catch_warnings(record=True) as caught:
    ...     warnings.simplefilter("always")
    ...     ok = check_controller_stability(ctrl, Ke=2e6, inner_loop=fi.InnerLoop())
    >>> ok, caught[0].category.__name__  # 40 > 6.16 1/s with a 400 rad/s inner loop
    (False, 'StabilityWarning')
    >>> check_controller_stability(ctrl, Ke=(1e3, 1e7), on_unstable="ignore")  # 10.2 at 1e7
    False
    """
    _check_on_unstable(on_unstable)
    grid = stiffness_grid(Ke, n)
    if controller.force_loop is None:
        return True
    loop = LoopModel.for_plant(plant, controller.period, inner_dt, inner_loop, delay, rcid_params)
    problems = _problems(controller, grid, loop, sampled, axes)
    _report(problems, on_unstable, stacklevel)
    return not problems


def _check_on_unstable(on_unstable: str) -> None:
    """Refuse an ``on_unstable`` not in :data:`ON_UNSTABLE` (ParameterError)."""
    if on_unstable not in ON_UNSTABLE:
        raise ParameterError(
            f"on_unstable must be one of {', '.join(ON_UNSTABLE)}, got {on_unstable!r}"
        )


def _problems(controller: Controller, grid: np.ndarray, loop: LoopModel, sampled: bool,
              axes: Sequence[int] | None) -> list[str]:  # fmt: skip
    """One sentence per checked axis whose KF is at or beyond its smallest bound over the
    stiffness ``grid`` [N/m], naming the bound, the stiffness and the rates; the axes are
    validated first, and an axis without a force loop (KF 0) is skipped."""
    where, kind = _described(loop, sampled)
    axes = _checked_axes(controller, loop, sampled, axes)
    problems = []
    for i in axes:
        KF = float(controller.force_loop.KF[i])
        if KF == 0.0:
            continue  # no force loop on this axis: nothing to bound
        worst, ke_worst = _worst_bound(controller, grid, loop, i, sampled)
        if KF < worst:
            continue
        problems.append(_problem(controller, i, KF, worst, ke_worst, grid, kind, where))
    return problems


def _described(loop: LoopModel, sampled: bool) -> tuple[str, str]:
    """The rates and model a message names (``where``) and the kind of bound checked
    (sampled-loop or continuous-time)."""
    if sampled:
        return loop.describe(), "sampled-loop"
    inner = loop.inner_loop
    if inner.kind == "ideal":
        return "continuous time, ideal inner loop", "continuous-time"
    where = f"continuous time, {inner.kind} inner loop at {inner.bandwidth:g} rad/s"
    return where, "continuous-time"


def _checked_axes(controller: Controller, loop: LoopModel, sampled: bool,
                  axes: Sequence[int] | None) -> Sequence[int]:  # fmt: skip
    """The axes to check: ``axes`` (each an int of the checkable ones) or every checkable
    axis, all of them or, on the sampled RCID axis model, the translational ones."""
    rcid = sampled and loop.model == "rcid"
    n_check = min(3, controller.n_axes) if rcid else controller.n_axes
    if axes is None:
        axes = range(n_check)
    for i in axes:
        if isinstance(i, bool) or not isinstance(i, (int, np.integer)) or not 0 <= i < n_check:
            raise ParameterError(f"axes must hold axes 0..{n_check - 1}, got {i!r}")
    return axes


def _worst_bound(controller: Controller, grid: np.ndarray, loop: LoopModel, i: int,
                 sampled: bool) -> tuple[float, float]:  # fmt: skip
    """The smallest bound on axis ``i``'s KF over the stiffness grid [1/s] (the sampled loop's
    or the continuous-time one) and the first stiffness where it occurs [N/m]."""
    worst, ke_worst = math.inf, float(grid[0])
    for ke in grid:
        if sampled:
            bound = sampled_kf_max(controller.free, controller.contact, ke, loop, i)
        else:
            bound = kf_max(controller.free, controller.contact, ke, i, loop.inner_loop)
        if bound < worst:
            worst, ke_worst = bound, float(ke)
    return worst, ke_worst


def _problem(controller: Controller, i: int, KF: float, worst: float, ke_worst: float,
             grid: np.ndarray, kind: str, where: str) -> str:  # fmt: skip
    """The sentence for axis ``i`` at or beyond its bound ``worst`` [1/s] at ``ke_worst``
    [N/m]: the contact oscillates, or (no positive bound) the impedance alone is unstable."""
    name = f"axis {i}" + (f" ({AXIS_NAMES[i]})" if controller.n_axes == 6 else "")
    span = (
        f"Ke={ke_worst:g} N/m"
        if grid.size == 1
        else f"Ke={ke_worst:g} N/m (worst of {grid[0]:g}..{grid[-1]:g} N/m)"
    )
    if worst > 0.0:
        return (f"KF={KF:g} 1/s on {name} is at or beyond the {kind} bound {worst:.4g} 1/s "
                f"for {span} ({where}): the contact will oscillate")  # fmt: skip
    return (f"no positive KF is stable on {name} at {span} ({where}): the impedance alone "
            "is unstable in contact there")  # fmt: skip


def _report(problems: list[str], on_unstable: str, stacklevel: int | None) -> None:
    """Raise the problems as one StabilityError (``"raise"``) or warn each as a
    StabilityWarning (``"warn"``) at :func:`check_controller_stability`'s ``stacklevel``."""
    if problems and on_unstable == "raise":
        raise StabilityError("; ".join(problems) + " (refused: strict checking)")
    if on_unstable == "warn":
        for text in problems:
            # an explicit stacklevel counts from check_controller_stability's caller: this
            # function is one frame deeper (user_stacklevel counts from wherever it is)
            level = v.user_stacklevel() if stacklevel is None else stacklevel + 2
            warnings.warn(text, StabilityWarning, stacklevel=level)


def checked_controller(cls, stiffness, *args, on_unstable: str = "warn",
                       check: dict | None = None, **kwargs) -> Controller:  # fmt: skip
    """Build a controller and check it against a stiffness range at once.

    ``checked_controller(ForceImpedanceController, (1e3, 1e7), 2e-3, gains, KF=40.0)`` is
    ``ForceImpedanceController(2e-3, gains, KF=40.0)`` followed by
    :func:`check_controller_stability` over the range; with ``on_unstable="raise"`` a
    controller unstable somewhere in the range is never returned.

    Parameters
    ----------
    cls : type
        A controller class (a law's, :mod:`forceimpedance.laws`).
    stiffness : float or (float, float)
        Surface stiffness [N/m], or a range ``(ke_min, ke_max)`` [N/m].
    *args, **kwargs
        The class's own arguments.
    on_unstable : {"warn", "raise", "ignore"}
        As for :func:`check_controller_stability`.
    check : dict, optional
        Its other options (``inner_loop``, ``inner_dt`` [s], ``plant`` ...).

    Returns
    -------
    Controller
        The new controller.

    Raises
    ------
    ParameterError
        If an argument is out of range.
    StabilityError
        If ``on_unstable="raise"`` and an axis is beyond its bound somewhere in the range.

    Examples
    --------
    >>> import forceimpedance as fi
    >>> from forceimpedance.analysis import checked_controller
    >>> checked_controller(fi.ForceImpedanceController, (1e3, 1e7), 2e-3,
    ...                    fi.paper_impedance(1), KF=40.0, on_unstable="raise")
    Traceback (most recent call last):
    ...
    forceimpedance.errors.StabilityError: KF=40 1/s on axis 0 is at or beyond the ...
    """
    ctrl = cls(*args, **kwargs)
    check_controller_stability(ctrl, stiffness, on_unstable=on_unstable,
                               **(check or {}))  # fmt: skip
    return ctrl
