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


@pytest.mark.parametrize("scenario", ["scenarios/grasp/box-translation.toml", "scenarios/grasp/free-cylinder.toml"])
def test_a_grasp_s_recording_has_the_object_its_contacts_and_the_tracker_s_errors(tmp_path, scenario):
    import math

    report, recording, _ = sim(tmp_path, scenario)
    for path in ("/hand/object/tracked", "/hand/object/truth", "/hand/object/tracked/shape", "/hand/object/truth/shape"):
        assert path in recording, path
    errors = [row["Scalars:scalars"][0] for row in recording["/grasp/error/position_mm"]]
    assert len(errors) == report["steps"]
    assert max(errors) == pytest.approx(report["worst_position_mm"], abs=1e-9)
    orientation = [row["Scalars:scalars"][0] for row in recording["/grasp/error/orientation_deg"]]
    assert max(orientation) == pytest.approx(report["worst_orientation_deg"], abs=1e-9)
    assert len(recording["/grasp/tracked/pitch"]) >= report["steps"]
    # The tracked shape is drawn at the initial grasp's estimate.
    (shape,) = recording["/hand/object/tracked/shape"]
    drawn = shape.get("Cylinders3D:radii") or [2 * h[1] for h in shape["Boxes3D:half_sizes"]]
    assert drawn[0] == pytest.approx(report["dimension_mm"], abs=0.01)
    # The true contacts lie on the true surface, one per tracked step...
    truth = {row["sample"]: row["Points3D:positions"] for row in recording["/hand/object/truth/contacts"]}
    assert len(truth) == report["steps"]
    true_dimension = report["true_dimension_mm"]
    for points in truth.values():
        for finger, (x, y, z) in enumerate(points):
            if "Boxes3D:half_sizes" in shape:
                assert y == pytest.approx(true_dimension / 2 if finger == 0 else -true_dimension / 2, abs=1e-4)
            else:
                assert math.hypot(x, y) == pytest.approx(true_dimension, abs=1e-4)
    # ...and the tracked ones, from the frames alone (the fingertips'
    # kinematics against the tracked surface), lie near them: in the
    # object's frame they differ by the tracker's errors, a few tenths of a
    # millimetre.
    tracked = {row["sample"]: row["Points3D:positions"] for row in recording["/hand/object/tracked/contacts"]}
    assert len(tracked) == report["steps"]
    worst = max(max(math.dist(a, b) for a, b in zip(truth[s], points)) for s, points in tracked.items())
    assert 0.0 < worst < 1.0


@pytest.mark.parametrize("scenario", [None, "scenarios/grasp/box-translation.toml"])
def test_a_monitor_of_a_run_s_candump_log_is_that_run_s_recording(tmp_path, scenario):
    _, run, log = sim(tmp_path, *([scenario] if scenario else []))
    monitored = tmp_path / "monitor.rrd"
    result = subprocess.run(
        [VIEW_BIN, "monitor", str(log), "--rerun", str(monitored)], capture_output=True, text=True, timeout=120
    )
    assert result.returncode == 0, result.stderr
    monitor = entities(monitored)
    # Everything but what only the simulator knows, and the recording's
    # own properties (its start time).
    only_run = ("/joints/truth", "/hand/truth", "/hand/object/truth", "/grasp/error", "/__properties")
    from_frames = {p: rows for p, rows in run.items() if not p.startswith(only_run)}
    monitor = {p: rows for p, rows in monitor.items() if not p.startswith("/__properties")}
    if scenario:
        assert "/hand/object/tracked/contacts" in monitor
    key = lambda row: (row.get("sample") or 0, row.get("time") or 0)
    assert set(from_frames) == set(monitor)
    for path, rows in from_frames.items():
        assert sorted(rows, key=key) == sorted(monitor[path], key=key), path


def run_json(tmp_path, *args):
    recording = tmp_path / "out.rrd"
    result = subprocess.run(
        [VIEW_BIN, *args, "--json", "--rerun", str(recording)], capture_output=True, text=True, timeout=300
    )
    assert result.returncode == 0, result.stderr
    return json.loads(result.stdout), entities(recording)


PLAN_FINGERS = ("index", "middle", "ring", "little")


