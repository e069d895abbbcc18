"""Writing a run's tables: the conform step (uamdac.columns.conform) and the parquet files of
the default day with its trip tables, against a plain ``DataFrame.to_parquet`` of the same
frames (measured side by side). ``write_tables`` converts a column layout it has written
before faster (:func:`uamdac.files.arrow_table`, as a sweep's runs do); a single run writes
each layout once, timed with that memory emptied before each write."""

from __future__ import annotations

import tempfile
from pathlib import Path

from hydra import compose, initialize_config_dir

from benchmarks import Row, median_seconds
from uamdac import columns, files, provenance
from uamdac.app import typed_config
from uamdac.config import register_configs
from uamdac.pipeline import run as run_day
from uamdac.pipeline import write_tables

CONF = Path(__file__).resolve().parents[1] / "uamdac" / "conf"


def run(repeats: int) -> list[Row]:
    register_configs()
    with initialize_config_dir(version_base="1.3", config_dir=str(CONF)):
        config = typed_config(compose(config_name="config"))
    tables = run_day(config)
    frames = tables.files()
    info = provenance.record(provenance.config_hash(config), provenance.now())
    rows = sum(len(f) for f in frames.values())
    with tempfile.TemporaryDirectory() as folder:
        out = Path(folder)
        ours = median_seconds(lambda: write_tables(tables, out, metadata=info), repeats)

        def first() -> None:
            files._layouts.clear()
            write_tables(tables, out, metadata=info)

        once = median_seconds(first, repeats)
        plain = median_seconds(
            lambda: [f.to_parquet(out / f"{n}.plain.parquet", index=False)
                     for n, f in frames.items()],
            repeats,
        )  # fmt: skip
    conform = median_seconds(lambda: [columns.conform(f) for f in frames.values()], repeats)
    section = f"writing the default day's tables ({rows:,} rows, trip tables on)"
    return [
        Row(section, "conform step alone", conform, "s", "categoricals, one str dtype"),
        Row(
            section,
            "write_tables (conform + parquet + provenance)",
            ours,
            "s",
            "staged set, its layouts written before",
        ),
        Row(section, "write_tables, each layout's first write", once, "s", "as a single run"),
        Row(section, "plain DataFrame.to_parquet", plain, "s", "same frames"),
        Row(section, "write_tables / plain", ours / plain, "x", "measured side by side"),
        Row(section, "first write / plain", once / plain, "x", "measured side by side"),
    ]
