"""A table that grows row by row on disk and survives a crash: Parquet parts, then one file.

Rows are buffered and written as complete Parquet files ``<name>/part-<session>-<k>.parquet``
(each written to a temporary name and renamed, so a killed sweep leaves only whole parts); at
the end :meth:`Store.compact` writes them as ``<name>.parquet`` in the given order and removes
the parts. Reading takes both and keeps the first row of every key, so a crash between the two
steps loses nothing and duplicates nothing. Columns may differ between parts (a column that is
null in every row of a part); pyarrow promotes them on reading.
"""

from __future__ import annotations

import os
import time
import uuid
from collections.abc import Callable, Iterable
from pathlib import Path


def _read(path: Path):
    import pyarrow.parquet as pq

    return pq.read_table(path)


def read_rows(directory: Path, name: str, key: str) -> list[dict]:
    """Every row of table ``name`` in ``directory`` (compacted file and parts), first per key."""
    import pyarrow as pa

    files = [directory / f"{name}.parquet"] if (directory / f"{name}.parquet").is_file() else []
    files += (
        sorted((directory / name).glob("part-*.parquet")) if (directory / name).is_dir() else []
    )
    if not files:
        return []
    table = pa.concat_tables([_read(f) for f in files], promote_options="permissive")
    seen, rows = set(), []
    for row in table.to_pylist():
        if row[key] not in seen:
            seen.add(row[key])
            rows.append(row)
    return rows


def write_table(rows: list[dict], path: Path) -> None:
    """Write ``rows`` as one Parquet file, atomically (temporary name, then rename)."""
    import pyarrow as pa
    import pyarrow.parquet as pq

    path.parent.mkdir(parents=True, exist_ok=True)
    temporary = path.with_name(f".{path.name}.{uuid.uuid4().hex}.tmp")
    columns = list(dict.fromkeys(name for row in rows for name in row))
    pq.write_table(
        pa.Table.from_pylist([{c: row.get(c) for c in columns} for row in rows]), temporary
    )
    os.replace(temporary, path)


class Store:
    """Table ``name`` in ``directory``, keyed by the column ``key`` (see the module docstring).

    Args:
        flush_rows, flush_seconds: write a part when this many rows are buffered or this long
            has passed since the last part.
    """

    def __init__(
        self, directory: Path, name: str, key: str, flush_rows: int = 50, flush_seconds: float = 5
    ) -> None:
        self.directory, self.name, self.key = Path(directory), name, key
        self.rows = read_rows(self.directory, name, key)
        self.keys = {row[key] for row in self.rows}
        self._buffer: list[dict] = []
        self._session = uuid.uuid4().hex[:8]
        self._parts = 0
        self._last = time.monotonic()
        self.flush_rows, self.flush_seconds = flush_rows, flush_seconds

    def __contains__(self, key) -> bool:
        return key in self.keys

    def add(self, row: dict) -> bool:
        """Add a row (``False``, and nothing added, when its key is already in the table)."""
        if row[self.key] in self.keys:
            return False
        self.keys.add(row[self.key])
        self.rows.append(row)
        self._buffer.append(row)
        if (
            len(self._buffer) >= self.flush_rows
            or time.monotonic() - self._last > self.flush_seconds
        ):
            self.flush()
        return True

    def flush(self) -> None:
        """Write the buffered rows as one part."""
        if self._buffer:
            part = self.directory / self.name / f"part-{self._session}-{self._parts:05d}.parquet"
            write_table(self._buffer, part)
            self._parts += 1
            self._buffer = []
        self._last = time.monotonic()

    def compact(self, order: Callable[[dict], object] | None = None) -> Path:
        """Write every row as ``<name>.parquet`` (sorted by ``order``) and remove the parts."""
        self.flush()
        rows = sorted(self.rows, key=order) if order is not None else self.rows
        path = self.directory / f"{self.name}.parquet"
        write_table(rows, path)
        for part in _parts(self.directory / self.name):
            part.unlink()
        if (self.directory / self.name).is_dir():
            (self.directory / self.name).rmdir()
        return path


def _parts(directory: Path) -> Iterable[Path]:
    return sorted(directory.glob("part-*.parquet")) if directory.is_dir() else []
