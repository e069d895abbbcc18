"""Atomic file writes, kept free of the solver stack so a sweep's parent process can write its
results without importing Pyomo: one file (a temporary name in the same folder, then a
rename) or a whole set of files (:func:`staged`: a hidden sibling folder, renamed in only when
every file of the set was written)."""

from __future__ import annotations

import contextlib
import functools
import hashlib
import json
import os
import re
import shutil
import tempfile
import threading
from collections.abc import Iterator, Sequence
from contextlib import contextmanager
from pathlib import Path
from typing import TYPE_CHECKING, Any

from uamdac.errors import UamdacError

if TYPE_CHECKING:  # pandas is imported where a table is written, not by the sweep's parent
    import pandas as pd

UNSAFE = re.compile(r"[^\w.\-]+")
"""Runs of characters other than letters, digits, ``_``, ``.`` and ``-``."""


def other_delimiter(header: str) -> str | None:
    """How a one-column CSV's header is split instead of by commas (``';'``, a tab), if so."""
    for mark, name in ((";", "';'"), ("\t", "tab"), ("|", "'|'")):
        if mark in header:
            return name
    return None


def safe_name(name: str) -> str:
    """``name`` made safe as part of a file name on every platform: each run of other
    characters (``/``, ``\\``, ``:``, spaces, ``>``, …) becomes ``_``, and a name that would
    be empty or hidden gets a leading ``_``. The real name stays in tables and titles."""
    text = UNSAFE.sub("_", str(name)).strip("_")
    return text if text and not text.startswith(".") else f"_{text}"


def safe_names(names: list[str]) -> list[str]:
    """:func:`safe_name` of each name, numbered (``_2``, ``_3``, …) where two would collide."""
    out: list[str] = []
    for name in names:
        base = candidate = safe_name(name)
        n = 1
        while candidate in out:
            n += 1
            candidate = f"{base}_{n}"
        out.append(candidate)
    return out


def content_digest(path: Path) -> str:
    """The sha256 hex digest of a file's bytes, computed once per (path, size, mtime_ns): a
    file rewritten in place gets a new digest, the same file asked again costs a ``stat``."""
    path = Path(path)
    stat = path.stat()
    return _digest(str(path.resolve()), stat.st_size, stat.st_mtime_ns)


@functools.lru_cache(maxsize=4096)
def _digest(path: str, size: int, mtime_ns: int) -> str:
    del size, mtime_ns  # part of the memo's key only
    digest = hashlib.sha256()
    with open(path, "rb") as stream:
        while block := stream.read(1 << 22):
            digest.update(block)
    return digest.hexdigest()


def unwritable(path: Path, exc: OSError) -> UamdacError:
    """The one-line error for a folder or file that cannot be written."""
    reason = exc.strerror or str(exc) or type(exc).__name__
    return UamdacError(f"cannot write {path}: {reason}")


PARQUET_KEY = b"uamdac.provenance"
"""The key of a run's provenance record in a parquet file's schema metadata."""


ARROW_SCHEMAS = 64
"""How many column layouts :func:`arrow_table` remembers (a sweep's runs write a few)."""
CHECKED_ROWS = 512
"""The rows of a layout's second frame :func:`arrow_table` builds itself, to compare."""

_layouts: dict[tuple[Any, ...], Any] = {}
"""column layout -> the schema ``pa.Table.from_pandas`` gave it (its pandas metadata included),
``None`` where building the columns one by one did not give the same table, or
:data:`_ONCE` after its first frame."""
_NEW, _ONCE = object(), object()
_layouts_lock = threading.Lock()


