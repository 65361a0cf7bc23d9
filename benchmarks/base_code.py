"""An older commit's code for a benchmark to measure against: `git archive` into a folder, to put first on
PYTHONPATH (the installed package is this checkout's)."""
import subprocess
from pathlib import Path

REPO = Path(__file__).resolve().parents[1]


def extract(commit: str, folder: Path) -> Path:
    """The tree of `commit` in `folder` (made here); returns the folder."""
    folder.mkdir(parents=True)
    archive = subprocess.run(["git", "-C", str(REPO), "archive", commit], check=True, capture_output=True).stdout
    subprocess.run(["tar", "-x", "-C", str(folder)], input=archive, check=True)
    return folder
