"""The command line: outputs, JSON, and one-line errors with exit code 2."""

import json
import os
import signal
import subprocess
import sys
from collections.abc import Sequence
from pathlib import Path

import pytest
import typer

from fotsm._version import __version__
from fotsm.cli.app import OUT_PARAMETER
from fotsm.cli.errors import run_command_line
from fotsm.cli.main import app
from helpers import fotsm_cli

FOTSM = (sys.executable, "-c", "from fotsm.cli.main import main; main()")


def fotsm(*arguments: str, cwd: Path | None = None) -> subprocess.CompletedProcess[str]:
    return subprocess.run(
        [*FOTSM, *arguments],
        check=False,
        capture_output=True,
        text=True,
        cwd=cwd,
        timeout=600,
    )


def test_reproduce_one_case_writes_its_figures_report_and_json(tmp_path: Path) -> None:
    run = fotsm("reproduce", "--case", "1", "--out", str(tmp_path), "--json")
    assert run.returncode == 0, run.stderr
    record = json.loads(run.stdout)["cases"][0]
    assert record["case"] == 1 and record["controller"] == "model-based"
    assert record["claim_holds"] is True and record["t_conv_1e-3"] < 1.8
    assert {"t_conv_1e-2", "max_abs_u", "chattering", "claim"} <= set(record)
    assert sorted(p.name for p in tmp_path.iterdir()) == [
        "case1.json",
        "fig05_case1_states.png",
        "fig06_case1_control.png",
        "report.md",
    ]
    assert json.loads((tmp_path / "case1.json").read_text()) == record
    report = (tmp_path / "report.md").read_text()
    assert "Choices the paper leaves open" in report and "| 1 | model-based |" in report and "earlier runs" not in report


def test_reproduce_of_one_case_keeps_the_other_cases_of_an_earlier_run(tmp_path: Path) -> None:
    """After a run of Cases 1 and 2, a run of Case 1 rewrites Case 1's files and rows and keeps
    Case 2's figures, record and rows, and says so; a case at another Ts is shown with its own."""
    first = fotsm("reproduce", "--case", "2", "--out", str(tmp_path))
    assert first.returncode == 0, first.stderr
    kept = {p.name: p.read_bytes() for p in tmp_path.iterdir() if "case2" in p.name}
    assert sorted(kept) == ["case2.json", "fig07_case2_states.png", "fig08_case2_control.png"]
    run = fotsm("reproduce", "--case", "1", "--Ts", "1e-3", "--out", str(tmp_path))
    assert run.returncode == 0, run.stderr
    assert {name: (tmp_path / name).read_bytes() for name in kept} == kept
    assert f"report.md keeps Case 2 (case2.json) of an earlier run in {tmp_path}, untouched" in run.stderr
    report = (tmp_path / "report.md").read_text()
    assert "| 1 | model-based |" in report and "| 2 | model-free |" in report
    assert "From this run: Case 1. From earlier runs, kept with their records (case2.json): Case 2." in report
    assert "- sample period Ts: 0.0001 s (Case 2), 0.001 s (Case 1)" in report


@pytest.mark.parametrize(
    ("arguments", "message"),
    [
        (("reproduce", "--case", "7"), "Invalid value for '--case'"),
        (("reproduce", "--Ts", "-1"), "--Ts must be > 0; got -1"),
        (("reproduce", "--Ts", "abc"), "Invalid value for '--Ts'"),
        (("nonsense",), "No such command 'nonsense'"),
    ],
)
def test_bad_input_prints_one_line_and_exits_2(arguments: tuple[str, ...], message: str, tmp_path: Path) -> None:
    run = fotsm(*arguments, cwd=tmp_path)
    assert run.returncode == 2
    assert run.stdout == ""
    lines = run.stderr.strip().splitlines()
    assert len(lines) == 1 and lines[0].startswith("error: ") and message in lines[0]
    assert not (tmp_path / "results").exists()


# --- one error path for every command -------------------------------------------------------

