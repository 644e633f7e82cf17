"""Is the recorded contact stable? A detector of sustained force oscillations and growth.

Computed after a run from the recorded contact force alone (never inside the loop). The
force is cut into blocks of ``BLOCK_S``; in each block its oscillation amplitude is the RMS
about the block's own straight line (a least-squares fit, so a ramp of the force or of
``fd`` is not an oscillation). A block *oscillates* when that amplitude exceeds
``REL_THRESHOLD`` of the block's force scale (the force limit ``fd`` there when finite, else
the mean force) plus ``ABS_THRESHOLD_N``. A stretch of consecutive oscillating blocks lasting
at least ``SUSTAIN_S`` is then classified by how its amplitude evolves (median of its second
half over the median of its first half, ``g``):

- ``g < DECAY_RATIO``, or the amplitude fell from block to block at least
  ``TREND_SHARE`` of the time (however slowly): a decaying transient (an impact ringing
  down, a step of ``fd``, a lightly damped stable loop near its bound): ok;
- the stretch reaches the end of the record, its amplitude rose from block to block at
  least ``TREND_SHARE`` of the time and ended ``GROWTH_RATIO`` times where it started:
  ``"diverging"`` (an exponential growth still on when the run ended);
- a stretch whose amplitude falls below ``SPLIT_RATIO`` of its peak so far and then rises
  again is cut there (two excitations, each judged on its own: an impact, then a
  re-contact after a gap);
- otherwise a sustained oscillation: ``"chatter"`` when the contact is lost (force below
  ``CONTACT_N``) in at least half of its blocks (the tool bounces on the surface), else
  ``"limit_cycle"`` (it oscillates in contact).

An oscillation still below the threshold is ``"diverging"`` too when, over at least the
last ``QUIET_GROWTH_S`` of the record, it swings in every block, above ``QUIET_FLOOR_N``,
and its amplitude rises block after block (``TREND_SHARE``) by ``GROWTH_RATIO`` or more (a
loop just past its bound, growing slowly: caught before it is large).

Why these numbers. ``REL_THRESHOLD`` and ``ABS_THRESHOLD_N`` are the force cap's own
tolerance (5 % of fd plus 1 N, ten times the force sensor's 0.1 N noise). Measured: the
paper's cases in steady contact oscillate by 0.1-0.5 N a block (RCID, noise and quantisation
on); their transients (first contact, the hump, the steps of fd) reach 3.7 N (case 1) and
8.4 N (case 2) in a 0.25 s block, 5.0 N and 13.1 N in a 0.5 s one, for a block or two; the
1-dof suite's impacts up to 141 N for a block or two (they settle, and a settling bows
rather than swings); the unstable runs named in issue 14 oscillate by 45-700 N for seconds.
``BLOCK_S`` holds three periods of the RCID bouncing at 13 Hz (KF 5x its axis bound) and
over ten of the fast sampled-loop oscillations (50-250 Hz). ``SUSTAIN_S``
and ``DECAY_RATIO``: the least damped stable contact of the design table (``docs/
stability.md``: damping 0.01 at 227 rad/s, KF at the designed gain) halves its amplitude every
0.3 s, so over one second its second-half median is under a third of the first's; a
loop at 0.95 of its bound (``tests/test_rcid_stability.py``: x0.7 per second) decays
block after block; a limit cycle keeps its amplitude (g near 1), its block amplitudes
rising and falling about it. The rule runs at two scales, ``SCALES``:
0.25 s blocks over 1 s, and 0.5 s blocks over 1.5 s for a slow bouncing (4-8 Hz: the 1-dof
demo with KF at 2.3-20 times its bound), which counts only where every 0.25 s block
of it is above the threshold too and never below ``SLOW_KEEP`` of the 0.25 s peak before
it (two impacts of a light tool that each ring down, close together, are not one
oscillation: ``tests/test_properties.py``'s transients); the worse finding counts. Known
limit: a light tool (20 kg) bouncing on a very stiff surface (7.5e7 N/m) at a small fd
(2 N), decaying by only x0.6 over a second, is flagged chatter (found by the ``thorough``
hypothesis profile of ``tests/test_impact.py``; not in the default run). Oscillations slower than
about 4 Hz (under two periods in a 0.5 s block) and runs shorter than ``SUSTAIN_S`` are not
judged (status ok).
"""

from __future__ import annotations

import math
import warnings
from dataclasses import dataclass

import numpy as np

from forceimpedance.errors import UnstableContactWarning

