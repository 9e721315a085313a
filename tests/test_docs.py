"""Every code block of the README and of docs/*.md, as written.

Python blocks run, each in a fresh namespace unless it continues the block before it; shell
blocks marked `run` run with bash. A page's blocks run in a fresh temporary folder holding its
`file` blocks and a link to `examples/`. An HTML comment just before a block says how to treat
it (docs/contributing.md):

    <!-- test: continue -->       continues the page's previous block of the same language
    <!-- test: file NAME -->      is saved as NAME in the page's folder
    <!-- test: run -->            a shell block that runs
    <!-- test: skip (why) -->     is not run
"""

from __future__ import annotations

import os
import re
import subprocess
import sys
from dataclasses import dataclass
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]
DOCUMENTS = (ROOT / "README.md", *sorted((ROOT / "docs").glob("*.md")))
FENCE = re.compile(r"^```(\w*)[^\n]*\n(.*?)^```[ \t]*$", re.MULTILINE | re.DOTALL)
MARKER = re.compile(r"<!--\s*test:\s*(\w+)\s*(.*?)\s*-->\s*\Z")
DIRECTIVES = ("continue", "file", "run", "skip")
PYTHON, SHELL = ("python", "py"), ("sh", "bash", "shell")
SHELL_TIMEOUT = 600.0


@dataclass(frozen=True)
class Block:
    """A fenced code block and the directive of the comment just before it ("" for none)."""

    document: Path
    line: int
    language: str
    source: str
    directive: str
    argument: str

    @property
    def where(self) -> str:
        return f"{self.document.relative_to(ROOT)}:{self.line}"


def blocks(document: Path) -> list[Block]:
    """The fenced blocks of `document`, in order."""
    text = document.read_text(encoding="utf-8")
    found = []
    for fence in FENCE.finditer(text):
        before = text[: fence.start()].rstrip()
        marker = MARKER.search(before[-200:])
        directive, argument = marker.groups() if marker else ("", "")
        line = text.count("\n", 0, fence.start()) + 1
        found.append(Block(document, line, fence.group(1).lower(), fence.group(2), directive, argument))
    return found


def chains(language: tuple[str, ...]) -> list[list[Block]]:
    """The blocks of `language` that run, grouped: a block and the ones that continue it."""
    grouped: list[list[Block]] = []
    for document in DOCUMENTS:
        previous: list[Block] | None = None
        for block in blocks(document):
            if block.language not in language or block.directive in ("skip", "file"):
                continue
            if block.directive == "continue" and previous is not None:
                previous.append(block)
            elif block.directive != "continue" and (language == PYTHON or block.directive == "run"):
                previous = [block]
                grouped.append(previous)
    return grouped


def chain_id(chain: list[Block]) -> str:
    return chain[0].where


@pytest.fixture
def page_folder(request: pytest.FixtureRequest, tmp_path: Path, monkeypatch: pytest.MonkeyPatch) -> Path:
    """A fresh folder with the page's `file` blocks and `examples/`, made the working folder."""
    chain: list[Block] = request.param
    for block in blocks(chain[0].document):
        if block.directive == "file":
            (tmp_path / block.argument).write_text(block.source, encoding="utf-8")
    (tmp_path / "examples").symlink_to(ROOT / "examples", target_is_directory=True)
    monkeypatch.chdir(tmp_path)
    monkeypatch.setenv("MPLBACKEND", "Agg")
    return tmp_path


PYTHON_CHAINS = chains(PYTHON)
SHELL_CHAINS = chains(SHELL)


@pytest.mark.parametrize("page_folder", PYTHON_CHAINS, ids=[chain_id(c) for c in PYTHON_CHAINS], indirect=True)
def test_python_block_runs(page_folder: Path, request: pytest.FixtureRequest) -> None:
    chain: list[Block] = request.node.callspec.params["page_folder"]
    namespace: dict[str, object] = {"__name__": "__docs__"}
    for block in chain:
        # From a file of its own: tracebacks show its lines, and numba can cache what it compiles.
        source = page_folder / f"{block.document.stem}-line{block.line}.py"
        source.write_text(block.source, encoding="utf-8")
        exec(compile(block.source, str(source), "exec"), namespace)


