"""Cost of the discrete-time stability analysis (a benchmark, not a test).

Run: ``python benchmarks/bench_analysis.py [--repeats N] [--no-report] [--report-dir D]``;
prints one JSON object, times in seconds:

* ``kf_max_discrete``: the paper's case, ``kf_max_discrete(paper_impedance(1),
  paper_impedance(1), 2e6)`` (500 Hz controller, 1 kHz ideal inner loop);
* ``design_kf``: what ``fic design --ke-min 1e4 --ke-max 1e7`` computes (the CLI defaults:
  paper gains, 13 points, gain margin 2, ideal inner loop, no delay, Gaa model);
* ``write_report``: one ``fic stability-report`` into a temporary folder (once: it is long).

"cold" medians clear the analysis caches before every repeat (what a fresh process pays),
"warm" ones do not. Also runs on the pre-change layout (``forceimpedance.gains``,
``forceimpedance.stability_report``, no caches), so the same script measures a baseline
checkout through ``PYTHONPATH=<baseline>/src``.
"""

from __future__ import annotations

import argparse
import json
import os
import platform
import statistics
import sys
import tempfile
import time
from pathlib import Path

import forceimpedance
from forceimpedance.analysis import design, discrete

try:
    from forceimpedance.controllers.gains import paper_impedance
    from forceimpedance.plants.onedof.inner_loop import InnerLoop
except ImportError:  # the pre-change layout
    from forceimpedance.gains import paper_impedance
    from forceimpedance.plant.inner_loop import InnerLoop

try:
    from forceimpedance.reports.stability_report import write_report
except ImportError:  # the pre-change layout
    from forceimpedance.stability_report import write_report


def clear_caches() -> None:
    for mod in ("forceimpedance.analysis.discrete", "forceimpedance.analysis.rcid_axis"):
        clear = getattr(sys.modules.get(mod), "clear_caches", None)
        if clear is not None:
            clear()


def timed(fn, repeats: int, cold: bool) -> dict:
    fn()  # compile the kernels, import lazily imported modules
    times = []
    for _ in range(repeats):
        if cold:
            clear_caches()
        t0 = time.perf_counter()
        fn()
        times.append(time.perf_counter() - t0)
    return {"median": statistics.median(times), "min": min(times), "repeats": repeats}


def main(argv=None) -> dict:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--repeats", type=int, default=7)
    ap.add_argument("--no-report", action="store_true", help="skip the (long) write_report")
    ap.add_argument("--report-dir", default=None, help="keep the report there (default: temp)")
    args = ap.parse_args(argv)
    imp = paper_impedance(1)
    ideal = InnerLoop("ideal", 400.0, 2.0**-0.5)  # cli._common.inner_loop with the defaults

    def bound():
        return discrete.kf_max_discrete(imp, imp, 2e6)

    def design_cli():
        return design.design_kf(imp, imp, 1e4, 1e7, 2e-3, 1e-3, ideal, False, 2.0, 13, "gaa")

    out = {
        "package": str(Path(forceimpedance.__file__).parent),
        "python": platform.python_version(),
        "cpus": os.cpu_count(),
        "load_average": list(os.getloadavg()),
        "kf_max_discrete_value": bound(),
        "design_KF_value": design_cli().KF,
        "kf_max_discrete_cold": timed(bound, args.repeats, cold=True),
        "kf_max_discrete_warm": timed(bound, args.repeats, cold=False),
        "design_kf_cold": timed(design_cli, args.repeats, cold=True),
        "design_kf_warm": timed(design_cli, args.repeats, cold=False),
    }
    if not args.no_report:
        clear_caches()
        with tempfile.TemporaryDirectory() as tmp:
            t0 = time.perf_counter()
            write_report(Path(args.report_dir or tmp))
            out["write_report"] = time.perf_counter() - t0
    out["load_average_after"] = list(os.getloadavg())
    return out


if __name__ == "__main__":
    print(json.dumps(main(), indent=2))
