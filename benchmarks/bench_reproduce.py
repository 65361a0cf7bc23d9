"""Wall time and memory of `pps-drake reproduce` from an empty folder, on a 2-core machine: targets, the
paper profile under 10 minutes with 2 workers, the quick profile under 3 minutes with its install.

    python benchmarks/bench_reproduce.py [--profile quick] [--workers 2] [--out DIR]

Runs the pipeline in a subprocess (so that its peak memory is its own) and prints each stage's wall time,
the total, and the peak resident memory.
"""
import argparse
import json
import resource
import subprocess
import sys
import tempfile
import time
from pathlib import Path


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--profile", default="quick", choices=["quick", "paper"])
    parser.add_argument("--out", default=None, help="output folder (default: a fresh temporary one)")
    parser.add_argument("--workers", default="0", help="processes for the trials (default 0: one per core)")
    args = parser.parse_args()
    out = Path(args.out or tempfile.mkdtemp(prefix="pps-reproduce-"))
    start = time.perf_counter()
    script = Path(sys.executable).with_name("pps-drake")  # the installed one, not the checkout's source
    subprocess.run([str(script), "reproduce", "--profile", args.profile,
                    "--workers", args.workers, "--out", str(out)],
                   check=True, stdout=subprocess.DEVNULL)
    total = time.perf_counter() - start
    peak_mb = resource.getrusage(resource.RUSAGE_CHILDREN).ru_maxrss / 1024
    stages = json.loads((out / "stages.json").read_text())["stages"]
    print(f"reproduce --profile {args.profile} into {out}")
    for stage, t in stages.items():
        print(f"  {stage:9s} {t['wall_time_s']:7.1f} s{'  (skipped)' if t['skipped'] else ''}")
    print(f"  total     {total:7.1f} s ({total / 60:.1f} min)")
    print(f"  peak memory {peak_mb:.0f} MB")


if __name__ == "__main__":
    main()