def _layout(frame: pd.DataFrame) -> tuple[Any, ...] | None:
    """The key of a frame's columns (names, dtypes, the columns' own name), or ``None`` when a
    column's dtype is not one :func:`_arrays` builds (a numpy number or bool, a categorical of
    text, pandas' ``str``) or the frame has ``attrs`` (pyarrow writes them into the pandas
    metadata, so a schema remembered from one frame would carry its attrs to the next). A
    categorical counts by what its schema holds (how many categories, their dtype, ordered),
    not by its categories, which :func:`_arrays` takes from each frame (hashing them costs)."""
    import numpy as np
    import pandas as pd

    if frame.attrs:
        return None
    kinds: list[Any] = []
    for dtype in frame.dtypes:
        if isinstance(dtype, np.dtype):
            if dtype.kind not in "biuf":
                return None
            kinds.append(dtype)
        elif isinstance(dtype, pd.CategoricalDtype):
            values = dtype.categories.dtype
            if not pd.api.types.is_string_dtype(values):
                return None
            kinds.append(("category", len(dtype.categories), str(values), dtype.ordered))
        elif isinstance(dtype, pd.StringDtype):
            kinds.append(dtype)
        else:
            return None
    return (frame.columns.name, *zip(frame.columns, kinds, strict=True))


def _arrays(frame: pd.DataFrame, schema: Any) -> list[Any]:
    """The frame's columns as pyarrow arrays of ``schema``'s types, as ``from_pandas`` makes
    them (a float NaN is a null; a categorical is a dictionary of its codes). The columns of
    one numpy dtype are taken as one block, not as a Series each."""
    import numpy as np
    import pandas as pd
    import pyarrow as pa

    arrays: list[Any] = [None] * frame.shape[1]
    blocks: dict[np.dtype, list[int]] = {}
    for j, dtype in enumerate(frame.dtypes):
        if isinstance(dtype, np.dtype):
            blocks.setdefault(dtype, []).append(j)
            continue
        series, field = frame.iloc[:, j], schema.field(j)
        if isinstance(dtype, pd.CategoricalDtype):
            codes = series.array.codes
            missing = codes < 0
            indices = pa.array(codes, type=field.type.index_type,
                               mask=missing if missing.any() else None)  # fmt: skip
            values = pa.array(dtype.categories.array, field.type.value_type, from_pandas=True)
            arrays[j] = pa.DictionaryArray.from_arrays(indices, values, ordered=dtype.ordered)
        else:
            arrays[j] = pa.array(series.array, field.type, from_pandas=True)
    for dtype, columns in blocks.items():
        block = frame.iloc[:, columns].to_numpy(dtype=dtype).T  # a row per column
        for j, values in zip(columns, block, strict=True):
            arrays[j] = pa.array(np.ascontiguousarray(values), schema.field(j).type,
                                 from_pandas=dtype.kind == "f")  # fmt: skip
    return arrays


def arrow_table(frame: pd.DataFrame) -> Any:
    """``pa.Table.from_pandas(frame, preserve_index=False)``, built faster for a column layout
    written twice before. The first two frames of a layout are converted by pyarrow, which
    gives the schema and its pandas metadata; the second's first :data:`CHECKED_ROWS` rows,
    built column by column (:func:`_arrays`), must equal that table's, or the layout keeps
    pyarrow's conversion (as does a frame whose columns cannot be built). A single run writes
    each layout once and pays nothing; a sweep's runs write tables of the same few layouts,
    and pyarrow's conversion costs about 90 µs a column, mostly in working out again what the
    schema already says (``metrics.parquet`` has 111 columns)."""
    import pyarrow as pa

    key = _layout(frame)
    try:
        entry = _layouts.get(key, _NEW) if key is not None else None
    except TypeError:  # a key that does not hash (a column name that is a list, say)
        entry = None
    if not isinstance(entry, pa.Schema):  # not built here (yet): pyarrow converts it
        table = pa.Table.from_pandas(frame, preserve_index=False)
        if entry is _NEW:
            _remember(key, _ONCE)
        elif entry is _ONCE:
            head = frame.iloc[:CHECKED_ROWS]  # a dtype's conversion does not depend on the row
            try:
                built = pa.Table.from_arrays(_arrays(head, table.schema), schema=table.schema)
                same = built.equals(table.slice(0, len(head)), check_metadata=True)
            except (pa.ArrowException, TypeError, ValueError):
                same = False
            _remember(key, table.schema if same else None)
        return table
    try:
        return pa.Table.from_arrays(_arrays(frame, entry), schema=entry)
    except pa.ArrowException:  # e.g. a text column over 2 GB, which pyarrow splits
        return pa.Table.from_pandas(frame, preserve_index=False)