STATUSES = ("ok", "chatter", "limit_cycle", "diverging")
BLOCK_S = 0.25  # s, block over which the oscillation amplitude is measured
SUSTAIN_S = 1.0  # s, shortest oscillating stretch that is judged
# (blocks of BLOCK_S, sustain [s]): the fast scale, and a slow one for bouncing at 4-8 Hz
SCALES = ((1, SUSTAIN_S), (2, 1.5 * SUSTAIN_S))
SLOW_KEEP = 0.35  # at the slow scale, the fine amplitude never below this share of its peak
REL_THRESHOLD = 0.05  # of fd (or of the mean force), as the cap's tolerance
ABS_THRESHOLD_N = 1.0  # N, ten times the force sensor's noise
DECAY_RATIO = 0.5  # second-half / first-half amplitude below this: decaying transient
GROWTH_RATIO = 1.5  # last / first amplitude of a stretch at the end of the record ...
SPLIT_RATIO = 0.2  # an amplitude below this share of the stretch's peak that rises again
# ends the stretch there (the force rang down, and something excited it anew)
TREND_SHARE = 0.8  # falling (or rising) from block to block this often: a monotone trend
TREND_TOL = 0.01  # a block counts as rising (falling) when 1 % above (below) the one before
QUIET_GROWTH_S = 2.0  # s, shortest growth below the threshold that is judged ...
QUIET_FLOOR_N = 0.1  # N, ... from at least the force sensor's noise
MIN_SWINGS = 4  # swings of the force about its trend in a block: two periods
CONTACT_N = 0.5  # N, a force below this is no contact (as studies.metrics.CONTACT_N)


@dataclass(frozen=True)
class ContactStatus:
    """What the detector found in one run's contact force.

    Parameters
    ----------
    status : str
        One of :data:`STATUSES`: ``"ok"``, ``"chatter"`` (sustained oscillation with
        repeated contact loss), ``"limit_cycle"`` (sustained oscillation in contact),
        ``"diverging"`` (an oscillation still growing at the end of the run).
    onset_s : float or None
        Start of the worst oscillating stretch [s] (None when ok).
    duration_s : float
        Its length [s] (0 when ok).
    amplitude_N : float
        Largest block amplitude in it (RMS about the block's straight line) [N]; when ok,
        the largest block amplitude of the whole run.
    threshold_N : float
        The threshold that amplitude was compared with, in the same block [N].
    growth : float or None
        Median amplitude of the stretch's second half over its first half [-].
    """

    status: str
    onset_s: float | None = None
    duration_s: float = 0.0
    amplitude_N: float = 0.0
    threshold_N: float = 0.0
    growth: float | None = None

    @property
    def ok(self) -> bool:
        """True when no sustained oscillation or growth was found."""
        return self.status == "ok"

    def describe(self) -> str:
        """One line for a warning or a log: the status, when, how large.

        Returns
        -------
        str
        """
        if self.ok:
            return f"contact ok (largest force oscillation {self.amplitude_N:.3g} N RMS)"
        what = {
            "chatter": "the tool bounces on the surface (contact lost and regained)",
            "limit_cycle": "a sustained force oscillation in contact (limit cycle)",
            "diverging": "a force oscillation still growing at the end of the run",
        }[self.status]
        return (
            f"contact {self.status}: {what}, from t={self.onset_s:.3g} s for "
            f"{self.duration_s:.3g} s, up to {self.amplitude_N:.3g} N RMS (threshold "
            f"{self.threshold_N:.3g} N, growth x{self.growth:.2g})"
        )


def _block_residuals(f: np.ndarray, n: int) -> np.ndarray:
    """Each block of ``n`` samples minus its least-squares straight line, (blocks, n)."""
    k = f.size // n
    y = f[: k * n].reshape(k, n)
    x = np.arange(n) - 0.5 * (n - 1)
    slope = (y @ x) / float(x @ x)
    return y - y.mean(axis=1, keepdims=True) - slope[:, None] * x[None, :]


def _swings(res: np.ndarray, h: np.ndarray) -> np.ndarray:
    """Per block, the number of swings of the residual from beyond +h to beyond -h or back
    (a hysteresis of h per block, so that noise about zero is not counted)."""
    level = np.where(res > h[:, None], 1, np.where(res < -h[:, None], -1, 0))
    out = np.zeros(res.shape[0], dtype=int)
    for b in range(res.shape[0]):
        row = level[b][level[b] != 0]
        out[b] = int(np.count_nonzero(row[1:] != row[:-1])) if row.size else 0
    return out


