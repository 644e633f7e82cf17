"""Controller step cost from a Python loop (a benchmark, not a test).

Run: ``python benchmarks/bench_controller.py`` (the same figures as ``fic bench``).
"""

import json

from forceimpedance.studies import bench

if __name__ == "__main__":
    print(json.dumps(bench.run(), indent=2))
