"""summary.json is strict JSON: figures that do not exist for a run are null, not NaN."""

import json
import math

from cocarry.run.report import json_ready


def test_non_finite_figures_become_null() -> None:
    summary = {"load_share_robot": math.nan, "wbc_tick_ms": {"median": 0.2, "p99": math.inf}}
    text = json.dumps(json_ready(summary), allow_nan=False)
    assert json.loads(text) == {
        "load_share_robot": None,
        "wbc_tick_ms": {"median": 0.2, "p99": None},
    }
