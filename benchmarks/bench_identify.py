"""Wall time of `pps-drake identify` over the built-in grid on this machine: target, at least 30 set-ups in
at most 30 minutes on 2 cores.

    python benchmarks/bench_identify.py [--workers 2] [--out DIR]

Runs the installed command from an empty folder (so that no set-up is reused) and prints the wall time,
the number of set-ups, the mean per set-up, and the closest set-up with its distance.
"""
import argparse
import json
import subprocess
import sys
import tempfile
import time
from pathlib import Path


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--workers", default="2")
    parser.add_argument("--out", default=None, help="output folder (default: a fresh temporary one)")
    args = parser.parse_args()
    out = Path(args.out or tempfile.mkdtemp(prefix="pps-identify-"))
    script = Path(sys.executable).with_name("pps-drake")  # the installed one
    start = time.perf_counter()
    result = subprocess.run([str(script), "identify", "--out", str(out), "--workers", args.workers, "--json"],
                            check=True, capture_output=True, text=True)
    wall = time.perf_counter() - start
    study = json.loads(result.stdout)
    closest = min(study["setups"], key=lambda s: s["distance"])
    print(json.dumps({"setups": len(study["setups"]), "workers": int(args.workers), "wall_s": round(wall, 1),
                      "wall_min": round(wall / 60, 2), "per_setup_s": round(wall / len(study["setups"]), 1),
                      "closest": closest["name"], "closest_distance": round(closest["distance"], 3),
                      "out": str(out)}, indent=2))


if __name__ == "__main__":
    main()
