"""The Rerun recordings of `handctl sim --rerun` and `handctl monitor`,
read back with Rerun's own Python SDK (pinned to the Rust SDK's version,
tests/python/requirements-view.txt): the entity paths of docs/view.md, one
row per sample, the values equal to the JSON report's, and a monitor of a
run's candump log giving that run's recording.

HANDCTL_VIEW_BIN is handctl built with the `rerun` feature; without it (or
without the SDK) these are skipped, unless HANDCTL_REQUIRE_VIEW is set
(.ci/run's view step sets both)."""

import json
import os
import subprocess

import pytest

try:
    from rerun.experimental import RrdReader
except ImportError:
    RrdReader = None

VIEW_BIN = os.environ.get("HANDCTL_VIEW_BIN")
if RrdReader is None or not VIEW_BIN:
    assert "HANDCTL_REQUIRE_VIEW" not in os.environ, "HANDCTL_REQUIRE_VIEW is set without rerun-sdk or HANDCTL_VIEW_BIN"
    pytestmark = pytest.mark.skip(reason="needs rerun-sdk and HANDCTL_VIEW_BIN (handctl built with --features rerun)")

FINGERS = ("thumb", "index", "middle", "ring")
#: Columns that differ between two writes of the same data.
UNIQUE = ("log_time", "rerun.controls.RowId")


def entities(path):
    """Every entity's rows, each a dict of its columns (times as integers)."""
    out = {}
    for chunk in RrdReader(path).stream():
        batch = chunk.to_record_batch()
        names = [n for n in batch.schema.names if n not in UNIQUE]
        columns = {}
        for name in names:
            column = batch.column(name)
            if str(column.type).startswith(("timestamp", "duration")):
                column = column.cast("int64")
            columns[name] = column.to_pylist()
        rows = out.setdefault(chunk.entity_path, [])
        rows.extend({k: v[i] for k, v in columns.items()} for i in range(batch.num_rows))
    return out


def values(rows):
    """`sample -> scalar` of a Scalars entity."""
    return {row["sample"]: row["Scalars:scalars"][0] for row in rows}


def sim(tmp_path, *args):
    recording = tmp_path / "run.rrd"
    log = tmp_path / "run.log"
    result = subprocess.run(
        [VIEW_BIN, "sim", *args, "--json", "--rerun", str(recording), "--log", str(log)],
        capture_output=True,
        text=True,
        timeout=300,
    )
    assert result.returncode in (0, 1), result.stderr
    return json.loads(result.stdout), entities(recording), log


def test_the_default_scenario_s_recording_has_every_entity_and_the_report_s_values(tmp_path):
    report, recording, _ = sim(tmp_path)
    assert report["passed"]
    for finger in FINGERS:
        for joint in range(4):
            for kind in ("commanded", "truth"):
                assert f"/joints/{kind}/{finger}/q{joint}" in recording
        for kind in ("commanded", "truth"):
            for part in ("", "/joints", "/tip"):
                assert f"/hand/{kind}/{finger}{part}" in recording
        assert f"/joints/held/{finger}" in recording
    for channel in range(16):
        assert len(recording[f"/exoskeleton/counts/{channel:02d}"]) == report["samples"]
    assert len(recording["/status/mode"]) == report["heartbeats"]
    commanded = sum(len(recording[f"/joints/commanded/{f}/q0"]) for f in FINGERS)
    assert commanded == report["joint_frames"]
    # The judge's largest error, recomputed from the recording.
    worst = 0.0
    for finger in FINGERS:
        for joint in range(4):
            command = values(recording[f"/joints/commanded/{finger}/q{joint}"])
            truth = values(recording[f"/joints/truth/{finger}/q{joint}"])
            worst = max(worst, max(abs(v - truth[s]) for s, v in command.items()))
    assert worst == pytest.approx(report["max_error_deg"], abs=1e-9)


def test_the_box_grasp_s_recording_has_the_object_and_the_tracker_s_errors(tmp_path):
    report, recording, _ = sim(tmp_path, "scenarios/grasp/box-translation.toml")
    for path in ("/hand/object/tracked", "/hand/object/truth", "/hand/object/tracked/shape", "/hand/object/truth/shape"):
        assert path in recording, path
    errors = [row["Scalars:scalars"][0] for row in recording["/grasp/error/position_mm"]]
    assert len(errors) == report["steps"]
    assert max(errors) == pytest.approx(report["worst_position_mm"], abs=1e-9)
    orientation = [row["Scalars:scalars"][0] for row in recording["/grasp/error/orientation_deg"]]
    assert max(orientation) == pytest.approx(report["worst_orientation_deg"], abs=1e-9)
    assert len(recording["/grasp/tracked/pitch"]) >= report["steps"]


def test_a_monitor_of_a_run_s_candump_log_is_that_run_s_recording(tmp_path):
    _, run, log = sim(tmp_path)
    monitored = tmp_path / "monitor.rrd"
    result = subprocess.run(
        [VIEW_BIN, "monitor", str(log), "--rerun", str(monitored)], capture_output=True, text=True, timeout=120
    )
    assert result.returncode == 0, result.stderr
    monitor = entities(monitored)
    # Everything but what only the simulator knows, and the recording's
    # own properties (its start time).
    only_run = ("/joints/truth", "/hand/truth", "/__properties")
    from_frames = {p: rows for p, rows in run.items() if not p.startswith(only_run)}
    monitor = {p: rows for p, rows in monitor.items() if not p.startswith("/__properties")}
    key = lambda row: (row.get("sample") or 0, row.get("time") or 0)
    assert set(from_frames) == set(monitor)
    for path, rows in from_frames.items():
        assert sorted(rows, key=key) == sorted(monitor[path], key=key), path
