"""agir.sweep: an experiment's runs as Ray tasks give the summary `agir repro` gives.

Starts Ray on this machine only (2 CPUs, no dashboard) and runs a 4-run smoke sweep of
`agir repro dowham`; then the same runs sequentially with the `agir` binary (AGIR_BIN, or
`agir` on PATH), and compares the summaries (all but the command line and the speed).
"""

import json
import os
import shutil
import subprocess

import pytest

import agir.sweep

OPTIONS = dict(scale="smoke", seeds=2, methods="count,none", frames=12800)


def _agir_bin():
    path = os.environ.get("AGIR_BIN") or shutil.which("agir")
    if not path or not os.path.exists(path):
        if os.environ.get("AGIR_REQUIRE_RAY"):
            pytest.fail(f"AGIR_REQUIRE_RAY is set but the agir binary is missing: {path}")
        pytest.skip("no agir binary: set AGIR_BIN to target/<profile>/agir")
    return path


def _ray():
    if os.environ.get("AGIR_REQUIRE_RAY"):
        import ray

        return ray
    return pytest.importorskip("ray")


def _comparable(summary):
    summary = dict(summary)
    summary.pop("command")
    for method in summary["methods"].values():
        method["metrics"].pop("frames_per_sec", None)
    return summary


def test_plan_lists_the_runs_and_refuses_bad_options(tmp_path):
    sweep = agir.sweep.plan("dowham", out=str(tmp_path / "x"), **OPTIONS)
    runs = sweep.runs()
    assert [(m, s) for m, s, _ in runs] == [("count", 0), ("count", 1), ("none", 0), ("none", 1)]
    assert runs[0][2] == str(tmp_path / "x" / "count" / "seed0")
    assert sweep.finished() == [False] * 4
    with pytest.raises(ValueError, match="unknown method"):
        agir.sweep.plan("dowham", methods="dowam")
    with pytest.raises(ValueError, match="cannot be swept"):
        agir.sweep.plan("isr")
    with pytest.raises(ValueError, match="unknown field"):
        agir.sweep.plan("dowham", seed=3)
    with pytest.raises(RuntimeError, match="train them first"):
        sweep.report()


def test_a_ray_sweep_writes_the_summary_agir_repro_writes(tmp_path):
    ray = _ray()
    binary = _agir_bin()
    out = tmp_path / "sweep"
    lines = agir.sweep.run(
        "dowham",
        out=str(out),
        ray_init=dict(
            num_cpus=2,
            include_dashboard=False,
            _node_ip_address="127.0.0.1",
            log_to_driver=False,
        ),
        **OPTIONS,
    )
    assert not ray.is_initialized(), "the sweep shuts down the Ray it started"
    assert any("count" in line for line in lines)
    assert (out / "summary.json").exists() and (out / "learning-curves.png").exists()
    # Finished runs are skipped: a second sweep trains nothing and reports the same.
    again = agir.sweep.plan("dowham", out=str(out), **OPTIONS)
    assert again.finished() == [True] * 4
    sequential = tmp_path / "repro"
    subprocess.run(
        [
            binary, "repro", "dowham", "--scale", "smoke", "--seeds", "2",
            "--methods", "count,none", "--frames", "12800", "--out", str(sequential),
        ],
        check=True,
        capture_output=True,
    )
    ours = json.loads((out / "summary.json").read_text())
    theirs = json.loads((sequential / "summary.json").read_text())
    assert _comparable(ours) == _comparable(theirs)
    # Without a shared file system: runs train in each worker's own directory and come back
    # to the driver as archives; the same summary.
    gathered = tmp_path / "gathered"
    agir.sweep.run(
        "dowham",
        out=str(gathered),
        gather=True,
        ray_init=dict(num_cpus=2, include_dashboard=False, _node_ip_address="127.0.0.1",
                      log_to_driver=False),
        **OPTIONS,
    )
    assert (gathered / "none" / "seed1" / "metrics.csv").exists()
    assert _comparable(json.loads((gathered / "summary.json").read_text())) == _comparable(ours)
