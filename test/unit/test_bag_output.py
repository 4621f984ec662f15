"""Outputs are never overwritten: the next free name is taken, atomically."""

from __future__ import annotations

import os
import threading
from pathlib import Path

import pytest

from tmkit.bag.errors import BagError
from tmkit.bag.output import candidate_path, create_exclusive


def test_names_count_up_before_the_suffix() -> None:
    assert candidate_path(Path("out/run.mcap"), 0) == Path("out/run.mcap")
    assert candidate_path(Path("out/run.mcap"), 1) == Path("out/run_1.mcap")
    assert candidate_path(Path("run"), 12) == Path("run_12")


def test_existing_files_and_directories_are_left_alone(tmp_path: Path) -> None:
    (tmp_path / "run.mcap").write_bytes(b"old")
    (tmp_path / "run_1.mcap").mkdir()
    path, fd = create_exclusive(tmp_path / "run.mcap")
    os.close(fd)
    assert path == tmp_path / "run_2.mcap"
    assert (tmp_path / "run.mcap").read_bytes() == b"old"


def test_missing_directories_are_created(tmp_path: Path) -> None:
    path, fd = create_exclusive(tmp_path / "a" / "b" / "run.mcap")
    os.close(fd)
    assert path.exists()


def test_concurrent_writers_get_distinct_files(tmp_path: Path) -> None:
    taken: list[Path] = []
    lock = threading.Lock()

    def take() -> None:
        path, fd = create_exclusive(tmp_path / "run.mcap")
        os.close(fd)
        with lock:
            taken.append(path)

    threads = [threading.Thread(target=take) for _ in range(16)]
    for t in threads:
        t.start()
    for t in threads:
        t.join()
    assert len(set(taken)) == 16


def test_unwritable_output_names_the_path(tmp_path: Path) -> None:
    blocker = tmp_path / "file"
    blocker.write_text("not a directory")
    with pytest.raises(BagError) as caught:
        create_exclusive(blocker / "run.mcap")
    assert str(caught.value) == (
        f"{blocker / 'run.mcap'}: cannot create the output: {blocker} is not a directory"
    )
    with pytest.raises(BagError, match="is not a directory"):
        create_exclusive(blocker / "deeper" / "run.mcap")
    with pytest.raises(BagError, match="not a file name"):
        create_exclusive(Path("/"))
