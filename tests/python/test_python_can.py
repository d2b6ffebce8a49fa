"""python-can, as an outside client, drives `handctl serve` over SLCAN/TCP."""

import re
import subprocess
import time

import can
import pytest

from conftest import e2e_crc, encode


@pytest.fixture
def device(handctl):
    process = subprocess.Popen(
        [handctl, "serve", "--slcan", "127.0.0.1:0", "--once"],
        stdout=subprocess.PIPE,
        stderr=subprocess.PIPE,
        text=True,
    )
    line = process.stdout.readline()
    match = re.search(r"on 127\.0\.0\.1:(\d+)", line)
    assert match, f"unexpected banner {line!r}"
    yield int(match.group(1))
    try:
        process.wait(timeout=10)
    finally:
        process.kill()


def receive_until(bus, predicate, timeout=30.0):
    """Messages until `predicate` holds for the list, or fail after `timeout`
    (a guard against a hang, far above any answer's time on a busy machine)."""
    received = []
    deadline = time.monotonic() + timeout
    while not predicate(received):
        assert time.monotonic() < deadline, f"timed out with {received}"
        message = bus.recv(timeout=0.1)
        if message is not None:
            received.append(message)
    return received


def id_of(db, name):
    """The identifier of message `name` in the DBC (node 1's)."""
    return db.get_message_by_name(name).frame_id


def joint_ids(db):
    return {id_of(db, f"JointCommand{f}") for f in ("Thumb", "Index", "Middle", "Ring")}


def pot_frames(db, counter, counts):
    return [
        encode(db, f"PotSamples{g}", counter, **{f"Pot{4 * g + i:02d}": counts[4 * g + i] for i in range(4)})
        for g in range(4)
    ]


def test_pot_frames_in_joint_frames_out(db, device):
    bus = can.Bus(interface="slcan", channel=f"socket://127.0.0.1:{device}", bitrate=500000)
    try:
        frame_id, data = encode(db, "ModeCommand", 0, ModeCommand_Mode=1)
        bus.send(can.Message(arbitration_id=frame_id, data=data, is_extended_id=False))
        # Channel c at 2048 + 30 * c counts: 2.197265625 * c degrees nominally
        # (within every joint's plausible range).
        counts = [2048 + 30 * c for c in range(16)]
        for frame_id, data in pot_frames(db, 0, counts):
            bus.send(can.Message(arbitration_id=frame_id, data=data, is_extended_id=False))
        joints = lambda ms: [m for m in ms if m.arbitration_id in joint_ids(db)]
        received = receive_until(bus, lambda ms: len(joints(ms)) >= 4)
        for message in joints(received):
            assert message.dlc == 8
            assert message.data[0] == e2e_crc(db, message.arbitration_id, bytes(message.data))
            decoded = db.decode_message(message.arbitration_id, message.data)
            finger = sorted(joint_ids(db)).index(message.arbitration_id)
            name = ["Thumb", "Index", "Middle", "Ring"][finger]
            assert decoded[f"JointCommand{name}_Held"] == 0
            for joint in range(4):
                channel = 4 * finger + joint
                expected = round(30 * channel * 73.2421875 / 100) / 10  # rounded to 0.1 degree
                assert decoded[f"{name}Joint{joint}"] == pytest.approx(expected, abs=0.051)
        heartbeats = [m for m in received if m.arbitration_id == id_of(db, "Status")]
        for message in heartbeats:
            assert db.decode_message(id_of(db, "Status"), message.data)["Status_Faults"] == 0
    finally:
        bus.shutdown()


def test_a_corrupted_frame_is_reported_and_not_used(db, device):
    bus = can.Bus(interface="slcan", channel=f"socket://127.0.0.1:{device}", bitrate=500000)
    try:
        frames = pot_frames(db, 0, [3000] * 16)
        frame_id, data = frames[2]
        corrupted = bytes([data[0] ^ 0x01]) + data[1:]
        frames[2] = (frame_id, corrupted)
        for frame_id, data in frames:
            bus.send(can.Message(arbitration_id=frame_id, data=data, is_extended_id=False))
        faults = lambda ms: [m for m in ms if m.arbitration_id == id_of(db, "Fault")]
        received = receive_until(bus, lambda ms: faults(ms) and any(m.arbitration_id == id_of(db, "Status") for m in ms))
        fault = db.decode_message(id_of(db, "Fault"), faults(received)[0].data, decode_choices=True)
        assert str(fault["Fault_Code"]) == "crc-error"
        assert fault["Fault_SourceId"] == id_of(db, "PotSamples2")
        assert not [m for m in received if m.arbitration_id in joint_ids(db)]
    finally:
        bus.shutdown()


