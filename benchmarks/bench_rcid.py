"""RCID real-time factor of case 1 (a benchmark, not a test); same figures as ``fic bench``.

Run: ``python benchmarks/bench_rcid.py``.
"""

import json

from forceimpedance.studies import bench

if __name__ == "__main__":
    print(json.dumps(bench.rcid_realtime("case1", repeats=5), indent=2))
