"""The named-layout helper of the kernels' flat vectors (`fotsm.kernels.layout`)."""

from __future__ import annotations

import numpy as np
import pytest

from fotsm.errors import ConfigurationError
from fotsm.kernels.layout import Block, Layout

LAYOUT = Layout(
    "order",
    "gain",
    blocks=(Block("beta", "order"), Block("pair", 2), Block("grid", lambda h: 2 * int(h["order"])), Block("rest")),
)


def test_fields_have_consecutive_offsets_and_blocks_start_after_them() -> None:
    assert LAYOUT.offsets("order", "gain") == (0, 1)
    assert LAYOUT.size == 2
    assert all(isinstance(offset, int) for offset in LAYOUT.offsets("order", "gain"))


def test_pack_then_view_gives_every_value_back() -> None:
    vector = LAYOUT.pack(order=3, gain=1.5, beta=[1, 2, 3], pair=[4, 5], grid=np.arange(6.0), rest=[7.0])
    assert vector.dtype == np.float64 and vector.flags.c_contiguous
    np.testing.assert_array_equal(vector, [3, 1.5, 1, 2, 3, 4, 5, 0, 1, 2, 3, 4, 5, 7])
    values = LAYOUT.unpack(vector)
    assert values["order"] == 3.0 and values["gain"] == 1.5
    np.testing.assert_array_equal(values["grid"], np.arange(6.0))
    np.testing.assert_array_equal(LAYOUT.view(vector, "rest"), [7.0])
    assert LAYOUT.view(vector, "gain") == 1.5


def test_views_share_memory_with_the_vector() -> None:
    vector = LAYOUT.pack(order=1, gain=0.0, beta=[1], pair=[0, 0], grid=[0, 0], rest=[])
    LAYOUT.view(vector, "beta")[0] = 9.0
    assert vector[LAYOUT.size] == 9.0


def test_the_last_block_may_run_to_the_end() -> None:
    vector = LAYOUT.pack(order=0, gain=0.0, beta=[], pair=[1, 2], grid=[], rest=np.ones(5))
    assert LAYOUT.view(vector, "rest").size == 5


@pytest.mark.parametrize(
    ("changes", "message"),
    [
        ({"beta": [1.0]}, "beta must be 1-D with 2 entries"),
        ({"pair": [[1.0, 2.0]]}, "pair must be 1-D with 2 entries"),
        ({"gain": "fast"}, "gain must be a number"),
        ({"gain": True}, "gain must be a number"),
        ({"extra": 1.0}, "unknown: extra"),
    ],
)
def test_pack_refuses_wrong_values(changes: dict[str, object], message: str) -> None:
    values: dict[str, object] = {"order": 2, "gain": 1.0, "beta": [1, 2], "pair": [1, 2], "grid": [1, 2, 3, 4], "rest": []}
    with pytest.raises(ConfigurationError, match=message):
        LAYOUT.pack(**{**values, **changes})


def test_pack_refuses_a_missing_value() -> None:
    with pytest.raises(ConfigurationError, match="missing: rest"):
        LAYOUT.pack(order=0, gain=0.0, beta=[], pair=[1, 2], grid=[])


def test_names_must_be_distinct_and_known() -> None:
    with pytest.raises(ValueError, match="repeated: gain"):
        Layout("gain", blocks=(Block("gain"),))
    with pytest.raises(KeyError, match="no header field 'beta'"):
        LAYOUT.offset("beta")
    with pytest.raises(KeyError, match="no field or block 'nope'"):
        LAYOUT.view(np.zeros(2), "nope")
