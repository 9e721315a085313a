"""Studies' storage under faults: damaged chunk files are found by their checksums and run again,
a folder is written by one run at a time (an OS lock, two real processes), and what a stopped
run leaves behind is cleaned up, saying so."""

from __future__ import annotations

import json
import os
import shutil
import subprocess
import sys
from collections.abc import Callable
from pathlib import Path

import pytest

from fotsm._io import LOCK_FILE, folder_lock
from fotsm.errors import ConfigurationError, OutputError, RepairWarning
from fotsm.studies.sweep.execution import InlineExecutor
from fotsm.studies.sweep.run import prepare_sweep, run_sweep
from fotsm.studies.sweep.store import JOURNAL, MANIFEST, read_results
from test_sweeps import SWEEP, interrupt_after, write
from test_tune import TUNE

SMALL = SWEEP.replace("trajectories = 800", "trajectories = 200")
CHUNK = "chunks/chunk-{:06d}.parquet"


@pytest.fixture(scope="module")
def reference(tmp_path_factory: pytest.TempPathFactory) -> tuple[Path, Path, bytes]:
    """A small sweep done once: its file, its folder, its results.csv."""
    folder = tmp_path_factory.mktemp("reference")
    source = write(folder, SMALL)
    run_sweep(prepare_sweep(source, folder / "out"), InlineExecutor(), csv=True)
    return source, folder / "out", (folder / "out" / "results.csv").read_bytes()