@pytest.mark.parametrize("plan", ["plans/parallel.toml", "plans/inclined.toml"])
def test_a_plan_s_recording_closes_each_finger_onto_the_planned_posture(tmp_path, plan):
    import math
    import tomllib

    report, recording = run_json(tmp_path, "plan", plan)
    for path in ("/plan/object", "/plan/object/shape", "/plan/palm"):
        assert path in recording, path
    with open(plan, "rb") as f:
        obj = tomllib.load(f)["object"]
    beta = math.radians(obj["inclination_deg"])
    axis = (-math.sin(beta), math.cos(beta), 0.0)
    centre = (obj["x_mm"], 0.0, obj["z_mm"])

    def from_axis(p):
        v = [p[i] - centre[i] for i in range(3)]
        along = sum(v[i] * axis[i] for i in range(3))
        return math.sqrt(max(0.0, sum(c * c for c in v) - along * along))

    for finger, planned in zip(PLAN_FINGERS, report["fingers"]):
        assert f"/plan/spirals/{finger}" in recording
        assert f"/plan/fingers/{finger}/joints" in recording
        joints = {j: values(recording[f"/plan/joints/{finger}/{j}"]) for j in ("mcp", "pip", "dip")}
        assert all(len(v) == report["samples"] for v in joints.values())
        last = report["samples"] - 1
        # The trajectory ends in the planned posture (DIP = 2/3 PIP all along).
        for j, angle in zip(("mcp", "pip", "dip"), planned["angles_deg"]):
            assert joints[j][last] == pytest.approx(angle, abs=1e-6), (finger, j)
        assert all(abs(joints["dip"][s] - 2 / 3 * joints["pip"][s]) < 1e-6 for s in joints["pip"])
        # The drawn finger, in 3-D, lies where the planner's sections put it:
        # its joints' distances from the object's axis are the report's.
        rows = recording[f"/plan/fingers/{finger}"]
        final = next(r for r in rows if r["sample"] == last)
        strip = final["LineStrips3D:strips"][0]
        for point, distance in zip(strip, planned["distances_mm"]):
            assert from_axis(point) == pytest.approx(distance, abs=2e-3), finger
        # The spiral ends at the fingertip of the final posture.
        spiral = recording[f"/plan/spirals/{finger}"][0]["LineStrips3D:strips"][0]
        assert math.dist(spiral[-1], strip[-1]) < 0.05, finger


def test_a_circle_configuration_s_recording_holds_the_configuration_at_each_root(tmp_path):
    report, recording = run_json(tmp_path, "circles", "examples/circles/trio.toml")
    roots = report["roots"]
    assert roots
    logged = {row["root"]: row["Scalars:scalars"][0] for row in recording["/circles/root/r_mm"]}
    assert logged == {k: root["r_mm"] for k, root in enumerate(roots)}
    for name in ("T", "R", "I", "O"):
        assert len(recording[f"/circles/configuration/{name}"]) == len(roots), name
    for equation in (3, 4, 5):
        samples = recording[f"/circles/residual/eq{equation}"]
        assert 0 < len(samples) <= 1201
        # Each simple root of the equation shows as a sign change of the
        # sampled residual beside it, unless a pole lies within a sample of
        # it (eq. 5's root at 14.12 mm, 0.08 mm from a pole: both between
        # two samples, the sign changes twice).
        series = sorted((row["r_um"], row["Scalars:scalars"][0]) for row in samples)
        spacing = (report["r_range_mm"][1] - report["r_range_mm"][0]) / 1200
        checked = 0
        for root in roots:
            if root["equation"] != equation or root["kind"] != "simple":
                continue
            if any(abs(pole - root["r_mm"]) < 2 * spacing for pole in report["poles"]):
                continue
            before = [v for r, v in series if r <= root["r_mm"] * 1000]
            after = [v for r, v in series if r > root["r_mm"] * 1000]
            assert before[-1] * after[0] <= 0, (equation, root)
            checked += 1
        assert checked > 0, equation


def viewer_or_skip():
    """scripts/view/screenshot.py, where Chromium and Playwright are here."""
    import pathlib
    import sys

    sys.path.insert(0, str(pathlib.Path(__file__).resolve().parents[2] / "scripts" / "view"))
    import screenshot as viewer

    if viewer.chromium() is None:
        assert "HANDCTL_REQUIRE_BROWSER" not in os.environ, "HANDCTL_REQUIRE_BROWSER is set and there is no Chromium"
        pytest.skip("no Chromium (apt-get install -y chromium)")
    pytest.importorskip("playwright")
    return viewer


