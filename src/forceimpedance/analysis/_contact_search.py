"""The search of :func:`~forceimpedance.analysis.design.design_contact` over candidate
contact dynamics on a stiffness grid: each candidate's worst sampled-loop bound, the best
candidate, and the bands of stiffness in which no candidate has a stable KF.

Each question is asked of the whole grid (or of every candidate) at once: the gain
searches run side by side (:func:`~forceimpedance.analysis.discrete.largest_stable_gains`,
one batched eigenvalue call per step), with the answers of the searches one at a time, bit
for bit."""

from __future__ import annotations

import math

import numpy as np

from forceimpedance.analysis.discrete import largest_stable_gains
from forceimpedance.analysis.loop_model import (
    _problems,
    sampled_kf_max_grid,
    sampled_stable_grid,
)


def best_candidate(free, candidates, grid, loop):
    """The candidate contact dynamics with the largest worst sampled bound over the grid
    [N/m], and that bound [1/s]; ``(None, 0.0)`` when none has a stable KF over the whole
    grid (ties: the first candidate)."""
    best, best_bound = None, 0.0
    for cand in candidates:
        worst = worst_bound(free, cand, grid, loop, best_bound)
        if worst > best_bound:
            best, best_bound = cand, worst
    return best, best_bound


def _stiffest_first(grid):
    """The grid [N/m] from its stiffest point in chunks of 1, 2, 4, ... points: a search
    that can stop early (there the bound is usually lowest) builds and tests few loops."""
    rev = np.asarray(grid, dtype=float)[::-1]
    i, size = 0, 1
    while i < rev.size:
        yield rev[i : i + size]
        i += size
        size *= 2


def worst_bound(free, contact, grid, loop, floor):
    """min over the grid of the sampled bound; 0 when it cannot beat ``floor`` (a candidate
    unstable at KF = floor somewhere is rejected before any bound is searched). The grid is
    taken stiffest first (:func:`_stiffest_first`), each chunk's loops side by side; the
    answer is the one of a search point by point."""
    if floor > 0.0:
        gain = floor * (1.0 + 1e-9)
        for chunk in _stiffest_first(grid):
            if not np.all(sampled_stable_grid(free, contact, gain, chunk, loop)):
                return 0.0
    # the stiffest point alone first (a candidate whose bound is lowest there, often 0,
    # stops at once), then the rest of the grid side by side
    rev = np.asarray(grid, dtype=float)[::-1]
    worst = math.inf
    for chunk in (rev[:1], rev[1:]):
        if chunk.size:
            worst = min(worst, float(np.min(sampled_kf_max_grid(free, contact, chunk, loop))))
        if worst <= floor:
            return 0.0
    return worst


def _any_stable(free, candidates, kes, loop) -> np.ndarray:
    """Whether some candidate has a stable KF, at each stiffness of ``kes`` [N/m]: the
    searches of every (stiffness, candidate) pair side by side, each stopped at its first
    stable gain (``sampled_kf_max > 0`` without the search to the bound)."""
    problems, rtol = [], 1e-6
    for ke in kes:
        for c in candidates:
            found, rtol = _problems(free, c, [float(ke)], loop, 0)
            problems += found
    ok = largest_stable_gains(problems, rtol, stop_at_stable=True) > 0.0
    return ok.reshape(len(kes), len(candidates)).any(axis=1)


def any_stable(free, candidates, ke, loop) -> bool:
    """Whether some candidate has a stable KF at the stiffness ``ke`` [N/m]."""
    return bool(_any_stable(free, candidates, [ke], loop)[0])


def infeasible_bands(free, candidates, grid, loop) -> tuple:
    """Runs of grid points where no candidate has a stable KF, their edges bisected (in
    log Ke, to 2 %) toward the neighbouring feasible points."""
    bad = ~_any_stable(free, candidates, grid, loop)
    bands = []
    i = 0
    while i < len(grid):
        if not bad[i]:
            i += 1
            continue
        j = i
        while j + 1 < len(grid) and bad[j + 1]:
            j += 1
        lo, hi = float(grid[i]), float(grid[j])
        if i > 0:  # the lower edge lies in (grid[i-1], grid[i]]
            a, b = float(grid[i - 1]), lo
            while b / a > 1.02:
                mid = math.sqrt(a * b)
                a, b = (a, mid) if not any_stable(free, candidates, mid, loop) else (mid, b)
            lo = b
        if j + 1 < len(grid):  # the upper edge lies in [grid[j], grid[j+1])
            a, b = hi, float(grid[j + 1])
            while b / a > 1.02:
                mid = math.sqrt(a * b)
                a, b = (mid, b) if not any_stable(free, candidates, mid, loop) else (a, mid)
            hi = a
        bands.append((lo, hi))
        i = j + 1
    return tuple(bands)
