"""Check that a change kept the quick profile's results.json byte-identical (a pure engineering change).

Runs `pps-drake reproduce --profile quick` with this checkout's installed package, and with the package
as it was at REF (cloned and installed into its own virtual environment), side by side, then compares
the two results.json files byte for byte. With --before FILE, compares with a results.json made earlier.

    python tools/same_results.py --ref 0fb9f21           # about 10 minutes on two cores
    python tools/same_results.py --before runs/old/results.json
"""
import argparse
import filecmp
import json
import shutil
import subprocess
import sys
import tempfile
from pathlib import Path

REPO = Path(__file__).resolve().parents[1]


def reproduce(python: Path, out: Path) -> subprocess.Popen:
    command = [str(python.with_name("pps-drake")), "reproduce", "--profile", "quick", "--workers", "1",
               "--out", str(out)]
    return subprocess.Popen(command, stdout=subprocess.DEVNULL)


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    choice = parser.add_mutually_exclusive_group(required=True)
    choice.add_argument("--ref", help="the git commit to compare with")
    choice.add_argument("--before", help="a results.json made earlier by the quick profile")
    parser.add_argument("--keep", help="a folder to keep both runs in (default: a temporary one)")
    args = parser.parse_args()
    work = Path(args.keep or tempfile.mkdtemp(prefix="same-results-"))
    work.mkdir(parents=True, exist_ok=True)
    runs = {"after": reproduce(Path(sys.executable), work / "after")}
    if args.ref:
        old = work / "old-checkout"
        if not old.exists():
            subprocess.run(["git", "clone", "-q", str(REPO), str(old)], check=True)
            subprocess.run(["git", "-C", str(old), "checkout", "-q", args.ref], check=True)
            subprocess.run([sys.executable, "-m", "venv", str(old / ".venv")], check=True)
            subprocess.run([str(old / ".venv" / "bin" / "pip"), "install", "-q", str(old)], check=True)
        runs["before"] = reproduce(old / ".venv" / "bin" / "python", work / "before")
    for name, process in runs.items():
        if process.wait() != 0:
            print(f"the {name} run failed (exit {process.returncode})", file=sys.stderr)
            return 1
    before = Path(args.before) if args.before else work / "before" / "results.json"
    after = work / "after" / "results.json"
    same = filecmp.cmp(before, after, shallow=False)
    print(json.dumps({"before": str(before), "after": str(after), "byte_identical": same}))
    if not args.keep:
        shutil.rmtree(work, ignore_errors=True)
    return 0 if same else 1


if __name__ == "__main__":
    sys.exit(main())
