"""README's first command on a fresh clone, install included: the quick profile's target is 3 minutes.

    python benchmarks/bench_first_command.py [--keep]

Clones this repository's committed HEAD into a temporary folder, runs the first command of README.md
there exactly as written (it makes a virtual environment, installs the package and runs `reproduce
--profile quick`), and prints the wall time of the install and of the whole command. pip's cache is this
machine's: on a machine that has never downloaded drake, add the download time.
"""
import argparse
import json
import re
import shutil
import subprocess
import tempfile
import time
from pathlib import Path

REPO = Path(__file__).resolve().parents[1]


def first_command(readme: str) -> str:
    """The first indented command of README.md (the one that installs and runs the main job)."""
    match = re.search(r"^ {4}(python3 -m venv .+)$", readme, flags=re.MULTILINE)
    if match is None:
        raise SystemExit("README.md has no indented 'python3 -m venv ...' command")
    return match.group(1)


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--keep", action="store_true", help="keep the clone (its runs/quick) afterwards")
    args = parser.parse_args()
    command = first_command((REPO / "README.md").read_text())
    install, _, run = command.rpartition(" && ")
    scratch = Path(tempfile.mkdtemp(prefix="pps-first-command-"))
    clone = scratch / "pps_drake"
    try:
        subprocess.run(["git", "clone", "--quiet", str(REPO), str(clone)], check=True)
        start = time.perf_counter()
        subprocess.run(["bash", "-c", install], cwd=clone, check=True, stdout=subprocess.DEVNULL)
        installed = time.perf_counter()
        subprocess.run(["bash", "-c", run], cwd=clone, check=True, stdout=subprocess.DEVNULL)
        done = time.perf_counter()
    finally:
        if not args.keep:
            shutil.rmtree(scratch, ignore_errors=True)
    print(json.dumps({"command": command, "install_s": round(installed - start, 1),
                      "run_s": round(done - installed, 1), "total_s": round(done - start, 1),
                      "target_s": 180, "clone": str(clone) if args.keep else None}, indent=2))


if __name__ == "__main__":
    main()
