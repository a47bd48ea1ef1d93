"""Smoke runs of the benchmark scripts (tiny sizes), so that they never rot. Timings are not checked here."""

from __future__ import annotations

import importlib.util
import json
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent


def _load(name: str):
    spec = importlib.util.spec_from_file_location(name, ROOT / "benchmarks" / f"{name}.py")
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    return module


def test_dynamics_benchmark_smoke(tmp_path):
    result = _load("bench_dynamics").main(["--sizes", "1", "3", "--repeats", "1", "--out", str(tmp_path)])
    saved = json.loads((tmp_path / "dynamics.json").read_text())
    assert saved["rows"] == json.loads(json.dumps(result["rows"]))
    exact = [r for r in result["rows"] if r["model"] in ("mimic", "helical")]
    assert exact and all(r["max_relative_error"] < 1e-9 for r in exact)
    assert (tmp_path / "dynamics.md").read_text().startswith("| N |")


def test_all_benchmarks_quick_smoke(tmp_path):
    import sys

    sys.path.insert(0, str(ROOT / "benchmarks"))
    try:
        assert _load("run_all").main(["--quick", "--out", str(tmp_path)]) == 0
    finally:
        sys.path.remove(str(ROOT / "benchmarks"))
    report = (tmp_path / "report.md").read_text()
    for name in ("bench_dynamics", "bench_kinematics", "bench_control", "bench_closed_loop"):
        assert f"## {name}" in report
    for name in ("kinematics", "control", "closed_loop"):
        saved = json.loads((tmp_path / f"{name}.json").read_text())
        assert saved["verdict"] in ("met", "missed") and saved["info"]["pinocchio"]
