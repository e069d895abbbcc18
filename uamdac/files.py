"""Atomic file writes (a temporary file in the same folder, then a rename), kept free of the
solver stack so a sweep's parent process can write its results without importing Pyomo."""

from __future__ import annotations

import json
import os
from pathlib import Path
from typing import Any

import pandas as pd


def write_parquet(frame: pd.DataFrame, path: Path, metadata: dict[str, Any] | None = None) -> None:
    """Write atomically: a temporary file in the same folder, then a rename. The frame's
    ``attrs`` are kept (pandas reads them back); ``metadata`` (a provenance record) goes into
    the schema metadata under :data:`uamdac.provenance.PARQUET_KEY`."""
    import pyarrow as pa
    import pyarrow.parquet as pq

    from uamdac.columns import conform
    from uamdac.provenance import PARQUET_KEY

    frame = conform(frame)
    table = pa.Table.from_pandas(frame, preserve_index=False)
    extra = dict(table.schema.metadata or {})
    if frame.attrs:
        extra[b"PANDAS_ATTRS"] = json.dumps(frame.attrs).encode()
    if metadata is not None:
        extra[PARQUET_KEY] = json.dumps(metadata).encode()
    tmp = path.with_name(f".{path.name}.tmp")
    pq.write_table(table.replace_schema_metadata(extra), tmp)
    os.replace(tmp, path)