@pytest.mark.parametrize("page_folder", SHELL_CHAINS, ids=[chain_id(c) for c in SHELL_CHAINS], indirect=True)
def test_shell_block_runs(page_folder: Path, request: pytest.FixtureRequest) -> None:
    """`fotsm` and `python` are this environment's, with this checkout's sources first."""
    chain: list[Block] = request.node.callspec.params["page_folder"]
    env = dict(os.environ)
    env["PATH"] = f"{Path(sys.executable).parent}{os.pathsep}{env.get('PATH', '')}"
    env["PYTHONPATH"] = os.pathsep.join([str(ROOT / "src"), *filter(None, [env.get("PYTHONPATH")])])
    for block in chain:
        done = subprocess.run(
            ["bash", "-euo", "pipefail", "-c", block.source],
            cwd=page_folder,
            env=env,
            capture_output=True,
            text=True,
            timeout=SHELL_TIMEOUT,
            check=False,
        )
        assert done.returncode == 0, f"{block.where} exited with {done.returncode}:\n{done.stdout[-2000:]}\n{done.stderr[-2000:]}"


def test_every_marker_is_known_and_continues_something() -> None:
    """A misspelt directive would silently run (or skip) a block; a `continue` needs a block
    of its language before it on the page; a skip says why; a file block has a name."""
    problems = []
    for document in DOCUMENTS:
        text = document.read_text(encoding="utf-8")
        for marker in re.finditer(r"<!--\s*test:\s*(\w+)", text):
            if marker.group(1) not in DIRECTIVES:
                problems.append(f"{document.name}: unknown directive {marker.group(1)!r}")
        seen: set[str] = set()
        for block in blocks(document):
            family = "python" if block.language in PYTHON else "shell" if block.language in SHELL else block.language
            if block.directive == "continue" and family not in seen:
                problems.append(f"{block.where}: continues no block")
            if block.directive == "skip" and not block.argument:
                problems.append(f"{block.where}: a skip must say why")
            if block.directive == "file" and not block.argument:
                problems.append(f"{block.where}: a file block needs a name")
            if block.directive not in ("skip", "file"):
                seen.add(family)
    assert not problems, "\n".join(problems)


def test_the_collector_finds_the_documented_blocks() -> None:
    """The README's one Python block (the tour) and the run shell blocks of the how-to guides."""
    readme = [block for block in blocks(ROOT / "README.md") if block.language in PYTHON]
    assert len(readme) == 1
    run_pages = {chain[0].document.name for chain in SHELL_CHAINS}
    assert {"experiment-files.md", "sweeping.md", "getting-started.md"} <= run_pages


NUMBER = re.compile(r"(?<![\w.])-?\d+(?:\.\d+)?(?:e[+-]?\d+)?")


def section(text: str, heading: str) -> str:
    """The text under `heading` up to the next heading of the same level."""
    found = re.search(rf"^{re.escape(heading)}\n(.*?)(?=^#{{1,{heading.count('#')}}} |\Z)", text, re.MULTILINE | re.DOTALL)
    assert found, f"no section {heading!r}"
    return found.group(1)


@pytest.mark.parametrize(
    ("document", "heading"), [("README.md", "## What holds and what does not"), ("docs/index.md", "## What holds")]
)
def test_the_summaries_quote_the_measured_numbers_of_claims(document: str, heading: str) -> None:
    """The README's and the home page's summaries of what holds quote only numbers that
    docs/claims.md shows (where tests/test_readme.py checks them against the commands), and no
    table: the tables live on claims.md."""
    claims = (ROOT / "docs" / "claims.md").read_text(encoding="utf-8")
    text = section((ROOT / document).read_text(encoding="utf-8"), heading)
    assert not [line for line in text.splitlines() if line.startswith("|")], f"{document}: a table in the summary"
    unknown = sorted(set(NUMBER.findall(text)) - set(NUMBER.findall(claims)))
    assert not unknown, f"{document} quotes numbers docs/claims.md does not: {unknown}"


def slug(heading: str) -> str:
    """The anchor mkdocs gives a heading (Python-Markdown's toc slugify)."""
    text = re.sub(r"[^\w\s-]", "", heading.replace("`", "")).strip().lower()
    return re.sub(r"[-\s]+", "-", text)


def test_the_readmes_links_lead_to_pages_and_their_sections() -> None:
    """The README is mostly links into docs/, which the site's strict build does not check:
    each names a file that exists and, after #, a heading of that page."""
    readme = (ROOT / "README.md").read_text(encoding="utf-8")
    links = re.findall(r"\]\(([^)#\s]+)(?:#([^)\s]+))?\)", readme)
    assert links
    broken = []
    for target, anchor in links:
        path = ROOT / target
        if not path.exists():
            broken.append(target)
        elif anchor and anchor not in {slug(h) for h in re.findall(r"^#+ (.+)$", path.read_text(encoding="utf-8"), re.MULTILINE)}:
            broken.append(f"{target}#{anchor}")
    assert not broken, f"the README links to what does not exist: {broken}"
