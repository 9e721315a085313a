"""The documentation site as a user opens it: from disk (site/index.html), with math and search
served from the site itself, every page in the nav, and the strict build failing on a broken or
folder link. `make docs` builds it (CI too); this checks the configuration that makes it so."""

from __future__ import annotations

import re
from pathlib import Path

import pytest
import yaml

ROOT = Path(__file__).resolve().parents[1]
DOCS = ROOT / "docs"


class _Loader(yaml.SafeLoader):
    """mkdocs.yml with its `!!python/name:` tags read as plain strings."""


_Loader.add_multi_constructor("tag:yaml.org,2002:python/", lambda loader, suffix, node: loader.construct_scalar(node))


@pytest.fixture(scope="module")
def config() -> dict:  # type: ignore[type-arg]
    return yaml.load((ROOT / "mkdocs.yml").read_text(encoding="utf-8"), Loader=_Loader)


def nav_pages(entries: object) -> list[str]:
    if isinstance(entries, str):
        return [entries]
    if isinstance(entries, list):
        return [page for entry in entries for page in nav_pages(entry)]
    if isinstance(entries, dict):
        return [page for value in entries.values() for page in nav_pages(value)]
    return []


def test_the_site_works_opened_as_files(config: dict) -> None:  # type: ignore[type-arg]
    """Links to pages (x.html), not folders; the offline plugin's search; nothing loaded from
    another host: MathJax and the search's worker shim are files of the site, fonts the system's."""
    assert config["use_directory_urls"] is False and "offline" in config["plugins"]
    assert config["theme"]["font"] is False
    scripts = [*config["extra_javascript"], *config["extra"]["polyfills"]]
    assert not [s for s in scripts if re.match(r"https?://", s)], scripts
    assert "javascripts/mathjax/tex-svg.js" in scripts and "docs/hooks/mathjax.py" in config["hooks"]
    for script in config["extra"]["polyfills"]:
        assert (DOCS / script).is_file() and "iframe-worker" in script  # else the offline plugin adds unpkg's


def test_mathjax_comes_from_the_installed_package() -> None:
    pytest.importorskip("mkdocs")
    import importlib.util

    spec = importlib.util.spec_from_file_location("mathjax_hook", DOCS / "hooks" / "mathjax.py")
    assert spec is not None and spec.loader is not None
    hook = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(hook)
    script = hook.mathjax_script()
    assert script.stat().st_size > 1_000_000 and b"MathJax" in script.read_bytes()


def test_every_page_is_in_the_nav_and_strict_fails_on_bad_links(config: dict) -> None:  # type: ignore[type-arg]
    pages = {str(p.relative_to(DOCS)) for p in DOCS.rglob("*.md") if "hooks" not in p.parts}
    assert set(nav_pages(config["nav"])) == pages
    assert config["strict"] is True
    validation = config["validation"]
    assert set(validation["nav"].values()) == {"warn"} and set(validation["links"].values()) == {"warn"}
    assert {"omitted_files", "not_found"} <= set(validation["nav"])
    assert {"not_found", "unrecognized_links", "anchors", "absolute_links"} <= set(validation["links"])


def test_no_page_links_to_a_folder() -> None:
    """A link to a folder works on a server (its index) but shows a listing from disk."""
    found = [
        f"{page.relative_to(DOCS)}: {target}"
        for page in DOCS.rglob("*.md")
        for target in re.findall(r"\]\(([^)#\s]+/)(?:#[^)]*)?\)", page.read_text(encoding="utf-8"))
        if not target.startswith(("http://", "https://"))
    ]
    assert not found