def test_two_python_can_clients_share_the_bus_and_sigterm_ends_the_server(db, handctl):
    """Two python-can buses on one `serve` at once: each sees the other's
    frames and the controller's answers, as nodes on one CAN bus; SIGTERM
    ends the server cleanly."""
    process = subprocess.Popen(
        [handctl, "serve", "--slcan", "127.0.0.1:0"],
        stdout=subprocess.PIPE,
        stderr=subprocess.PIPE,
        text=True,
    )
    try:
        line = process.stdout.readline()
        port = int(re.search(r"on 127\.0\.0\.1:(\d+)", line).group(1))
        sender = can.Bus(interface="slcan", channel=f"socket://127.0.0.1:{port}", bitrate=500000)
        watcher = can.Bus(interface="slcan", channel=f"socket://127.0.0.1:{port}", bitrate=500000)
        try:
            # Each bus opens its channel with its own SLCAN commands, which
            # the server reads when it gets to them: a frame from the
            # watcher that reaches the sender says both channels are open.
            # (Identifier 0x7F0 is no message of the DBC; the controller
            # ignores it.)
            watcher.send(can.Message(arbitration_id=0x7F0, data=b"ready", is_extended_id=False))
            receive_until(sender, lambda ms: any(m.arbitration_id == 0x7F0 for m in ms))
            frame_id, data = encode(db, "ModeCommand", 0, ModeCommand_Mode=1)
            sender.send(can.Message(arbitration_id=frame_id, data=data, is_extended_id=False))
            for frame_id, data in pot_frames(db, 0, [2048] * 16):
                sender.send(can.Message(arbitration_id=frame_id, data=data, is_extended_id=False))
            joints = lambda ms: [m for m in ms if m.arbitration_id in joint_ids(db)]
            received = receive_until(sender, lambda ms: len(joints(ms)) >= 4)
            seen = receive_until(watcher, lambda ms: len(joints(ms)) >= 4)
            # The watcher saw the sender's frames too, the sender did not
            # get its own back.
            sent = {id_of(db, name) for name in ("ModeCommand", "PotSamples0", "PotSamples1", "PotSamples2", "PotSamples3")}
            assert {m.arbitration_id for m in seen} >= sent
            assert not [m for m in received if m.arbitration_id in sent]
            assert [bytes(m.data) for m in joints(seen)] == [bytes(m.data) for m in joints(received)]
        finally:
            sender.shutdown()
            watcher.shutdown()
        process.terminate()
        assert process.wait(timeout=30) == 0
        assert "served 2 client(s)" in process.stderr.read()
    finally:
        process.kill()


def test_python_can_reads_writes_and_saves_settings(db, device):
    """python-can and cantools as the host tool: SettingRequests built from
    the DBC, each answered by one SettingResponse; a write outside its range
    refused with the reason and the value kept; a save acknowledged."""
    bus = can.Bus(interface="slcan", channel=f"socket://127.0.0.1:{device}", bitrate=500000)
    response_id = id_of(db, "SettingResponse")
    counter = [0]

    def ask(op, key, value=0):
        frame_id, data = encode(db, "SettingRequest", counter[0] % 16, SettingRequest_Op=op, SettingRequest_Key=key, SettingRequest_Value=value)
        counter[0] += 1
        bus.send(can.Message(arbitration_id=frame_id, data=data, is_extended_id=False))
        answers = receive_until(bus, lambda ms: any(m.arbitration_id == response_id for m in ms))
        message = [m for m in answers if m.arbitration_id == response_id][0]
        assert message.data[0] == e2e_crc(db, response_id, bytes(message.data))
        return db.decode_message(response_id, message.data)

    try:
        answer = ask("read", 0x10)
        assert (answer["SettingResponse_Status"], answer["SettingResponse_Value"]) == ("ok", 60)
        answer = ask("write", 0x10, 250)
        assert (answer["SettingResponse_Status"], answer["SettingResponse_Effect"]) == ("ok", "now")
        assert answer["SettingResponse_Value"] == 250
        answer = ask("write", 0x10, 5)
        assert (answer["SettingResponse_Status"], answer["SettingResponse_Value"]) == ("out-of-range", 250)
        answer = ask("write", 0x01, 4)
        assert answer["SettingResponse_Effect"] == "next-boot"
        answer = ask("write", 0x7E, 1)
        assert answer["SettingResponse_Status"] == "unknown-key"
        answer = ask("save", 0)
        assert (answer["SettingResponse_Op"], answer["SettingResponse_Status"]) == ("save", "ok")
        answer = ask("next", 0x00)
        assert (answer["SettingResponse_Key"], answer["SettingResponse_Value"]) == (0x01, 4)
    finally:
        bus.shutdown()
