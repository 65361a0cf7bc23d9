"""Checkpoints: the work a run has done, kept so that an interrupted run resumes where it stopped.

Every checkpoint carries a schema and the fingerprint of the run it belongs to (the config sections,
seed and inputs its results depend on); another run's checkpoint is refused with one line, never used.
Each save keeps the one before it (`NAME.prev`): a checkpoint damaged on disk (truncated, corrupt) is set
aside, renamed and never deleted, with a warning, and the run resumes from the previous one, or starts
over. The trial experiments keep their records in one JSON form, `TrialCheckpoint`: {schema, stage,
fingerprint, records: {trial key: record}}.
"""
from __future__ import annotations

import json
import os
import time
from collections.abc import Callable
from pathlib import Path
from typing import TypeVar

from pps_drake.errors import PpsError
from pps_drake.experiments.records import TrialRecord
from pps_drake.fileio import json_text, write_atomic
from pps_drake.logs import log

T = TypeVar("T")


class CheckpointDamaged(Exception):
    """A checkpoint file that cannot be read back (not another run's: damaged)."""


def previous(path: Path) -> Path:
    return path.with_name(path.name + ".prev")


def set_aside(path: Path, reason: str) -> Path:
    """Rename a damaged checkpoint out of the way, with a warning; its bytes stay for inspection."""
    target = path.with_name(f"{path.name}.damaged-{time.strftime('%Y%m%d-%H%M%S')}")
    os.replace(path, target)
    log.warning(f"checkpoint {path} is damaged ({reason}); set aside as {target.name}")
    return target


def load_checkpoint_file(path: Path, read: Callable[[Path], T]) -> T | None:
    """`read` the checkpoint at `path`, or else its previous one; a damaged file is set aside. None if
    neither is there (start over). Another run's checkpoint raises PpsError from `read`."""
    damaged = False
    for candidate in (path, previous(path)):
        if not candidate.exists():
            continue
        try:
            found = read(candidate)
        except CheckpointDamaged as e:
            set_aside(candidate, str(e))
            damaged = True
            continue
        if damaged:
            log.warning(f"resuming from the previous checkpoint, {candidate.name}")
        return found
    if damaged:
        log.warning(f"no usable checkpoint is left at {path}: this stage starts over")
    return None


def save_checkpoint_file(path: Path, data: bytes | str) -> None:
    """Write the checkpoint atomically, keeping the one before it as NAME.prev."""
    if path.exists():
        os.replace(path, previous(path))
    write_atomic(path, data)


def remove_checkpoint_file(path: Path) -> None:
    for candidate in (path, previous(path)):
        candidate.unlink(missing_ok=True)

TRIAL_SCHEMA = "pps_drake.trial-checkpoint/3"


def check_owner(path: Path, schema: str, fingerprint: str, expected_schema: str, expected_fingerprint: str,
                inputs: str = "config or seed") -> None:
    """Refuse a checkpoint of another schema or another run, in one line that says what to do."""
    if schema != expected_schema or fingerprint != expected_fingerprint:
        raise PpsError(f"checkpoint {path} belongs to another run (different {inputs}); delete it to start over")


class TrialCheckpoint:
    """One stage's trial records by key, saved atomically after every trial."""

    def __init__(self, path: str | Path, stage: str, fingerprint: str, inputs: str = "config, seed or graph"):
        self.path, self.stage, self.fingerprint, self.inputs = Path(path), stage, fingerprint, inputs
        self.records: dict[str, dict] = load_checkpoint_file(self.path, self._read) or {}

    def _read(self, path: Path) -> dict[str, dict]:
        try:
            saved = json.loads(path.read_text())
        except (OSError, ValueError) as e:
            raise CheckpointDamaged(f"unreadable: {type(e).__name__}") from None
        if not isinstance(saved, dict) or not isinstance(saved.get("records"), dict):
            raise CheckpointDamaged("not a checkpoint's JSON")
        check_owner(path, f"{saved.get('schema')}:{saved.get('stage')}", saved.get("fingerprint"),
                    f"{TRIAL_SCHEMA}:{self.stage}", self.fingerprint, self.inputs)
        try:
            for record in saved["records"].values():
                TrialRecord.from_dict(record)  # every stored record is whole
        except (PpsError, AttributeError) as e:
            raise CheckpointDamaged(f"a record is damaged: {e}") from None
        return saved["records"]

    def save(self) -> None:
        save_checkpoint_file(self.path, json_text({"schema": TRIAL_SCHEMA, "stage": self.stage,
                                                   "fingerprint": self.fingerprint, "records": self.records}))
