"""The decoded-climb sample: built from the raw BAW3AK frames, loadable, a climb, small."""

from __future__ import annotations

from pathlib import Path

import pandas as pd
import pytest

from core.flight import CANONICAL, load_flight
from scripts.build_decoded_climb import BAW3AK, _write_attribution, build_decoded_climb


@pytest.mark.skipif(not BAW3AK.exists(), reason="../shared/data not present")
def test_build_decoded_climb_writes_a_loadable_climb(tmp_path: Path) -> None:
    out = build_decoded_climb(tmp_path)
    assert out == tmp_path / "climb_BAW3AK_LFBO.csv"
    assert out.stat().st_size < 3_000_000
    raw = pd.read_csv(out)
    assert set(raw.columns) <= set(CANONICAL)
    table = load_flight(out).frame
    assert len(table) == len(raw)  # nothing dropped on reload
    assert table["altitude"].iloc[0] < 1000 and table["altitude"].max() >= 33900
    minute = table.groupby(table["timestamp"] // 60)["altitude"].median()
    assert (minute.diff().dropna() > -100).all()
    assert (table["nacp"] == 9).all() and (table["nacv"] == 1).all()
    airborne = table[table["altitude"] > 1000]
    assert (airborne["tas"].notna() & airborne["heading"].notna()).mean() > 0.6
    text = (tmp_path / "ATTRIBUTION.md").read_text()
    assert "xoolive/traffic" in text and "8286f88" in text and "MIT" in text
    _write_attribution(tmp_path, out.name, len(raw))  # a rebuild replaces its section
    assert (tmp_path / "ATTRIBUTION.md").read_text() == text
