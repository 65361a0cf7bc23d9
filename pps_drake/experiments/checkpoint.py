"""Checkpoints: the work a run has done, kept so that an interrupted run resumes where it stopped.

Every checkpoint carries a schema and the fingerprint of the run it belongs to (the config sections,
seed and inputs its results depend on); another run's checkpoint is refused with one line, never used.
The trial experiments keep their records in one JSON form, `TrialCheckpoint`: {schema, stage,
fingerprint, records: {trial key: record}}.
"""
from __future__ import annotations

import json
from pathlib import Path

from pps_drake.errors import PpsError
from pps_drake.experiments.records import TrialRecord
from pps_drake.fileio import write_json

TRIAL_SCHEMA = "pps_drake.trial-checkpoint/3"


def check_owner(path: Path, schema: str, fingerprint: str, expected_schema: str, expected_fingerprint: str,
                inputs: str = "config or seed") -> None:
    """Refuse a checkpoint of another schema or another run, in one line that says what to do."""
    if schema != expected_schema or fingerprint != expected_fingerprint:
        raise PpsError(f"checkpoint {path} belongs to another run (different {inputs}); delete it to start over")


class TrialCheckpoint:
    """One stage's trial records by key, saved atomically after every trial."""

    def __init__(self, path: str | Path, stage: str, fingerprint: str, inputs: str = "config, seed or graph"):
        self.path, self.stage, self.fingerprint = Path(path), stage, fingerprint
        self.records: dict[str, dict] = {}
        if self.path.exists():
            try:
                saved = json.loads(self.path.read_text())
            except (OSError, ValueError) as e:
                raise PpsError(f"checkpoint {self.path} is unreadable ({e}); delete it to start over") from None
            if not isinstance(saved, dict):
                raise PpsError(f"checkpoint {self.path} is not a pps_drake checkpoint; delete it to start over")
            check_owner(self.path, f"{saved.get('schema')}:{saved.get('stage')}", saved.get("fingerprint"),
                        f"{TRIAL_SCHEMA}:{stage}", fingerprint, inputs)
            for record in saved["records"].values():
                TrialRecord.from_dict(record)  # every stored record is whole
            self.records = saved["records"]

    def save(self) -> None:
        write_json(self.path, {"schema": TRIAL_SCHEMA, "stage": self.stage, "fingerprint": self.fingerprint,
                               "records": self.records})
