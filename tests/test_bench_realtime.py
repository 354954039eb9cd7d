"""bench.realtime: the paced-against-unpaced measurement (pooled frames, the ratio of p99s, the lateness criterion)
and its table written between the page's markers; the flights replaced by fakes (the measurement itself is
`make bench`'s, not a timed test)."""

from pathlib import Path

import numpy as np
import pytest

from bench import realtime
from inflow_core.cli.tables import replace_between


def _fake_fly(paced_scale: float, late: int):
    calls = []

    def fly(is_paced, duration_s, work, fmu_cache):
        calls.append(is_paced)
        frames = np.linspace(100.0, 200.0, 101) * (paced_scale if is_paced else 1.0)
        summary = {"exit_reason": "completed"}
        if is_paced:
            summary["realtime"] = {"late_frames": late, "max_lateness_us": 1500.0 if late else 300.0,
                                   "scheduler": "SCHED_FIFO", "cpu": 1, "why": None}  # fmt: skip
        return {"summary": summary, "frame_us": frames}

    return fly, calls


@pytest.mark.parametrize(("scale", "late", "ratio_met", "late_met"), [(1.1, 0, True, True), (1.3, 2, False, False)])
def test_the_runs_alternate_and_the_criteria_follow_the_pooled_p99s(monkeypatch, scale, late, ratio_met, late_met):
    fly, calls = _fake_fly(scale, late)
    monkeypatch.setattr(realtime, "fly", fly)
    m = realtime.measure(runs=3, duration_s=1.0)
    assert calls == [False, True] * 3  # alternating, so a passing load falls on both kinds
    assert m["frame_us"]["unpaced"]["frames"] == 303
    assert m["p99_ratio"] == pytest.approx(scale, rel=1e-12)
    assert m["late_frames"] == 3 * late
    assert m["met"] == {"p99_ratio": ratio_met, "late": late_met}
    text = realtime.markdown(m)
    assert ("not met" in text) == (not ratio_met) and "SCHED_FIFO" in text


def test_the_table_goes_between_the_markers_and_nothing_else_moves(tmp_path: Path):
    doc = tmp_path / "p.md"
    doc.write_text(f"# head\n\n{realtime.BEGIN}\nold\n{realtime.END}\n\ntail\n")
    replace_between(doc, realtime.BEGIN, realtime.END, "new table\n")
    assert doc.read_text() == f"# head\n\n{realtime.BEGIN}\nnew table\n{realtime.END}\n\ntail\n"
    doc.write_text("no markers\n")
    with pytest.raises(ValueError, match="found 0 and 0"):
        replace_between(doc, realtime.BEGIN, realtime.END, "x")