def _flip(path: Path) -> None:
    data = bytearray(path.read_bytes())
    for at in (len(data) // 3, len(data) // 2):  # inside the column data, past the header
        data[at] ^= 0x10
    path.write_bytes(bytes(data))


CORRUPTIONS: dict[str, Callable[[Path], None]] = {
    "truncated": lambda folder: (folder / CHUNK.format(1)).write_bytes((folder / CHUNK.format(1)).read_bytes()[:500]),
    "empty": lambda folder: (folder / CHUNK.format(1)).write_bytes(b""),
    "two flipped bytes": lambda folder: _flip(folder / CHUNK.format(1)),
    "another chunk copied over it": lambda folder: shutil.copyfile(folder / CHUNK.format(2), folder / CHUNK.format(1)),
    "deleted": lambda folder: (folder / CHUNK.format(1)).unlink(),
    "bytes appended": lambda folder: (folder / CHUNK.format(1)).write_bytes((folder / CHUNK.format(1)).read_bytes() + b"\0"),
}


@pytest.mark.parametrize("kind", sorted(CORRUPTIONS))
def test_a_damaged_chunk_is_found_run_again_and_said(reference, tmp_path: Path, kind: str) -> None:
    source, done, rows = reference
    folder = tmp_path / "out"
    shutil.copytree(done, folder)
    CORRUPTIONS[kind](folder)
    with pytest.raises(ConfigurationError, match=r"chunk 1 .* failed its check: .*; run the same sweep with --out .* again"):
        read_results(folder)
    sweep = prepare_sweep(source, folder)
    assert sweep.store.pending == [1] and set(sweep.store.repairs) == {1}
    with pytest.warns(RepairWarning, match=r"1 chunk file\(s\) in .* failed their check and run again \(chunk 1: its file"):
        summary = run_sweep(sweep, InlineExecutor(), csv=True)
    assert summary["run"]["trajectories_run_now"] == 50
    assert (folder / "results.csv").read_bytes() == rows
    assert prepare_sweep(source, folder).store.pending == []


def test_a_chunk_recorded_with_another_range_runs_again(reference, tmp_path: Path) -> None:
    source, done, rows = reference
    folder = tmp_path / "out"
    shutil.copytree(done, folder)
    manifest = json.loads((folder / MANIFEST).read_text())
    manifest["done"][3][1:3] = [100, 150]  # chunk 3 claims chunk 2's trajectories
    (folder / MANIFEST).write_text(json.dumps(manifest))
    sweep = prepare_sweep(source, folder)
    assert sweep.store.repairs == {3: "recorded with trajectories 100..149, not 150..199"}
    with pytest.warns(RepairWarning, match="chunk 3: recorded with trajectories 100..149"):
        run_sweep(sweep, InlineExecutor(), csv=True)
    assert (folder / "results.csv").read_bytes() == rows


def test_partial_files_of_a_stopped_run_are_removed_saying_so(reference, tmp_path: Path) -> None:
    source, _, rows = reference
    folder = tmp_path / "out"
    with pytest.raises(KeyboardInterrupt):
        run_sweep(prepare_sweep(source, folder), InlineExecutor(), on_chunk=interrupt_after(2, []))
    leftovers = [folder / "chunks" / ".chunk-000002.parquet.x1y2z3.part", folder / ".manifest.json.abcdef.part"]
    for path in leftovers:
        path.write_bytes(b"half")
    with pytest.warns(RepairWarning, match=r"removed 2 partial file\(s\) left by a stopped run"):
        run_sweep(prepare_sweep(source, folder), InlineExecutor(), csv=True)
    assert not any(path.exists() for path in leftovers)
    assert (folder / "results.csv").read_bytes() == rows and not (folder / JOURNAL).exists()


HOLD = """
import sys
from fotsm._io import folder_lock
with folder_lock(sys.argv[1]):
    print("held", flush=True)
    sys.stdin.readline()
"""


def _holder(folder: Path) -> subprocess.Popen[str]:
    """Another process that holds `folder`'s lock until its stdin closes."""
    process = subprocess.Popen(
        [sys.executable, "-c", HOLD, str(folder)], stdin=subprocess.PIPE, stdout=subprocess.PIPE, text=True
    )
    assert process.stdout is not None and process.stdout.readline() == "held\n"
    return process


def _fotsm(*arguments: str) -> subprocess.CompletedProcess[str]:
    command = [sys.executable, "-c", "from fotsm.cli.main import main; main()", *arguments]
    return subprocess.run(command, capture_output=True, text=True, timeout=600, check=False)


def test_a_folder_in_use_is_refused_at_once_by_another_process(tmp_path: Path) -> None:
    source, folder = write(tmp_path, SMALL.replace("trajectories = 200", "trajectories = 20")), tmp_path / "out"
    holder = _holder(folder)
    try:
        refused = _fotsm("sweep", str(source), "--workers", "0", "--out", str(folder))
        held = holder.poll() is None  # refused (within the 600 s timeout) while the lock was still held: no waiting
        tune = _fotsm("tune", str(write(tmp_path, TUNE, "tune.toml")), "--workers", "0", "--out", str(folder))
    finally:
        holder.communicate("")
    expected = f"error: --out {str(folder)!r} is in use by another fotsm run (pid {holder.pid}): wait for it to end, or give another folder"
    assert (refused.returncode, refused.stdout, refused.stderr) == (2, "", expected + "\n"), refused.stderr
    assert tune.returncode == 2 and tune.stderr == expected + "\n", tune.stderr
    assert held and not folder.exists()  # the holder removed the folder it made, and the others wrote nothing
    done = _fotsm("sweep", str(source), "--workers", "0", "--out", str(folder))
    assert done.returncode == 0, done.stderr
    assert (folder / MANIFEST).is_file() and not (folder / LOCK_FILE).exists()


def test_the_lock_ends_with_a_killed_process(tmp_path: Path) -> None:
    folder = tmp_path / "out"
    holder = _holder(folder)
    with pytest.raises(OutputError, match=f"in use by another fotsm run \\(pid {holder.pid}\\)"), folder_lock(folder):
        pass
    holder.kill()
    holder.wait()
    assert (folder / LOCK_FILE).exists()  # kill -9 leaves the file, not the lock
    with folder_lock(folder) as held:
        assert (held / LOCK_FILE).read_text() == f"{os.getpid()}\n"
        with folder_lock(folder):  # this process may take it again
            pass
    assert list(folder.iterdir()) == []
