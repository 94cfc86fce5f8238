"""benchmarks/failure_breakdown.py: each failed episode lands in the class that explains it."""

from __future__ import annotations

import importlib.util
from pathlib import Path

SCRIPT = Path(__file__).resolve().parents[1] / "benchmarks" / "failure_breakdown.py"
spec = importlib.util.spec_from_file_location("failure_breakdown", SCRIPT)
assert spec is not None and spec.loader is not None
failure_breakdown = importlib.util.module_from_spec(spec)
spec.loader.exec_module(failure_breakdown)


def _record(success: bool, k: int = 3, stalled: bool = False, seen: int | None = 3) -> dict:
    record = {"success": success, "num_objects": k, "stalled": stalled}
    if seen is not None:
        record["seen"] = seen
    return record


def test_classes() -> None:
    assert failure_breakdown.failure_class(_record(True)) is None
    assert failure_breakdown.failure_class(_record(False, stalled=True, seen=1)) == "stalled"
    assert failure_breakdown.failure_class(_record(False, seen=2)) == "never seen"
    assert failure_breakdown.failure_class(_record(False, seen=3)) == "seen, not reached"
    assert failure_breakdown.failure_class(_record(False, seen=None)) == "unknown"


def test_breakdown_counts_per_k() -> None:
    cells = failure_breakdown.breakdown([_record(True, k=1, seen=1), _record(False, k=1, seen=0), _record(False, k=2, seen=2)])
    assert cells[1]["episodes"] == 2 and cells[1]["successes"] == 1 and cells[1]["never seen"] == 1
    assert cells[2]["seen, not reached"] == 1