def test_the_web_viewer_shows_the_box_grasp_s_recording_in_headless_chromium(tmp_path):
    """Rerun's web viewer, served the box grasp's .rrd and handctl's
    blueprint, in headless Chromium (WebGL on SwiftShader): the page
    settles showing the tracked box in the 3-D view. The screenshot is
    kept in out/ (docs/figures/box-grasp-viewer.png is the same command's,
    scripts/view/screenshot.py)."""
    import pathlib

    viewer = viewer_or_skip()
    recording = tmp_path / "box.rrd"
    blueprint = tmp_path / "handctl.rbl"
    report = json.loads(viewer.record(VIEW_BIN, "scenarios/grasp/box-translation.toml", recording))
    # (Its verdict, the tracker's orientation bound, is not this test's.)
    assert report["steps"] > 0, report
    viewer.grasp_blueprint(collapse_panels=True).save("handctl sim", blueprint)
    out = pathlib.Path("out") / "box-grasp-viewer.png"
    out.parent.mkdir(exist_ok=True)
    png = viewer.screenshot(recording, blueprint, out, timeout=300, ready=viewer.tracked_box_drawn)
    assert png.startswith(b"\x89PNG") and viewer.tracked_box_drawn(png)


def test_a_run_streamed_with_rerun_connect_shows_in_the_web_viewer(tmp_path):
    """`handctl sim --rerun-connect URL` streams the box grasp to a running
    Rerun server (`rerun --serve-web`, which keeps what it was sent for
    late viewers), and the web viewer reading that server shows the
    tracked box: the live path, end to end."""
    viewer = viewer_or_skip()
    with viewer.Server() as server:
        result = subprocess.run(
            [VIEW_BIN, "sim", "scenarios/grasp/box-translation.toml", "--json", "--rerun-connect", server.grpc_url],
            capture_output=True,
            text=True,
            timeout=600,
        )
        assert result.returncode in (0, 1), result.stderr
        assert json.loads(result.stdout)["steps"] > 0
        viewer.grasp_blueprint(collapse_panels=True).connect_grpc("handctl sim", url=server.grpc_url)
        png = viewer.capture(server, tmp_path / "live.png", timeout=300, ready=viewer.tracked_box_drawn)
    assert viewer.tracked_box_drawn(png)


# The server is stopped before it closes the file, which then has no footer.
@pytest.mark.filterwarnings("ignore:RRD file has no footer")
def test_rerun_spawn_starts_the_viewer_on_the_path_and_streams_the_run_to_it(tmp_path):
    """`handctl sim --rerun-spawn` starts the `rerun` program on the PATH and
    streams the run to it. There is no display here, so the `rerun` found
    first is a shim that runs Rerun's own program with the arguments the
    SDK gave it, plus `--save FILE`: the server then writes what it is sent
    to FILE instead of showing it. That file holds the recording
    `--rerun FILE` writes, entity for entity and row for row."""
    import shutil
    import sys
    import time

    real = shutil.which("rerun") or str(__import__("pathlib").Path(sys.executable).with_name("rerun"))
    shim_dir = tmp_path / "bin"
    shim_dir.mkdir()
    saved = tmp_path / "spawned.rrd"
    args = tmp_path / "args"
    shim = shim_dir / "rerun"
    # (Its output goes to a file: the server outlives handctl, and would
    # hold the pipes this test reads handctl's output from.)
    log = tmp_path / "rerun.log"
    shim.write_text(f'#!/bin/sh\necho "$@" > {args}\nexec {real} "$@" --save {saved} > {log} 2>&1 < /dev/null\n')
    shim.chmod(0o755)
    env = dict(os.environ, PATH=f"{shim_dir}:{os.environ['PATH']}", HOME=str(tmp_path))
    try:
        result = subprocess.run(
            [VIEW_BIN, "sim", "--json", "--rerun-spawn"], capture_output=True, text=True, timeout=300, env=env
        )
        assert result.returncode == 0, result.stderr
        report = json.loads(result.stdout)
        # The server writes what it was sent as it comes; wait until the
        # last sample's frames are in (or give up after a minute).
        deadline = time.monotonic() + 60
        while True:
            spawned = entities(saved) if saved.exists() else {}
            counts = spawned.get("/exoskeleton/counts/15", [])
            if len(counts) >= report["samples"] or time.monotonic() > deadline:
                break
            time.sleep(0.5)
    finally:
        subprocess.run(["pkill", "-f", str(saved)], capture_output=True)
    assert "--port" in args.read_text()
    _, written, _ = sim(tmp_path)
    own = lambda recording: {p: rows for p, rows in recording.items() if not p.startswith("/__properties")}
    spawned, written = own(spawned), own(written)
    key = lambda row: (row.get("sample") or 0, row.get("time") or 0)
    assert set(spawned) == set(written)
    for path, rows in written.items():
        assert sorted(rows, key=key) == sorted(spawned[path], key=key), path
