"""The report's explanation of stuck trials, on constructed trial summaries."""

from __future__ import annotations

import pytest

from arq_bench.report.compare import _stuck


def test_stuck_trials_are_explained_from_their_end_states():
    summaries = [
        {"outcome": "stuck", "in_contact_at_end": True, "end_position_m": [1.0, 0.0, 1.0],
         "target": [0.7, 0.4, 1.0], "intensity": 0.5},  # 0.5 m from its target, still touching
        {"outcome": "stuck", "in_contact_at_end": False, "end_position_m": [0.0, 0.0, 1.0],
         "target": [0.0, 0.0, 1.0], "intensity": 0.3},
        {"outcome": "recovered", "in_contact_at_end": True, "intensity": 0.9},  # not counted
    ]
    (text,) = _stuck({"summaries": summaries})
    assert text.startswith("2 trial(s) ended stuck, 1 of them still touching the obstacle")
    assert "0.50 m on average from the recovery target" in text
    assert "C_B 0.30–0.50" in text


@pytest.mark.parametrize("summaries", [[], [{"outcome": "recovered"}]])
def test_no_stuck_trial_no_explanation(summaries):
    assert _stuck({"summaries": summaries}) == []