EXAMPLES = Path(__file__).resolve().parent.parent / "examples"
#: The smallest arguments each command with an output folder takes besides --out. A command
#: registered with an `out` parameter must be listed here: the test below then runs it.
REQUIRED_ARGUMENTS: dict[str, tuple[str, ...]] = {
    "reproduce": ("--case", "1"),
    "compare": ("--case", "1"),
    "robustness": ("--case", "1"),
    "discretization": ("--case", "1"),
    "run": (str(EXAMPLES / "paper_case2.toml"),),
    "sweep": (str(EXAMPLES / "sweep_case2.toml"), "--workers", "0"),
    "tune": (str(EXAMPLES / "tune_case2.toml"), "--workers", "0"),
    "export-c": (str(EXAMPLES / "paper_case2.toml"),),
    "export-fmu": (str(EXAMPLES / "paper_case2.toml"),),
    "pil": (str(EXAMPLES / "paper_case2.toml"),),
}


def commands_with_an_output_folder() -> list[str]:
    commands = typer.main.get_command(app).commands  # type: ignore[attr-defined]
    return sorted(name for name, command in commands.items() if any(p.name == OUT_PARAMETER for p in command.params))


def test_every_command_with_an_output_folder_is_listed_for_the_unwritable_test() -> None:
    assert commands_with_an_output_folder() == sorted(REQUIRED_ARGUMENTS), "add the new command to REQUIRED_ARGUMENTS"


@pytest.mark.parametrize("command", sorted(REQUIRED_ARGUMENTS))
def test_every_command_refuses_an_unwritable_out_in_one_line(command: str, tmp_path: Path, capsys, monkeypatch) -> None:  # type: ignore[no-untyped-def]
    blocker = tmp_path / "a-file"
    blocker.write_text("")
    code, out, err = fotsm_cli(capsys, monkeypatch, command, *REQUIRED_ARGUMENTS[command], "--out", str(blocker / "results"))
    assert code == 2 and out == ""
    assert err.splitlines() == [f"error: --out '{blocker / 'results'}': cannot write there: Not a directory"]


@pytest.mark.skipif(not Path("/proc/self").exists(), reason="needs Linux's /proc")
def test_reproduce_into_proc_is_one_line(tmp_path: Path) -> None:
    run = fotsm("reproduce", "--case", "1", "--out", "/proc/x", cwd=tmp_path)
    assert run.returncode == 2 and run.stdout == ""
    assert run.stderr.splitlines() == ["error: --out '/proc/x': cannot write there: No such file or directory"]


def test_checking_the_output_folder_leaves_nothing_behind(tmp_path: Path, capsys, monkeypatch) -> None:  # type: ignore[no-untyped-def]
    code, _, err = fotsm_cli(capsys, monkeypatch, "reproduce", "--Ts", "-1", "--out", str(tmp_path / "new" / "folder"))
    assert code == 2 and err.splitlines() == ["error: --Ts must be > 0; got -1"]
    assert list(tmp_path.iterdir()) == []


def test_an_operating_system_error_while_a_command_runs_is_one_line(capsys, monkeypatch) -> None:  # type: ignore[no-untyped-def]
    monkeypatch.setattr(sys, "argv", ["toy"])
    toy = typer.Typer()

    @toy.command()
    def write() -> None:
        raise PermissionError(13, "Permission denied", "/results/report.md")

    with pytest.raises(SystemExit) as exited:
        run_command_line(toy)
    assert exited.value.code == 2
    assert capsys.readouterr().err.splitlines() == ["error: '/results/report.md': Permission denied"]


@pytest.mark.parametrize(
    ("arguments", "line"),
    [
        (("reproduce", "--case", "5"), "error: Invalid value for '--case': Input should be less than or equal to 4; got 5"),
        (
            ("reproduce", "--Ts", "abc"),
            "error: Invalid value for '--Ts': Input should be a valid number, unable to parse string as a number; got 'abc'",
        ),
        (
            ("sweep", "x.toml", "--workers", "-1"),
            "error: Invalid value for '--workers': Input should be greater than or equal to 0; got -1",
        ),
    ],
)
def test_option_errors_name_the_refused_value(arguments: tuple[str, ...], line: str, capsys, monkeypatch) -> None:  # type: ignore[no-untyped-def]
    code, out, err = fotsm_cli(capsys, monkeypatch, *arguments)
    assert code == 2 and out == "" and err.splitlines() == [line]


