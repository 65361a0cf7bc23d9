"""Checkpoints: the work a run has done, kept so that an interrupted run resumes where it stopped.

Every checkpoint carries a schema and the fingerprint of the run it belongs to (the config sections,
seed and inputs its results depend on); another run's checkpoint is refused with one line, never used.
A checkpoint damaged on disk (truncated, corrupt) is set aside, renamed and never deleted, with a warning.
Babbling's checkpoint is one file, and each save keeps the one before it (`NAME.prev`), from which a run
resumes when the newest is damaged. The trial experiments keep their records in a journal,
`TrialCheckpoint`: a header line {schema, stage, fingerprint}, then one line {key, record} per trial,
appended as each trial ends, so that saving a trial costs its own line and not the whole stage again.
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
from pps_drake.fileio import json_line, write_atomic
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

TRIAL_SCHEMA = "pps_drake.trial-checkpoint/4"
LEGACY_TRIAL_SCHEMA = "pps_drake.trial-checkpoint/3"  # one JSON object, rewritten whole after every trial


def check_owner(path: Path, schema: str, fingerprint: str, expected_schema: str, expected_fingerprint: str,
                inputs: str = "config or seed") -> None:
    """Refuse a checkpoint of another schema or another run, in one line that says what to do."""
    if schema != expected_schema or fingerprint != expected_fingerprint:
        raise PpsError(f"checkpoint {path} belongs to another run (different {inputs}); delete it to start over")


def read_trial_records(path: str | Path) -> dict[str, dict]:
    """Every trial record of a checkpoint journal by key, the last line of a key winning; damaged lines
    are skipped. For tools that read a run's trials; the experiments use `TrialCheckpoint`."""
    records: dict[str, dict] = {}
    for line in Path(path).read_text().splitlines()[1:]:
        try:
            entry = json.loads(line)
            records[entry["key"]] = entry["record"]
        except (ValueError, KeyError, TypeError):
            continue
    return records


class TrialCheckpoint:
    """One stage's trial records by key, in a journal at `path` that grows by one line per trial.

    A line that cannot be read back (a crash in mid-write, a damaged disk) costs only its own trial: the
    file is set aside whole, with a warning, and the good lines are written back. A damaged header sets the
    file aside and the stage starts over. Another run's journal is refused in one line. A legacy checkpoint
    (`NAME` with the suffix `.json`, schema 3) of the same run is read once into the journal."""

    def __init__(self, path: str | Path, stage: str, fingerprint: str, inputs: str = "config, seed or graph"):
        self.path, self.stage, self.fingerprint, self.inputs = Path(path), stage, fingerprint, inputs
        self.records: dict[str, dict] = {}
        self.header = {"schema": TRIAL_SCHEMA, "stage": stage, "fingerprint": fingerprint}
        if self.path.exists():
            self._read()
        else:
            legacy = self.path.with_suffix(".json")
            if legacy != self.path and legacy.exists():
                self.records = load_checkpoint_file(legacy, self._read_legacy) or {}
            self._rewrite()

    def add(self, key: str, record: dict) -> None:
        """Keep one trial's record, on disk before this returns."""
        self.records[key] = record
        with open(self.path, "a", encoding="utf-8") as f:
            f.write(json_line({"key": key, "record": record}))
            f.flush()
            os.fsync(f.fileno())

    def _rewrite(self) -> None:
        write_atomic(self.path, json_line(self.header) + "".join(json_line({"key": k, "record": r})
                                                             for k, r in self.records.items()))

    def _read(self) -> None:
        try:
            lines = self.path.read_bytes().decode("utf-8", errors="replace").split("\n")
            header = json.loads(lines[0])
            schema, stage, fingerprint = header["schema"], header["stage"], header["fingerprint"]
        except (OSError, ValueError, KeyError, TypeError) as e:
            set_aside(self.path, f"unreadable header: {type(e).__name__}")
            log.warning(f"no usable checkpoint is left at {self.path}: this stage starts over")
            self._rewrite()
            return
        check_owner(self.path, f"{schema}:{stage}", fingerprint, f"{TRIAL_SCHEMA}:{self.stage}", self.fingerprint,
                    self.inputs)
        damaged = 0
        for line in lines[1:]:
            if not line:
                continue
            try:
                entry = json.loads(line)
                TrialRecord.from_dict(entry["record"])  # the stored record is whole
                self.records[entry["key"]] = entry["record"]
            except (ValueError, KeyError, TypeError, AttributeError, PpsError):
                damaged += 1
        if damaged or lines[-1] != "":
            set_aside(self.path, f"{damaged} damaged trial line(s)")
            log.warning(f"resuming from the {len(self.records)} whole trials of {self.path.name}")
            self._rewrite()

    def _read_legacy(self, path: Path) -> dict[str, dict]:
        try:
            saved = json.loads(path.read_text())
        except (OSError, ValueError) as e:
            raise CheckpointDamaged(f"unreadable: {type(e).__name__}") from None
        if not isinstance(saved, dict) or not isinstance(saved.get("records"), dict):
            raise CheckpointDamaged("not a checkpoint's JSON")
        check_owner(path, f"{saved.get('schema')}:{saved.get('stage')}", saved.get("fingerprint"),
                    f"{LEGACY_TRIAL_SCHEMA}:{self.stage}", self.fingerprint, self.inputs)
        try:
            for record in saved["records"].values():
                TrialRecord.from_dict(record)
        except (PpsError, AttributeError) as e:
            raise CheckpointDamaged(f"a record is damaged: {e}") from None
        return saved["records"]
