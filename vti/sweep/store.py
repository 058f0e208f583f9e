"""The sweep's table: rows appended as batches finish, and `--resume` reading which scenarios are done.

CSV: one file; each batch is appended in one write and flushed to disk, so an interruption cuts at most
the last line, which `--resume` drops. Parquet: each batch is its own part file in `FILE.parquet.parts/`
(written under a temporary name and renamed, so a part is whole or absent); when the sweep completes, the
parts and any earlier `FILE.parquet` are consolidated into `FILE.parquet` and the parts removed.
Either way the finished table is sorted in design order (`scenario_index`, renumbered for the design of the
last run, so a resumed sweep with more points orders old and new rows together), whatever the engine.
"""

from __future__ import annotations

import csv
import io
import os
import shutil
import uuid
from pathlib import Path

import pyarrow as pa
import pyarrow.csv as pa_csv
import pyarrow.parquet as pq

from vti.model.errors import ParameterError, require

LAST_COLUMNS = ("scenario_wall_time_s", "error")
HASH = "scenario_hash"


def column_order(columns: list[str]) -> list[str]:
    """First-seen order with the timing and error columns last, so column order never depends on which
    batch finished first."""
    return [c for c in columns if c not in LAST_COLUMNS] + [c for c in LAST_COLUMNS if c in columns]


def _columns_of(rows: list[dict], known: list[str] | None = None) -> list[str]:
    seen = dict.fromkeys(known or [])
    for row in rows:
        seen.update(dict.fromkeys(row))
    return column_order(list(seen))


def _design_order(hashes: list[str], indices: list, design_index: dict[str, int]) -> tuple[list[int], list[int]]:
    """Which rows to keep (the first of each scenario), sorted in the current design's order (rows from an
    earlier design that this one lacks go last), and every row's index in the current design."""
    first: dict[str, int] = {}
    for i, hash_hex in enumerate(hashes):
        first.setdefault(hash_hex, i)
    new_index = [design_index.get(h, int(old)) for h, old in zip(hashes, indices)]
    order = sorted(first.values(), key=lambda i: (hashes[i] not in design_index, new_index[i], hashes[i]))
    return order, new_index


class CsvStore:
    def __init__(self, path: Path):
        self.path = path
        self.columns: list[str] | None = None

    def exists(self) -> bool:
        return self.path.exists() and self.path.stat().st_size > 0

    def _repair_cut_line(self) -> None:
        data = self.path.read_bytes()
        if data and not data.endswith(b"\n"):
            with self.path.open("r+b") as f:
                f.truncate(data.rfind(b"\n") + 1)

    def _read(self) -> list[dict]:
        with self.path.open(newline="") as f:
            reader = csv.DictReader(f)
            rows = list(reader)
            self.columns = list(reader.fieldnames or [])
        return rows

    def done_hashes(self) -> set[str]:
        if not self.exists():
            return set()
        self._repair_cut_line()
        rows = self._read()
        require(HASH in self.columns, "--out", str(self.path), f"a table written by vti sweep (no {HASH} column)")
        return {row[HASH] for row in rows}

    def column_names(self) -> list[str]:
        """The columns of the table so far (after `done_hashes`)."""
        return list(self.columns or [])

    def _text(self, rows: list[dict], header: bool) -> str:
        out = io.StringIO()
        writer = csv.DictWriter(out, fieldnames=self.columns, lineterminator="\n")
        if header:
            writer.writeheader()
        writer.writerows(rows)
        return out.getvalue()

    def _write_all(self, rows: list[dict]) -> None:
        tmp = self.path.with_name(self.path.name + ".tmp")
        tmp.write_text(self._text(rows, header=True))
        os.replace(tmp, self.path)

    def append(self, rows: list[dict]) -> None:
        if not rows:
            return
        if self.columns is None and self.exists():
            self._read()
        columns = _columns_of(rows, self.columns)
        if self.columns is not None and set(columns) != set(self.columns):
            old = self._read()
            self.columns = columns
            self._write_all(old + rows)
            return
        header = self.columns is None
        self.columns = columns
        with self.path.open("a", newline="") as f:
            f.write(self._text(rows, header=header))
            f.flush()
            os.fsync(f.fileno())

    def finish(self, design_index: dict[str, int]) -> pa.Table:
        if self.exists():
            rows = self._read()
            order, new_index = _design_order([r[HASH] for r in rows], [r["scenario_index"] for r in rows], design_index)
            self._write_all([{**rows[i], "scenario_index": new_index[i]} for i in order])
        return pa_csv.read_csv(self.path) if self.exists() else pa.table({})


class ParquetStore:
    def __init__(self, path: Path):
        self.path = path
        self.parts = path.with_name(path.name + ".parts")

    def _part_files(self) -> list[Path]:
        return sorted(self.parts.glob("part-*.parquet")) if self.parts.is_dir() else []

    def exists(self) -> bool:
        return self.path.exists() or bool(self._part_files())

    def _tables(self) -> list[pa.Table]:
        files = ([self.path] if self.path.exists() else []) + self._part_files()
        return [pq.read_table(f) for f in files]

    def done_hashes(self) -> set[str]:
        hashes = set()
        for table in self._tables():
            require(HASH in table.column_names, "--out", str(self.path), f"a table written by vti sweep (no {HASH})")
            hashes.update(table.column(HASH).to_pylist())
        return hashes

    def column_names(self) -> list[str]:
        """Every column of the table and its parts so far."""
        return list(dict.fromkeys(c for table in self._tables() for c in table.column_names))

    def append(self, rows: list[dict]) -> None:
        if not rows:
            return
        columns = _columns_of(rows)
        table = pa.table({c: [row.get(c) for row in rows] for c in columns})
        self.parts.mkdir(parents=True, exist_ok=True)
        name = f"part-{len(self._part_files()):06d}-{uuid.uuid4().hex[:8]}.parquet"
        tmp = self.parts / (name + ".tmp")
        pq.write_table(table, tmp)
        os.replace(tmp, self.parts / name)

    def finish(self, design_index: dict[str, int]) -> pa.Table:
        tables = self._tables()
        if not tables:
            return pa.table({})
        merged = pa.concat_tables(tables, promote_options="permissive")
        hashes, indices = merged.column(HASH).to_pylist(), merged.column("scenario_index").to_pylist()
        order, new_index = _design_order(hashes, indices, design_index)
        position = merged.column_names.index("scenario_index")
        merged = merged.set_column(position, "scenario_index", pa.array(new_index, type=pa.int64()))
        table = merged.take(order).select(column_order(merged.column_names))
        tmp = self.path.with_name(self.path.name + ".tmp")
        pq.write_table(table, tmp)
        os.replace(tmp, self.path)
        shutil.rmtree(self.parts, ignore_errors=True)
        return table


def open_store(path: str, resume: bool):
    """The store for `--out`: `.csv` or `.parquet`; an existing table needs `--resume` (never overwritten)."""
    out = Path(path)
    suffix = out.suffix.lower()
    require(suffix in (".csv", ".parquet"), "--out", path, "a FILE.csv or FILE.parquet")
    require(out.parent.is_dir(), "--out", path, "a file in an existing directory")
    store = CsvStore(out) if suffix == ".csv" else ParquetStore(out)
    if store.exists() and not resume:
        raise ParameterError(
            f"--out = {path!r} is invalid: expected a new file (it exists: add --resume to continue it)"
        )
    return store