def test_version_and_short_help(capsys, monkeypatch) -> None:  # type: ignore[no-untyped-def]
    code, out, _ = fotsm_cli(capsys, monkeypatch, "--version")
    assert code == 0 and out == f"fotsm {__version__}\n"
    for command in (*commands_with_an_output_folder(), None):
        code, out, _ = fotsm_cli(capsys, monkeypatch, *([] if command is None else [command]), "-h")
        assert code == 0 and "Usage: " in out and "--help" in out


# --- streams, warnings, and what a run owns --------------------------------------------------


def into_a_closing_pipe(command: Sequence[str], first: int) -> tuple[bytes, int, str]:
    """Run `command` with stdout a pipe whose reader takes the `first` bytes and closes it (or,
    for 0, has closed it before the command starts): what it read, the exit status, stderr."""
    read, write = os.pipe()
    if not first:
        os.close(read)
    process = subprocess.Popen(command, stdout=write, stderr=subprocess.PIPE, text=True)
    os.close(write)
    taken = b""
    if first:
        taken = os.read(read, first)  # unbuffered: the rest stays in the pipe
        os.close(read)
    _, stderr = process.communicate(timeout=600)
    return taken, process.returncode, stderr


#: A command run by the CLI's error path that writes 1.2 MB of results a line at a time, then a note.
LINE_AFTER_LINE = """
import typer
from fotsm.cli.errors import run_command_line
from fotsm.cli.progress import say, show
app = typer.Typer()
@app.command()
def lines() -> None:
    for k in range(100_000):
        show(f"result {k}")
    say("every line written")
run_command_line(app)
"""


def test_a_reader_that_stops_after_the_first_bytes_ends_the_command_quietly() -> None:
    first, code, stderr = into_a_closing_pipe([sys.executable, "-c", LINE_AFTER_LINE], 100)  # a pipe holds 64 kB
    assert first.startswith(b"result 0\n") and code == 0
    assert stderr == "", "no message, and no note: the command stopped at the write that failed"


@pytest.mark.parametrize("arguments", [("--version",), ("--help",), ("compare", "--help"), ("reproduce", "--case", "1")])
def test_a_reader_gone_before_the_first_byte_ends_the_command_quietly(arguments: tuple[str, ...], tmp_path: Path) -> None:
    out = ("--out", str(tmp_path)) if "--case" in arguments else ()
    _, code, stderr = into_a_closing_pipe([*FOTSM, *arguments, *out], 0)  # typer's echo, rich's help, a verdict
    assert code == 0
    assert "error" not in stderr and "Traceback" not in stderr and "Exception ignored" not in stderr, stderr
    assert "figures and report" not in stderr, "the command stops at the write that failed"


def test_results_go_to_stdout_unwrapped_and_notes_to_stderr(tmp_path: Path) -> None:
    out = tmp_path / "a folder with a name long enough that a line naming it passes eighty columns"
    out.mkdir()
    other = out / "fig07_case2_states.png"
    other.write_bytes(b"a file this run did not write")
    run = fotsm("reproduce", "--case", "1", "--out", str(out))
    assert run.returncode == 0, run.stderr
    verdict = run.stdout.splitlines()
    assert len(verdict) == 1 and verdict[0].startswith("Case 1 (model-based): claim holds: ")
    assert f"figures and report: {out / 'report.md'}" in run.stderr.splitlines()
    assert other.read_bytes() == b"a file this run did not write"  # not deleted; not in the report (no record)
    assert sorted(p.name for p in out.iterdir()) == [
        "case1.json",
        "fig05_case1_states.png",
        "fig06_case1_control.png",
        "fig07_case2_states.png",
        "report.md",
    ]
    assert "Case 2" not in (out / "report.md").read_text()


