"""The sweep's table on disk: whole parts, first row per key, compaction in order."""

import pyarrow.parquet as pq

from avoidman.sweep.store import Store, read_rows


def test_parts_survive_a_crash_and_compaction_keeps_one_row_per_key(tmp_path):
    store = Store(tmp_path, "runs", "id", flush_rows=2)
    assert store.add({"id": "b", "x": 2.0, "error": None})
    assert store.add({"id": "a", "x": None, "error": "boom"})  # a part is written here
    assert not store.add({"id": "a", "x": 9.0, "error": None})  # a key is written once
    store.add({"id": "c", "x": 3, "extra": "only here"})
    store.flush()
    # a second session (after a crash: parts only) sees every row once
    again = Store(tmp_path, "runs", "id")
    assert [r["id"] for r in again.rows] == ["b", "a", "c"]
    assert again.rows[2]["extra"] == "only here" and again.rows[0]["extra"] is None
    assert "a" in again and "d" not in again
    again.add({"id": "d", "x": 4.0})
    path = again.compact(order=lambda r: r["id"])
    assert not (tmp_path / "runs").exists()
    assert pq.read_table(path).column("id").to_pylist() == ["a", "b", "c", "d"]
    assert [r["x"] for r in read_rows(tmp_path, "runs", "id")] == [None, 2.0, 3.0, 4.0]


def test_a_compacted_table_and_leftover_parts_do_not_duplicate(tmp_path):
    store = Store(tmp_path, "runs", "id")
    store.add({"id": "a", "x": 1.0})
    store.flush()
    store.compact()
    # parts left from a crash between writing the file and removing them
    Store(tmp_path, "runs", "id").add({"id": "a", "x": 1.0})  # refused: already there
    late = Store(tmp_path, "runs", "id")
    late._buffer = [{"id": "a", "x": 1.0}]  # as if a part had been written before compaction
    late.flush()
    assert [r["id"] for r in read_rows(tmp_path, "runs", "id")] == ["a"]
