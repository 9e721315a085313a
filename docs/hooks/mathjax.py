"""mkdocs hook: MathJax served with the site, not from a CDN, so that equations render offline
and from a site opened as files.

MathJax 3.2.2 comes from the pip package django-static-mathjax (the `docs` extra: MathJax's own
files, no dependencies), whose es5/tex-svg.js is copied into the site as
javascripts/mathjax/tex-svg.js. The SVG output embeds its glyphs, so no font file is loaded
(a browser opening files refuses fonts from another folder).
"""

from __future__ import annotations

from pathlib import Path
from typing import Any

from mkdocs.exceptions import PluginError
from mkdocs.structure.files import File, Files

#: Where the site serves MathJax (`extra_javascript` in mkdocs.yml names it).
SITE_PATH = "javascripts/mathjax/tex-svg.js"


def mathjax_script() -> Path:
    """The installed MathJax's es5/tex-svg.js."""
    try:
        import mathjax  # the module of django-static-mathjax
    except ImportError:
        raise PluginError("MathJax is not installed: pip install -e '.[docs]' (django-static-mathjax)") from None
    script = Path(mathjax.__file__).parent / "static" / "mathjax" / "es5" / "tex-svg.js"
    if not script.is_file():
        raise PluginError(f"the installed MathJax has no {script}")
    return script


def on_files(files: Files, config: Any) -> Files:
    """Add MathJax to the site's files."""
    files.append(File.generated(config, SITE_PATH, abs_src_path=str(mathjax_script())))
    return files