def oscillation_amplitudes(
    t: np.ndarray, fe: np.ndarray, block: float = BLOCK_S
) -> tuple[np.ndarray, np.ndarray]:
    """The force's oscillation amplitude block by block (the detector's measure).

    Parameters
    ----------
    t : np.ndarray
        Sample instants [s], evenly spaced (at least two).
    fe : np.ndarray
        Contact force [N].
    block : float
        Block length [s] (default :data:`BLOCK_S`); a trailing partial block is dropped.

    Returns
    -------
    start : np.ndarray
        Start of each block [s].
    amplitude : np.ndarray
        RMS of the force about the block's least-squares straight line [N].
    """
    t = np.asarray(t, dtype=float)
    fe = np.asarray(fe, dtype=float)
    n = max(4, int(round(block / float(t[1] - t[0]))))
    res = _block_residuals(fe, n)
    return t[: res.shape[0] * n : n], np.sqrt(np.mean(res**2, axis=1))


def _classify(amp, lost, i, j, k) -> str | None:
    """The status of the oscillating stretch of blocks i..j-1 (k blocks in all), or None
    for a decaying transient."""
    seg = amp[i:j]
    half = (j - i) // 2
    steps = j - i - 1
    falling = np.count_nonzero(seg[1:] < (1.0 - TREND_TOL) * seg[:-1]) >= TREND_SHARE * steps
    if falling or np.median(seg[-half:]) < DECAY_RATIO * np.median(seg[:half]):
        return None
    rising = np.count_nonzero(seg[1:] > (1.0 + TREND_TOL) * seg[:-1]) >= TREND_SHARE * steps
    if j == k and rising and seg[-1] >= GROWTH_RATIO * seg[0]:
        return "diverging"
    if np.count_nonzero(lost[i:j]) >= 0.5 * (j - i):
        return "chatter"
    return "limit_cycle"


def contact_status(t: np.ndarray, fe: np.ndarray, fd: np.ndarray | None = None) -> ContactStatus:
    """Classify a run's contact force (see the module docstring for the rule).

    Parameters
    ----------
    t : np.ndarray
        Sample instants [s], evenly spaced.
    fe : np.ndarray
        Contact force along the force-controlled axis [N].
    fd : np.ndarray, optional
        Force limit (or desired force) at the same instants [N]; ``inf`` or missing: the
        mean force sets the scale.

    Returns
    -------
    ContactStatus

    Examples
    --------
    >>> import numpy as np
    >>> from forceimpedance.sim.contact_status import contact_status
    >>> t = np.arange(0.0, 3.0, 1e-3)
    >>> contact_status(t, 50.0 + 0.1 * np.sin(2 * np.pi * 40 * t), np.full(t.size, 100.0)).status
    'ok'
    >>> bounce = np.maximum(0.0, 120.0 * np.sin(2 * np.pi * 13 * t))  # 0 to 120 N at 13 Hz
    >>> contact_status(t, bounce, np.full(t.size, 100.0)).status
    'chatter'
    """
    t = np.asarray(t, dtype=float)
    fe = np.asarray(fe, dtype=float)
    if t.size < 2:
        return ContactStatus("ok")
    dt = float(t[1] - t[0])
    n = max(4, int(round(BLOCK_S / dt)))
    fine, fine_amp, above = _judge(t, fe, fd, n, SUSTAIN_S, None)
    found = [fine]
    for factor, sustain in SCALES[1:]:
        # a slow oscillation is sustained only if it never dies down in between: every
        # fine block of it above its threshold and above SLOW_KEEP of the fine peak before
        # it (two impacts of a light tool that each ring down are two transients)
        k = above.size // factor
        keep = (above[: k * factor].reshape(k, factor).all(axis=1), fine_amp, factor)
        found.append(_judge(t, fe, fd, factor * n, sustain, keep)[0])
    bad = [f for f in found if not f.ok]
    if bad:
        return max(bad, key=lambda f: f.amplitude_N)
    return max(found, key=lambda f: f.amplitude_N)