def test_an_inadmissible_alpha_is_one_warning_line(tmp_path: Path) -> None:
    text = (EXAMPLES / "paper_case3.toml").read_text()
    source = tmp_path / "inadmissible.toml"
    source.write_text(text.replace('alpha = "4/5"', "alpha = 0.05").replace("T = 10.0", "T = 0.01"))
    run = fotsm("run", str(source), "--out", str(tmp_path / "out"))
    assert run.returncode == 0, run.stderr
    warnings = [line for line in run.stderr.splitlines() if "admissible range" in line]
    assert len(warnings) == 1 and warnings[0].startswith("warning: alpha = 0.05 lies outside the admissible range [0.")
    assert "AdmissibilityWarning" not in run.stderr and ".py:" not in run.stderr


def test_a_run_too_large_to_hold_is_refused_in_one_line(tmp_path: Path, capsys, monkeypatch) -> None:  # type: ignore[no-untyped-def]
    text = (EXAMPLES / "paper_case2.toml").read_text()
    source = tmp_path / "huge.toml"
    source.write_text(text.replace("Ts = 1e-4", "Ts = 1e-9").replace("T = 10.0", "T = 1e6"))
    code, out, err = fotsm_cli(capsys, monkeypatch, "run", str(source), "--out", str(tmp_path / "out"))
    assert code == 2 and out == "" and len(err.splitlines()) == 1
    assert (
        err.startswith("error: a run of T = 1e+06 s at Ts = 1e-09 s stores 1e+15 samples") and "or a sweep (fotsm sweep)" in err
    )


#: A command run by the CLI's error path that says it started, then waits to be interrupted.
WAITING = """
import time
import typer
from fotsm.cli.errors import run_command_line
from fotsm.cli.progress import say
app = typer.Typer()
@app.command()
def wait() -> None:
    say("started")
    time.sleep(60)
run_command_line(app)
"""


def test_ctrl_c_says_interrupted_and_exits_130() -> None:
    process = subprocess.Popen([sys.executable, "-c", WAITING], stderr=subprocess.PIPE, text=True)
    assert process.stderr is not None and process.stderr.readline().strip() == "started"
    process.send_signal(signal.SIGINT)
    _, stderr = process.communicate(timeout=60)
    assert process.returncode == 130 and stderr.strip().splitlines()[-1] == "error: interrupted", stderr


def test_an_error_exits_with_2_when_stderr_is_closed() -> None:
    read, write = os.pipe()
    os.close(read)  # whoever read stderr is gone
    process = subprocess.Popen([*FOTSM, "compare", "--case", "9"], stdout=subprocess.DEVNULL, stderr=write)
    os.close(write)
    assert process.wait(timeout=120) == 2


def test_compiling_is_said_on_a_terminal_only(tmp_path: Path) -> None:
    """A new plant compiles for seconds: on a terminal the command says so on stderr; a pipe
    (scripts, logs, CI) keeps its exact lines."""
    import pty
    import uuid

    def new_plant(name: str) -> Path:
        coefficient = 1 + int(uuid.uuid4().hex[:6], 16) / 1e9  # a plant no cache holds
        path = tmp_path / f"{name}.toml"
        path.write_text(
            f'[system]\norder = 2\nf = "{coefficient!r}*x2"\nb = 1\nx0 = [1.0, 0.0]\n'
            '[controller]\nkind = "linear-smc"\npoles = [-3]\nK = 5\n[simulation]\nTs = 1e-3\nT = 0.5\n'
        )
        return path

    piped = fotsm("run", str(new_plant("piped")), "--out", str(tmp_path / "piped"), "--trajectory", "none")
    assert piped.returncode == 0 and "compiling ..." not in piped.stderr
    leader, follower = pty.openpty()
    with os.fdopen(leader, "rb", buffering=0) as terminal:
        command = [*FOTSM, "run", str(new_plant("terminal")), "--out", str(tmp_path / "terminal"), "--trajectory", "none"]
        process = subprocess.Popen(command, stdout=subprocess.DEVNULL, stderr=follower, stdin=subprocess.DEVNULL)
        os.close(follower)
        seen = b""
        while True:
            try:
                data = terminal.read(4096)
            except OSError:  # the process has closed its end
                break
            if not data:
                break
            seen += data
        assert process.wait(timeout=600) == 0
    assert b"compiling ... (numba compiles a plant or controller on its first use" in seen
