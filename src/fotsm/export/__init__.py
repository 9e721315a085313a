"""C export: a fotsm controller as dependency-free C99 for a microcontroller, verified against
its Python `step()` (software in the loop).

    >>> files = export_c(controller, "fotsm_ctrl", "build/fotsm_ctrl")   # doctest: +SKIP

writes `fotsm_ctrl.h`, `fotsm_ctrl.c` and a README; `fotsm.export.verify` compiles them with
the host compiler and compares them sample by sample with Python.
"""

from __future__ import annotations

from fotsm.export.emit import CExport, c_files, export_c, load_source

__all__ = ["CExport", "c_files", "export_c", "load_source"]
