"""cantools decodes the candump log the simulator writes, and the log obeys
the protocol: every frame in the DBC, every CRC right, every alive counter
advancing by one per message."""

import json
import subprocess
import sys

import can

from conftest import e2e_crc


def test_cantools_decodes_the_simulator_log(db, handctl, tmp_path):
    log = tmp_path / "run.log"
    result = subprocess.run([handctl, "sim", "--json", "--log", str(log)], capture_output=True, text=True, timeout=120)
    assert result.returncode == 0, result.stderr
    report = json.loads(result.stdout)
    assert report["passed"]

    counters = {}
    kinds = {}
    for message in can.CanutilsLogReader(str(log)):
        decoded = db.decode_message(message.arbitration_id, message.data)
        name = db.get_message_by_frame_id(message.arbitration_id).name
        kinds[name] = kinds.get(name, 0) + 1
        assert message.data[0] == e2e_crc(db, message.arbitration_id, bytes(message.data)), name
        counter = decoded[f"{name}_AliveCounter"]
        if name in counters:
            assert counter == (counters[name] + 1) % 16, f"{name} counter {counters[name]} -> {counter}"
        counters[name] = counter
        if name.startswith("JointCommand"):
            finger = name.removeprefix("JointCommand")
            for joint in range(4):
                assert -180 <= decoded[f"{finger}Joint{joint}"] <= 180

    assert kinds["PotSamples0"] == report["samples_sent"]
    assert sum(v for k, v in kinds.items() if k.startswith("JointCommand")) == report["joint_frames"] == 800
    assert kinds["Status"] == report["heartbeats"]
    assert "Fault" not in kinds


def test_cantools_cli_decodes_a_log(db, handctl, tmp_path):
    log = tmp_path / "run.log"
    subprocess.run([handctl, "sim", "--log", str(log)], check=True, capture_output=True, timeout=120)
    out = subprocess.run(
        [sys.executable, "-m", "cantools", "decode", "--single-line", str(db_path())],
        input=log.read_text(),
        capture_output=True,
        text=True,
        check=True,
    ).stdout
    lines = out.splitlines()
    assert len(lines) == len(log.read_text().splitlines())
    assert all(" :: " in line for line in lines), [l for l in lines if " :: " not in l][:3]


def db_path():
    from conftest import ROOT

    return ROOT / "can" / "handctl.dbc"


def test_a_node_s_dbc_decodes_that_node_s_log(handctl, tmp_path):
    """`handctl dbc --node 3` writes node 3's DBC, and cantools decodes with it
    the log of `handctl sim --node 3`: every frame is in it, every CRC right
    for that node's data IDs."""
    import cantools

    dbc = tmp_path / "node3.dbc"
    result = subprocess.run([handctl, "dbc", "--node", "3", "--out", str(dbc)], capture_output=True, text=True, timeout=60)
    assert result.returncode == 0, result.stderr
    db = cantools.database.load_file(str(dbc))
    log = tmp_path / "node3.log"
    result = subprocess.run([handctl, "sim", "--node", "3", "--json", "--log", str(log)], capture_output=True, text=True, timeout=120)
    assert result.returncode == 0, result.stderr
    report = json.loads(result.stdout)
    assert report["passed"] and report["node"] == 3
    kinds = {}
    for message in can.CanutilsLogReader(str(log)):
        name = db.get_message_by_frame_id(message.arbitration_id).name
        db.decode_message(message.arbitration_id, message.data)
        assert message.data[0] == e2e_crc(db, message.arbitration_id, bytes(message.data)), name
        kinds[name] = kinds.get(name, 0) + 1
    assert kinds["PotSamples0"] == report["samples_sent"]
    assert sum(v for k, v in kinds.items() if k.startswith("JointCommand")) == report["joint_frames"] == 800
    assert db.get_message_by_name("Status").frame_id == 0x00B
