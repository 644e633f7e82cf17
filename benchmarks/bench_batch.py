"""Batched 1-dof simulator throughput against the batch size (a benchmark, not a test).

Run: ``python benchmarks/bench_batch.py [threads]``.
"""

import json
import sys

from forceimpedance.studies import bench

if __name__ == "__main__":
    threads = int(sys.argv[1]) if len(sys.argv) > 1 else 1
    print(json.dumps(bench.batch_1dof(threads=threads), indent=2))
