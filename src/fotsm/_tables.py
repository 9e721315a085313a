"""Named columns (name -> 1-D array, all of one length) as a pandas DataFrame, a Parquet file or
a CSV file: what a run's signals and a sweep's rows are exported as.

Files are written atomically (`fotsm._io`). pandas is optional: `data_frame` says how to
install it when it is missing, in one line.
"""

from __future__ import annotations

import os
from collections.abc import Mapping
from typing import Any

import numpy as np

from fotsm import _io
from fotsm.errors import ConfigurationError

Columns = Mapping[str, np.ndarray]


def require_pandas() -> Any:
    """The pandas module, or a one-line error saying how to install it."""
    try:
        import pandas
    except ImportError:
        raise ConfigurationError("to_pandas() needs pandas, which is not installed: pip install pandas") from None
    return pandas


def data_frame(columns: Columns, index: str | None = None) -> Any:
    """A pandas DataFrame of `columns`, indexed by the column `index` if given."""
    frame = require_pandas().DataFrame(dict(columns))
    return frame.set_index(index) if index is not None else frame


def write_parquet(path: str | os.PathLike[str], columns: Columns, metadata: Mapping[str, str] | None = None) -> None:
    """`columns` as one Parquet file (typed columns), with `metadata` in its schema."""
    import pyarrow as pa  # type: ignore[import-untyped]
    import pyarrow.parquet as pq  # type: ignore[import-untyped]

    table = pa.table(dict(columns))
    if metadata:
        table = table.replace_schema_metadata({key: str(value) for key, value in metadata.items()})
    with _io.atomic_path(path) as temporary:
        pq.write_table(table, temporary)


def write_csv(path: str | os.PathLike[str], columns: Columns) -> None:
    """`columns` as CSV with a header line, numbers to 12 significant digits."""
    table = np.column_stack([np.asarray(values, dtype=np.float64) for values in columns.values()])
    _io.write_with(
        path, lambda stream: np.savetxt(stream, table, fmt="%.12g", delimiter=",", header=",".join(columns), comments="")
    )
