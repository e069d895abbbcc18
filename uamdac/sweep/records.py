"""How a run of a sweep ended (:class:`Outcome`, the one failure record), and each run's resume
record, ``run.json``: status, config hash, overrides, source digest, seconds, error, and the
SHA-256 of every file the run wrote.

A run is complete only when its record reads, says ``ok``, is of the same config, every
input file it read still has the digest it had (an edited ``flows.csv`` or trip file runs it
again), and every file it lists is still there with the same digest: a truncated or corrupt
record or table makes the run run again, never crashes the resume, and never counts as
complete.
"""

from __future__ import annotations

import dataclasses
import functools
import hashlib
import json
import os
from collections.abc import Sequence
from pathlib import Path
from typing import TYPE_CHECKING, Any

from uamdac import provenance
from uamdac.errors import one_line
from uamdac.sweep import RECORD

if TYPE_CHECKING:
    import pandas as pd
    from omegaconf import DictConfig

STATUSES = ("ok", "skipped", "failed")


@dataclasses.dataclass(frozen=True)
class Outcome:
    """How one run of a sweep ended, wherever that is told: what its job hands back to the
    sweep's parent, what ``.progress/<run>`` holds, and the head of a failed run's
    ``run.json``. A failure is built from the exception (or its line) by :meth:`failed`, so
    every failure reads the same (:func:`uamdac.errors.one_line`)."""

    run: int
    status: str
    """``ok``, ``skipped`` (complete already) or ``failed``."""
    error: str | None = None
    seconds: float | None = None
    metrics: pd.DataFrame | None = dataclasses.field(default=None, repr=False, compare=False)
    """An ``ok`` run's metrics rows (so the parent need not read them again)."""

    def __post_init__(self) -> None:
        assert self.status in STATUSES, self.status

    @classmethod
    def failed(cls, run: int, error: BaseException | str,
               seconds: float | None = None) -> Outcome:  # fmt: skip
        return cls(run, "failed", error if isinstance(error, str) else one_line(error), seconds)

    def head(self) -> dict[str, Any]:
        """What ``.progress/<run>`` and a record start with."""
        return {"status": self.status, "error": self.error, "seconds": self.seconds}

    @classmethod
    def read(cls, run: int, body: Any) -> Outcome | None:
        """An outcome from its :meth:`head` as read back (``None`` when it is not one)."""
        if not isinstance(body, dict) or body.get("status") not in STATUSES:
            return None
        seconds = body.get("seconds")
        return cls(run, body["status"], body.get("error"),
                   seconds if isinstance(seconds, int | float) else None)  # fmt: skip


ROOT = Path(__file__).resolve().parents[2]
SOURCES = ("uamdac/**/*.py", "hydra_plugins/**/*.py", "uamdac/**/*.yaml", "uamdac/**/*.csv")


@functools.cache
def source_digest() -> str:
    """A digest of the code and config files that turn overrides into tables, so a resumed
    sweep reruns every run after a change instead of keeping results the current source would
    not produce."""
    digest = hashlib.sha256()
    for path in sorted(p for pattern in SOURCES for p in ROOT.glob(pattern)):
        digest.update(f"{path.relative_to(ROOT)}\n".encode() + path.read_bytes())
    return digest.hexdigest()[:16]


def config_hash(config: DictConfig | str, inputs: dict[str, str] | None = None) -> str:
    """A digest of a run's identity: its composed config (every value resolved; its YAML text
    when given as text), the source (:func:`source_digest`) that turns it into tables, and the
    content of every input file it reads (``inputs``:
    :func:`uamdac.provenance.input_digests`). Composition orders keys by the defaults list,
    the same for every run of a sweep."""
    from uamdac.compose import config_yaml

    text = config if isinstance(config, str) else config_yaml(config)
    files = json.dumps(inputs or {}, sort_keys=True)
    return hashlib.sha256(f"{source_digest()}\n{text}\n{files}".encode()).hexdigest()[:16]


def file_digest(path: Path) -> str:
    return hashlib.sha256(path.read_bytes()).hexdigest()


def read_record(outdir: Path) -> dict[str, Any] | None:
    """The run's record, or ``None`` when it is absent, unreadable or not a record."""
    try:
        record = json.loads((outdir / RECORD).read_text(encoding="utf-8"))
    except (OSError, ValueError):
        return None
    return record if isinstance(record, dict) else None


def write_record(outdir: Path, record: dict[str, Any]) -> None:
    """Write ``run.json`` atomically (temporary file, then rename)."""
    tmp = outdir / f".{RECORD}.tmp"
    tmp.write_text(json.dumps(record, indent=1, default=str), encoding="utf-8")
    os.replace(tmp, outdir / RECORD)


def files_intact(outdir: Path, files: Any) -> bool:
    """Whether every file of ``{name: sha256}`` is there with that digest."""
    if not isinstance(files, dict) or not files:
        return False
    try:
        return all(file_digest(outdir / name) == digest for name, digest in files.items())
    except OSError:
        return False


def is_complete(outdir: Path, digest: str | None = None, overrides: Sequence[str] = ()) -> bool:
    """A finished run whose every output file is intact, of the same config: the same
    composed-config hash ``digest``, or (checked by the sweep's parent, which has no composed
    config) the same overrides on the same source, from which composition is deterministic."""
    record = read_record(outdir)
    if record is None or record.get("status") != "ok":
        return False
    same = (
        record.get("config_hash") == digest
        if digest is not None
        else record.get("overrides") == list(overrides) and record.get("source") == source_digest()
    )
    return (
        same
        and files_intact(outdir, record.get("files"))
        and not provenance.changed_inputs(record.get("inputs", {}))
    )


def changed_inputs(outdir: Path, overrides: Sequence[str]) -> list[str]:
    """The input files (:func:`uamdac.provenance.input_digests`) that changed since the run in
    ``outdir`` finished, when it is otherwise complete for ``overrides`` (else none)."""
    record = read_record(outdir)
    if (
        record is None
        or record.get("status") != "ok"
        or record.get("overrides") != list(overrides)
        or record.get("source") != source_digest()
        or not isinstance(record.get("inputs"), dict)
    ):
        return []
    return provenance.changed_inputs(record["inputs"])