def _judge(t, fe, fd, n, sustain, continuous) -> tuple[ContactStatus, np.ndarray, np.ndarray]:
    """The status with blocks of ``n`` samples, stretches of ``sustain`` [s] or more, and
    the block amplitudes and whether each is above its threshold. ``continuous`` ((per
    block mask, fine amplitudes, fine blocks per block) at the slow scale, or
    None at the fine scale, which alone also looks for a quiet growth) must hold in every
    block of a stretch."""
    dt = float(t[1] - t[0])
    k = fe.size // n
    if k == 0:
        return ContactStatus("ok"), np.zeros(0), np.zeros(0, dtype=bool)
    res = _block_residuals(fe, n)
    amp = np.sqrt(np.mean(res**2, axis=1))
    fb = fe[: k * n].reshape(k, n)
    scale = np.abs(fb.mean(axis=1))
    if fd is not None:
        fdb = np.asarray(fd, dtype=float)[: k * n].reshape(k, n)
        finite = np.isfinite(fdb).all(axis=1)
        scale = np.where(finite, np.median(np.where(np.isfinite(fdb), fdb, 0.0), axis=1), scale)
    thr = REL_THRESHOLD * scale + ABS_THRESHOLD_N
    # an oscillation swings both ways at least MIN_SWINGS times a block (two periods); a
    # smooth transient (an exponential settling, a kink at contact) bows once or twice
    osc = (amp > thr) & (_swings(res, 0.5 * thr) >= MIN_SWINGS)
    if continuous is not None:
        osc &= continuous[0][:k]
    lost = (np.abs(fb) < CONTACT_N).any(axis=1)
    need = max(1, math.ceil(sustain / (n * dt) - 1e-9))
    worst = None
    i = 0
    while i < k:
        if not osc[i]:
            i += 1
            continue
        j = i
        peak = 0.0
        while j < k and osc[j]:
            if amp[j] < SPLIT_RATIO * peak and j + 1 < k and amp[j + 1] > amp[j]:
                j += 1  # died down and rose again: a new excitation, judged apart
                break
            peak = max(peak, amp[j])
            j += 1
        status = _classify(amp, lost, i, j, k) if j - i >= need else None
        if status is not None and continuous is not None:
            _, fine_amp, f = continuous
            seg = fine_amp[i * f : j * f]
            if np.any(seg[1:] < SLOW_KEEP * np.maximum.accumulate(seg)[:-1]):
                status = None
        if status is not None:
            seg = amp[i:j]
            half = (j - i) // 2
            m = i + int(np.argmax(seg))
            growth = float(np.median(seg[-half:]) / np.median(seg[:half]))
            found = ContactStatus(status, float(t[i * n]), float((j - i) * n * dt),
                                  float(amp[m]), float(thr[m]), growth)  # fmt: skip
            if worst is None or found.amplitude_N > worst.amplitude_N:
                worst = found
        i = j
    above = amp > thr
    if worst is not None:
        return worst, amp, above
    grows = _quiet_growth(amp, res, k, n * dt) if continuous is None else None
    if grows is not None:
        i, g = grows
        return ContactStatus("diverging", float(t[i * n]), float((k - i) * n * dt),
                             float(amp[-1]), float(thr[-1]), g), amp, above  # fmt: skip
    m = int(np.argmax(amp))
    ok = ContactStatus("ok", amplitude_N=float(amp[m]), threshold_N=float(thr[m]))
    return ok, amp, above


def _quiet_growth(amp, res, k, block):
    """(first block, growth) of an oscillation still below the threshold that grows to the
    end of the record (see the module docstring), or None."""
    swinging = (_swings(res, 0.5 * amp) >= MIN_SWINGS) & (amp > QUIET_FLOOR_N)
    i = k
    while i > 0 and swinging[i - 1]:
        i -= 1
    need = math.ceil(QUIET_GROWTH_S / block - 1e-9)
    if k - i < need:
        return None
    seg = amp[i:]
    rises = np.count_nonzero(seg[1:] > (1.0 + TREND_TOL) * seg[:-1])
    rising = rises >= TREND_SHARE * (seg.size - 1)
    if rising and seg[-1] >= GROWTH_RATIO * seg[0]:
        return i, float(seg[-1] / seg[0])
    return None


def warn_if_unstable(status: ContactStatus, label: str = "the run", stacklevel: int = 2) -> bool:
    """Warn (:class:`~forceimpedance.errors.UnstableContactWarning`) when ``status`` is not ok.

    Parameters
    ----------
    status : ContactStatus
        A run's status.
    label : str
        The run, for the message.
    stacklevel : int
        As in :func:`warnings.warn`, counted from the caller of this function.

    Returns
    -------
    bool
        True when the status is ok (nothing was warned).
    """
    if status.ok:
        return True
    warnings.warn(f"{label}: {status.describe()}", UnstableContactWarning,
                  stacklevel=stacklevel + 1)  # fmt: skip
    return False
