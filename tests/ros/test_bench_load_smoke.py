"""scripts/bench_load.py stays runnable: a 2-second, 160 x 120 run (bounded like the real
one) of the default pipeline (classical matcher, robot mode) must publish every frame, report
every full chunk on ~/alignment (ok once the belief localizes, a tracker state before) and
report the figures. No timing is asserted (benchmarks measure speed; tests do not)."""

from __future__ import annotations

import json
import subprocess
import sys

from conftest import REPO, binary_path


def test_bench_load_short_run(loopback_only, tmp_path):
    out = tmp_path / "load.json"
    proc = subprocess.run(
        [sys.executable, str(REPO / "scripts" / "bench_load.py"), "--seconds", "2",
         "--rate", "30", "--width", "160", "--height", "120", "--max-views", "5",
         "--distinct-views", "6", "--drain-seconds", "15", "--domain-id", "78",
         "--binary", str(binary_path()), "--out", str(out)],
        capture_output=True, text=True, timeout=180)
    assert proc.returncode == 0, proc.stderr[-3000:]
    result = json.loads(out.read_text())
    assert result["published_views"] == 60
    assert result["node_alive_at_end"]
    assert result["config"]["tracker"] == "on"
    statuses = set(result["alignment_status"])
    assert result["alignments"] >= 10 and "ok" in statuses, statuses
    states = {s.split(":")[0] for s in statuses - {"ok"}}
    assert states <= {"NOT_LOCALIZED", "AMBIGUOUS"}, statuses
    assert result["chunk_latency_ms"]["count"] == result["alignments"]
    accounted = (result["views_in_chunks"] + result["views_pending_in_last_chunk"]
                 + result["dropped_views"])
    assert accounted == 60 and 0 <= result["dropped_views"] <= 5
    assert result["latency_ms"]["count"] >= 1 and result["latency_ms"]["p50"] > 0
    assert len(result["samples"]) >= 2 and result["rss_mb"]["hwm_at_end"] > 0
