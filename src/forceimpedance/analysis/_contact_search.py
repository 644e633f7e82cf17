"""The search of :func:`~forceimpedance.analysis.design.design_contact` over candidate
contact dynamics on a stiffness grid: each candidate's worst sampled-loop bound, the best
candidate, and the bands of stiffness in which no candidate has a stable KF."""

from __future__ import annotations

import math

from forceimpedance.analysis.loop_model import sampled_kf_max, sampled_stable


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


def worst_bound(free, contact, grid, loop, floor):
    """min over the grid of the sampled bound; 0 when it cannot beat ``floor`` (a candidate
    unstable at KF = floor somewhere is rejected with one eigenvalue problem per stiffness,
    the stiffest first: there the bound is usually lowest)."""
    if floor > 0.0:
        gain = floor * (1.0 + 1e-9)
        for ke in grid[::-1]:
            if not sampled_stable(free, contact, gain, float(ke), loop):
                return 0.0
    worst = math.inf
    for ke in grid[::-1]:
        worst = min(worst, sampled_kf_max(free, contact, float(ke), loop))
        if worst <= floor:
            return 0.0
    return worst


def any_stable(free, candidates, ke, loop) -> bool:
    """Whether some candidate has a stable KF at the stiffness ``ke`` [N/m]."""
    return any(sampled_kf_max(free, c, float(ke), loop) > 0.0 for c in candidates)


def infeasible_bands(free, candidates, grid, loop) -> tuple:
    """Runs of grid points where no candidate has a stable KF, their edges bisected (in
    log Ke, to 2 %) toward the neighbouring feasible points."""
    bad = [not any_stable(free, candidates, k, loop) for k in grid]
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