def _remember(key: tuple[Any, ...], entry: Any) -> None:
    with _layouts_lock:  # the oldest layout makes room
        if key not in _layouts:
            while len(_layouts) >= ARROW_SCHEMAS:
                _layouts.pop(next(iter(_layouts)))
        _layouts[key] = entry


def write_parquet(frame: pd.DataFrame, path: Path, metadata: dict[str, Any] | None = None) -> None:
    """Write atomically: a temporary file in the same folder, then a rename. The frame's
    ``attrs`` are kept (pandas reads them back); ``metadata`` (a provenance record) goes into
    the schema metadata under :data:`PARQUET_KEY`."""
    import pyarrow.parquet as pq

    from uamdac.columns import conform

    frame = conform(frame)
    table = arrow_table(frame)
    extra = dict(table.schema.metadata or {})
    if frame.attrs:
        extra[b"PANDAS_ATTRS"] = json.dumps(frame.attrs).encode()
    if metadata is not None:
        extra[PARQUET_KEY] = json.dumps(metadata).encode()
    tmp = path.with_name(f".{path.name}.tmp")
    try:
        pq.write_table(table.replace_schema_metadata(extra), tmp)
        os.replace(tmp, path)
    except BaseException:  # an unwritable file or folder leaves no temporary file behind
        with contextlib.suppress(OSError):
            tmp.unlink(missing_ok=True)
        raise


def _listed(outdir: Path, manifest: str) -> list[str]:
    """The file names a set's manifest in ``outdir`` lists (none when it is absent or bad)."""
    try:
        names = json.loads((outdir / manifest).read_text(encoding="utf-8"))
    except (OSError, ValueError):
        return []
    if not isinstance(names, list):
        return []
    return [n for n in names if isinstance(n, str) and n and "/" not in n and n != manifest]


def drop_set(outdir: Path, manifest: str, keep: Sequence[str] = ()) -> list[str]:
    """Remove the files of the set ``manifest`` lists in ``outdir`` (but ``keep``), and the
    manifest itself when nothing is kept; the names removed."""
    removed = []
    for name in _listed(outdir, manifest):
        if name not in keep and (outdir / name).is_file():
            (outdir / name).unlink()
            removed.append(name)
    if not keep:
        (outdir / manifest).unlink(missing_ok=True)
    return removed


@contextmanager
def staged(outdir: Path, replaces: str | None = None) -> Iterator[Path]:
    """Write a set of files as one: yield a hidden temporary folder beside the files, and
    move everything written there into ``outdir`` only when the block finishes. Any failure
    (an error, Ctrl-C) removes the folder, so ``outdir`` never holds part of a set. A folder
    that cannot be written is a one-line :class:`UamdacError` naming it.

    With ``replaces`` (a manifest's file name), the set replaces the one written there before
    under that name: files of the old set that the new one lacks are removed, so a folder
    holds one set as a whole (a run's tables and figures, never two runs' mixed)."""
    try:
        outdir.mkdir(parents=True, exist_ok=True)
        stage = Path(tempfile.mkdtemp(prefix=".staging-", dir=outdir))
    except OSError as exc:
        raise unwritable(outdir, exc) from None
    moved: list[Path] = []
    try:
        yield stage
        for path in sorted(stage.iterdir()):
            os.replace(path, outdir / path.name)
            moved.append(outdir / path.name)
        if replaces is not None:
            names = [p.name for p in moved]
            drop_set(outdir, replaces, keep=names)
            tmp = outdir / f".{replaces}.tmp"
            tmp.write_text(json.dumps(names), encoding="utf-8")
            os.replace(tmp, outdir / replaces)
    except BaseException as exc:
        for path in moved:  # a set that could not be completed is taken back out
            path.unlink(missing_ok=True)
        if isinstance(exc, OSError):
            where = Path(exc.filename2 or exc.filename) if exc.filename else outdir
            raise unwritable(where, exc) from None
        raise
    finally:
        shutil.rmtree(stage, ignore_errors=True)
