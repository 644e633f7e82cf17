"""Compile the RCID loop into numba's cache in a process of its own.

``conftest.py`` starts this script when a test session starts (with numba installed), so
that the loop's compilation, the longest of the kernels' (tens of seconds), runs on a second
core while the session runs the tests that do not need it; the session's first RCID run
waits for this process, then loads the loop from the cache. A machine with a warm cache
loads it here in a second. Nothing is asserted here: the tests that use the loop check it.
"""

import warnings


def main() -> None:
    from forceimpedance.kernels.jit import HAVE_NUMBA

    if not HAVE_NUMBA:
        return
    from forceimpedance.sim.rcid import simulate_rcid
    from forceimpedance.studies import scenario

    run = scenario.load("case2").with_overrides(["duration=0.1", "metrics.kind=generic"]).build()
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        simulate_rcid(run)


if __name__ == "__main__":
    main()
