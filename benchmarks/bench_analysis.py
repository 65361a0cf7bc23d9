"""Wall time of the whole ground-truth study of a graph (target: under 2 minutes for N = 3000).

    python benchmarks/bench_analysis.py runs/graph.npz
"""
import json
import sys
import tempfile
import time

from pps_drake.analysis.study import analyze


def main(path):
    with tempfile.TemporaryDirectory() as out:
        start = time.perf_counter()
        results = analyze(path, out)
        wall = time.perf_counter() - start
    print(json.dumps({"nodes": results["jacobian"]["nodes"], "study_wall_s": round(wall, 1)}))


if __name__ == "__main__":
    main(sys.argv[1])
