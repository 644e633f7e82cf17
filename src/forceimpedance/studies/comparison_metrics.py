"""The comparison's contact metrics (``fic compare``, docs/benchmarks.md): each one a
registered :class:`~forceimpedance.studies.metric_registry.Metric` with its computation
on a :class:`ContactRun`, in the order of the comparison's CSV."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from forceimpedance.errors import ParameterError
from forceimpedance.studies.metric_registry import (
    CAP_GRACE,
    CAP_GRACE_LONG,
    CAP_GRACE_SHORT,
    CAP_MARGIN,
    CHATTER_WINDOW,
    CONTACT_N,
    IMPACT_WINDOW,
    SETTLE_BAND,
    SETTLE_BAND_FINE,
    SETTLE_FLOOR,
    Metric,
    clean,
    metrics,
    register,
)


def _window(t, w, name):
    if w is None:
        return None
    if not (isinstance(w, list) and len(w) == 2):
        raise ParameterError(f"{name} must be [t0, t1] in s, got {w!r}")
    m = (t >= float(w[0])) & (t <= float(w[1]))
    if not m.any():
        raise ParameterError(f"{name} [{w[0]}, {w[1]}] s holds no sample of the run")
    return m


@dataclass(frozen=True)
class ContactRun:
    """One run as the contact metrics read it (arrays at a common rate; ``x`` along the
    force axis, inward): :meth:`of` builds it.

    Parameters
    ----------
    t : np.ndarray
        Sample instants [s], evenly spaced.
    fe, fd : np.ndarray
        Contact force and force limit (or desired force) [N].
    x, xd : np.ndarray
        Position along the force axis and its reference [m].
    steady : np.ndarray
        Mask of the steady window's samples.
    free : np.ndarray or None
        Mask of the free-space window's samples (None: no window).
    drift : np.ndarray or None
        Tangential tracking error [m] (RCID; None: no tangential axis).
    dt : float
        Sample period [s].
    contact : np.ndarray
        Mask of the samples in contact (``fe > CONTACT_N``).
    first : int or None
        Index of the first contact sample (None: no contact).
    over : np.ndarray
        Mask of the samples violating the cap (``fe > fd (1 + 5 %) + 1 N``).
    settle_from : int or None
        Index of the sample the settling times count from: the later of the first contact
        and the first sample up to the steady window's end where the reference's static
        force reaches fd (:func:`settle_start`; None: no contact).
    """

    t: np.ndarray
    fe: np.ndarray
    fd: np.ndarray
    x: np.ndarray
    xd: np.ndarray
    steady: np.ndarray
    free: np.ndarray | None
    drift: np.ndarray | None
    dt: float
    contact: np.ndarray
    first: int | None
    over: np.ndarray
    settle_from: int | None = None

    @classmethod
    def of(cls, t, fe, fd, x, xd, steady, free=None, drift=None,
           static=None) -> ContactRun:  # fmt: skip
        """The run's arrays and windows, checked.

        Parameters
        ----------
        t : np.ndarray
            Sample instants [s], evenly spaced.
        fe, fd : np.ndarray
            Contact force and force limit (or desired force) [N].
        x, xd : np.ndarray
            Position along the force axis and its reference [m].
        steady : list of 2 float
            Steady window ``[t0, t1]`` [s].
        free : list of 2 float, optional
            Free-space window ``[t0, t1]`` [s].
        drift : np.ndarray, optional
            Tangential tracking error [m].
        static : np.ndarray, optional
            The reference's static force at every sample [N] (:func:`static_force`; None:
            unknown, the settling times count from the first contact).

        Returns
        -------
        ContactRun

        Raises
        ------
        ParameterError
            If a window is not ``[t0, t1]`` or holds no sample.
        """
        ms = _window(t, steady, "steady")
        mf = _window(t, free, "free")
        contact = fe > CONTACT_N
        first = int(np.argmax(contact)) if contact.any() else None
        over = fe > fd * (1.0 + CAP_MARGIN[0]) + CAP_MARGIN[1]
        # settling is measured up to the steady window's end: a reference reaching fd
        # after it (a hump further on) does not move where it counts from
        end = int(np.flatnonzero(ms)[-1]) + 1
        start = settle_start(first, fd[:end], None if static is None else static[:end])
        return cls(t, fe, fd, x, xd, ms, mf, drift, float(t[1] - t[0]), contact, first, over,
                   start)  # fmt: skip

    @property
    def steady_force(self) -> float:
        """Mean force over the steady window [N]."""
        return float(self.fe[self.steady].mean())


def static_force(penetration, kd: float, ke: float, pad_thickness: float = 0.0,
                 pad_stiffness: float = 0.0) -> np.ndarray:
    """The reference's static force: the force at rest of the impedance's stiffness ``kd``
    in series with the surface, the reference ``penetration`` past the surface.

    A plain surface gives ``Kd Ke / (Kd + Ke) s`` (``s`` the reference's penetration); a pad
    of thickness d0 and stiffness k1 over the part (bilinear, as
    :class:`~forceimpedance.plants.onedof.surface.Surface`) gives ``Kd k1 / (Kd + k1) s``
    up to ``k1 d0`` (the pad pressed through, at ``s = d0 (1 + k1 / Kd)``) and
    ``Kd Ke / (Kd + Ke) (s - (1 - k1 / Ke) d0)`` beyond it. The surface's damping does not
    act at rest. 0 off the surface (``s <= 0``).

    Parameters
    ----------
    penetration : array_like
        The reference's penetration past the surface, ``xd - xe`` [m].
    kd : float
        The impedance's stiffness along the force axis (the contact dynamics' Kf) [N/m].
    ke : float
        The surface's stiffness (under the pad, when there is one) [N/m].
    pad_thickness : float
        d0 [m] (0: no pad).
    pad_stiffness : float
        k1 [N/m] (with a pad).

    Returns
    -------
    np.ndarray
        The static force at each sample [N], >= 0.
    """
    s = np.maximum(np.asarray(penetration, dtype=float), 0.0)
    if pad_thickness <= 0.0:
        return kd * ke / (kd + ke) * s
    k1, d0 = pad_stiffness, pad_thickness
    on_pad = kd * k1 / (kd + k1) * s
    through = kd * ke / (kd + ke) * (s - (1.0 - k1 / ke) * d0)
    return np.where(on_pad < k1 * d0, on_pad, through)


def settle_start(first: int | None, fd: np.ndarray, static: np.ndarray | None) -> int | None:
    """The sample the settling times count from: the later of the first contact and the
    first sample where the reference's static force reaches the limit (``static >= fd``).
    Before that moment the reference itself does not ask for fd (a soft part, a slow
    approach): the force rising with it is the plan, not the loop's transient. A run whose
    reference never reaches fd (force limited impedance control), or without ``static``,
    counts from the first contact.

    Parameters
    ----------
    first : int or None
        Index of the first contact sample (None: no contact).
    fd : np.ndarray
        Force limit at every sample [N].
    static : np.ndarray or None
        The reference's static force at every sample [N] (:func:`static_force`).

    Returns
    -------
    int or None
        The index (None without contact).
    """
    if first is None or static is None:
        return first
    reached = np.flatnonzero(np.asarray(static) >= fd)
    return first if reached.size == 0 else max(first, int(reached[0]))


def _impact(r: ContactRun):
    if r.first is None:
        return 0.0
    t0 = r.t[r.first]
    return float(r.fe[(r.t >= t0) & (r.t <= t0 + IMPACT_WINDOW)].max())


def _cap_after(grace: float):
    """The time over the cap [s] from ``grace`` [s] after the first contact on (0 without
    contact); the cap is the limit at each sample (``r.over``)."""

    def cap_after(r: ContactRun):
        if r.first is None:
            return 0.0
        late = r.t >= r.t[r.first] + grace
        return float(np.count_nonzero(r.over & late) * r.dt)

    return cap_after


def _settling(band: float):
    """The time from ``r.settle_from`` (the later of the first contact and the reference's
    static force reaching fd) to the last exit from ``+-band`` of the steady force (at least
    ``band * SETTLE_FLOOR``), taken up to the end of the steady window [s]; 0 when the
    force is in the band from that moment on."""

    def settling(r: ContactRun):
        if r.first is None:
            return None
        f_ss = r.steady_force
        end = int(np.flatnonzero(r.steady)[-1])
        width = band * max(abs(f_ss), SETTLE_FLOOR)
        start = r.settle_from
        outside = np.flatnonzero(np.abs(r.fe[start : end + 1] - f_ss) > width)
        return float(outside[-1] + 1) * r.dt if outside.size else 0.0

    return settling


def _chatter(r: ContactRun):
    n = max(1, int(round(CHATTER_WINDOW / r.dt)))
    seg = r.fe[r.steady]
    if seg.size <= n:
        return None
    smooth = np.convolve(seg, np.ones(n) / n, mode="valid")
    lo = (n - 1) // 2
    return float(np.sqrt(np.mean((seg[lo : lo + smooth.size] - smooth) ** 2)))


def _beyond_xd(r: ContactRun):
    return None if r.first is None else 1e3 * float(np.max((r.x - r.xd)[r.contact]))


_CAP = f"fe > {1 + CAP_MARGIN[0]:g} fd + {CAP_MARGIN[1]:g} N"

for _m in (
    Metric("impact_peak_N", "N", "impact",
           f"largest force in the {IMPACT_WINDOW:g} s after first contact", compute=_impact),
    Metric("overshoot_N", "N", "over fd", "largest excess over fd",
           compute=lambda r: max(0.0, float(np.max(r.fe - r.fd)))),
    Metric("cap_violation_s", "s", "cap viol.", f"time with {_CAP}",
           compute=lambda r: float(np.count_nonzero(r.over) * r.dt)),
    Metric("cap_violation_after_s", "s", "viol. >0.2 s",
           f"the same from {CAP_GRACE:g} s after first contact on", compute=_cap_after(CAP_GRACE)),
    # the same with other grace windows: in the CSV, not in the Markdown tables (no label)
    *(Metric(f"cap_violation_after_{g:g}_s".replace(".", "p"), "s", "",
             f"time with {_CAP} from {g:g} s after first contact on", compute=_cap_after(g))
      for g in (CAP_GRACE_SHORT, CAP_GRACE_LONG)),
    Metric("settling_s", "s", "settle",
           "the later of first contact and the moment the reference's static force (the "
           "impedance in series with the surface, Kd Ke / (Kd + Ke) times the reference's "
           "penetration) reaches fd (first, before the steady window's end), to the last "
           "exit from the "
           f"+-{SETTLE_BAND * 100:g} % band of the steady force (at least "
           f"+-{SETTLE_BAND * SETTLE_FLOOR:g} N)", compute=_settling(SETTLE_BAND)),
    Metric("settling_2pct_s", "s", "settle 2 %",
           f"the same with +-{SETTLE_BAND_FINE * 100:g} % (at least "
           f"+-{SETTLE_BAND_FINE * SETTLE_FLOOR:g} N)", compute=_settling(SETTLE_BAND_FINE)),
    Metric("settling_start_s", "s", "",
           "from first contact to the moment the settling times count from (the "
           "reference's static force reaching fd; 0 when it reaches fd before the contact "
           "or never)", "none",
           compute=lambda r: (None if r.first is None
                              else float(r.settle_from - r.first) * r.dt)),
    Metric("steady_force_N", "N", "steady f", "mean force in the steady window", "fd",
           compute=lambda r: r.steady_force),
    Metric("chatter_N", "N", "chatter",
           f"RMS of the force about its {CHATTER_WINDOW * 1e3:g} ms mean there",
           compute=_chatter),
    Metric("beyond_xd_mm", "mm", "beyond xd",
           "largest overshoot of the position reference while in contact",
           compute=_beyond_xd),
    Metric("drift_mm", "mm", "drift", "largest tangential error (RCID)",
           compute=lambda r: None if r.drift is None else 1e3 * float(r.drift[r.steady].max())),
    Metric("free_error_mm", "mm", "free err",
           "tracking error in the free-space window after contact",
           compute=lambda r: (None if r.free is None
                              else 1e3 * float(np.abs(r.x - r.xd)[r.free].max()))),
    Metric("cap_violations", "", "", f"episodes with {_CAP}",
           compute=lambda r: int(np.count_nonzero(r.over[1:] & ~r.over[:-1])
                                 + int(r.over[0]))),
    Metric("steady_force_error_N", "N", "", "mean force minus fd in the steady window", "zero",
           compute=lambda r: float(np.mean(r.fe[r.steady] - r.fd[r.steady]))),
    Metric("force_max_N", "N", "", "largest force", kinds=("contact", "generic"),
           compute=lambda r: float(r.fe.max())),
    Metric("force_min_N", "N", "", "smallest force", "higher",
           compute=lambda r: float(r.fe.min())),
):
    register(_m)
del _m

#: The comparison's metrics, in the order of its CSV; those with a label are the Markdown
#: tables' columns, in this order.
CONTACT_METRICS = metrics("contact")


def contact_metrics(
    t: np.ndarray,
    fe: np.ndarray,
    fd: np.ndarray,
    x: np.ndarray,
    xd: np.ndarray,
    steady: list[float],
    free: list[float] | None = None,
    drift: np.ndarray | None = None,
    static: np.ndarray | None = None,
) -> dict:
    """Every registered contact metric of one run (:data:`CONTACT_METRICS`; their
    definitions: :func:`~forceimpedance.studies.metric_registry.markdown`,
    docs/metrics.md). Undefined metrics are None.

    Parameters
    ----------
    t : np.ndarray
        Sample instants [s], evenly spaced.
    fe : np.ndarray
        Contact force [N].
    fd : np.ndarray
        Force limit (or desired force) [N].
    x, xd : np.ndarray
        Position along the force axis and its reference [m].
    steady : list of 2 float
        Steady window ``[t0, t1]`` [s].
    free : list of 2 float, optional
        Free-space window ``[t0, t1]`` [s] (default: none, ``free_error_mm`` is None).
    drift : np.ndarray, optional
        Tangential tracking error [m] (RCID; default: none).
    static : np.ndarray, optional
        The reference's static force at every sample [N] (:func:`static_force`; default:
        unknown, the settling times count from the first contact).

    Returns
    -------
    dict
        Metric name to value, in the registry's order.

    Raises
    ------
    ParameterError
        If a window is not ``[t0, t1]`` or holds no sample.
    """
    run = ContactRun.of(t, fe, fd, x, xd, steady, free, drift, static)
    return clean({m.name: m.compute(run) for m in metrics("contact")})
