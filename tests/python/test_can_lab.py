"""python-can, cantools and can-utils against handctl on the kernel's CAN
stack: `vcan0` in the CAN lab's guest (scripts/can-lab.sh). Without vcan0
these are skipped, unless HANDCTL_REQUIRE_SOCKETCAN is set (the lab sets
it). HANDCTL_BIN is the lab's handctl, built with the socketcan feature."""

import json
import os
import pathlib
import signal
import subprocess
import time

import can
import pytest

from conftest import e2e_crc, encode
from test_python_can import id_of, joint_ids, pot_frames

HAVE_VCAN = pathlib.Path("/sys/class/net/vcan0").exists()

if not HAVE_VCAN:
    assert "HANDCTL_REQUIRE_SOCKETCAN" not in os.environ, "HANDCTL_REQUIRE_SOCKETCAN is set and there is no vcan0"
    pytestmark = pytest.mark.skip(reason="no vcan0 (the CAN lab runs these: scripts/can-lab.sh)")


def logs():
    folder = pathlib.Path(os.environ.get("HANDCTL_LAB_LOGS", "/tmp"))
    folder.mkdir(parents=True, exist_ok=True)
    return folder


class Running:
    """A process stopped with SIGTERM (then killed) on leaving the block."""

    def __init__(self, args, **kwargs):
        self.process = subprocess.Popen(args, **kwargs)

    def __enter__(self):
        return self.process

    def __exit__(self, *exc):
        self.process.send_signal(signal.SIGTERM)
        try:
            self.process.wait(timeout=5)
        except subprocess.TimeoutExpired:
            self.process.kill()
            self.process.wait()


def serve(handctl, *extra):
    process = Running([handctl, "serve", "--socketcan", "vcan0", *extra], stdout=subprocess.PIPE, text=True)
    banner = process.process.stdout.readline()
    assert "on SocketCAN vcan0" in banner, banner
    return process


def held(db, message):
    name = db.get_message_by_frame_id(message.arbitration_id).name
    return db.decode_message(message.arbitration_id, message.data)[f"{name}_Held"] != 0


def test_python_can_on_vcan0_gets_joint_frames_for_pot_frames(db, handctl):
    """A sample's four frames in, its four joint frames out. The server runs
    on the wall clock and closes a sample half a period (10 ms) after its
    first frame: on a loaded guest the four frames may come further apart
    than that, and that sample is answered with held commands, or not at
    all. So a sample is sent every half second (the next alive counter)
    until four fresh joint frames come, within the 30 s guard."""
    with serve(handctl):
        bus = can.Bus(interface="socketcan", channel="vcan0")
        try:
            frame_id, data = encode(db, "ModeCommand", 0, ModeCommand_Mode=1)
            bus.send(can.Message(arbitration_id=frame_id, data=data, is_extended_id=False))
            counts = [2048 + 30 * c for c in range(16)]
            joint_frames = []
            fresh = lambda: [m for m in joint_frames if not held(db, m)]
            deadline = time.monotonic() + 30.0
            counter, next_sample = 0, time.monotonic()
            while len(fresh()) < 4:
                now = time.monotonic()
                assert now < deadline, f"timed out with {joint_frames}"
                if now >= next_sample:
                    for frame_id, data in pot_frames(db, counter, counts):
                        bus.send(can.Message(arbitration_id=frame_id, data=data, is_extended_id=False))
                    counter, next_sample = (counter + 1) % 16, now + 0.5
                message = bus.recv(timeout=0.05)
                if message is not None and message.arbitration_id in joint_ids(db):
                    joint_frames.append(message)
            for message in joint_frames:
                assert message.data[0] == e2e_crc(db, message.arbitration_id, bytes(message.data))
        finally:
            bus.shutdown()


def run_with_candump(handctl, log, *sim_args):
    # A receive buffer of 8 MiB (root may force it past rmem_max): a run in
    # virtual time goes as fast as the guest allows.
    with Running(["candump", "-L", "-r", "8388608", "vcan0"], stdout=open(log, "w")):
        time.sleep(0.2)
        result = subprocess.run(
            [handctl, "sim", "--target", "socketcan:vcan0", "--json", *sim_args],
            capture_output=True,
            text=True,
            timeout=300,
        )
        time.sleep(0.2)
    assert result.returncode in (0, 1), result.stderr
    return json.loads(result.stdout)


# The lab's clock frames (host-sim/src/transport/bus_clock.rs): extended
# identifiers 1FFFFF00 (begin), 01 (end), 02 (done), 03 (start), 04
# (started); 8 bytes: C1, the step's number, its sending, a 40-bit value.
CLOCK_IDS = {0x1FFFFF00: "begin", 0x1FFFFF01: "end", 0x1FFFFF02: "done", 0x1FFFFF03: "start", 0x1FFFFF04: "started"}


def clock_frame(message):
    """(kind, number, sending, value) of a clock frame, or None."""
    kind = CLOCK_IDS.get(message.arbitration_id) if message.is_extended_id else None
    if kind is None or len(message.data) != 8 or message.data[0] != 0xC1:
        return None
    return kind, message.data[1], message.data[2], int.from_bytes(message.data[3:8], "little")


def decode_log(db, log):
    """Every frame of a candump -L log, decoded: the handctl ones by cantools
    with their CRCs checked, counted by kind, the lab's clock frames read as
    steps. A step the host sent again (its answer lost, or late) is counted
    once: the frames of a step are those of its last sending whose begin and
    end both are in the log, as the controller holds them until the end.
    Returns the counts of the kinds and of the steps answered."""
    kinds, steps, answered = {}, {}, set()
    sending = None  # (number, sending, value) of the open begin, and its frames
    held = []

    def count(message):
        name = db.get_message_by_frame_id(message.arbitration_id).name
        db.decode_message(message.arbitration_id, message.data)
        assert message.data[0] == e2e_crc(db, message.arbitration_id, bytes(message.data)), name
        return name

    for message in can.CanutilsLogReader(str(log)):
        clock = clock_frame(message)
        if clock is not None:
            kind, number, sent, value = clock
            if kind == "begin":
                sending, held = (number, sent, value), []
            elif kind == "end":
                if sending == (number, sent, value):
                    steps[(number, value)] = held
                sending, held = None, []
            elif kind == "done":
                answered.add((number, value))
            continue
        assert not message.is_extended_id, message
        if sending is not None:
            held.append(count(message))
        else:
            # The controller's answers, and a wall-clock run's frames.
            name = count(message)
            kinds[name] = kinds.get(name, 0) + 1
    for key, names in steps.items():
        if key in answered:
            for name in names:
                kinds[name] = kinds.get(name, 0) + 1
    return kinds, len(answered)


def test_candump_records_a_virtual_time_run_that_cantools_decodes(db, handctl):
    log = logs() / "python-virtual.log"
    with serve(handctl, "--clock", "virtual"):
        report = run_with_candump(handctl, log, "--clock", "virtual")
    assert report["passed"], report
    kinds, steps = decode_log(db, log)
    assert kinds["PotSamples0"] == report["samples_sent"]
    assert sum(v for k, v in kinds.items() if k.startswith("JointCommand")) == report["joint_frames"] == 800
    assert kinds["Status"] == report["heartbeats"]
    # Two steps at each sample's instant (before its frames and after) and
    # the last one, every one answered.
    assert steps == 2 * report["samples"] + 1


def test_a_wall_clock_run_s_candump_log_decodes_and_replays(db, handctl):
    log = logs() / "python-wall.log"
    with serve(handctl):
        report = run_with_candump(handctl, log)
    assert report["samples_sent"] == report["samples"]
    kinds, _ = decode_log(db, log)
    assert kinds["PotSamples0"] == report["samples_sent"]
    replayed = subprocess.run([handctl, "replay", str(log), "--json"], capture_output=True, text=True, timeout=120)
    assert replayed.returncode == 0, replayed.stderr
    replay = json.loads(replayed.stdout)
    # The replay follows the log's timestamps, not the live server's
    # reading times: on a loaded guest a sample's frames may be stamped
    # further apart than the half period that closes a sample. Every
    # sample whose four frames the log stamps within 5 ms of its first is
    # accepted whole (on a quiet machine that is all of them; one split in
    # two may count as two partial samples).
    tight = tight_samples(db, log)
    assert tight > 0, tight
    assert replay["samples_accepted"] >= tight, (tight, replay)
    assert replay["frames_rejected"] == 0, replay
    # Every tight sample answered; on the log's wall-clock timing a late
    # sample also brings held commands, as it did on the bus.
    assert replay["joint_frames"] >= 4 * tight, (tight, replay)


def tight_samples(db, log):
    """The samples of a candump -L log whose four PotSamples frames (one
    alive counter) are stamped within 5 ms of the sample's first."""
    groups = {db.get_message_by_name(f"PotSamples{g}").frame_id: g for g in range(4)}
    tight, current = 0, None  # (counter, first stamp, groups seen)
    for message in can.CanutilsLogReader(str(log)):
        group = None if message.is_extended_id else groups.get(message.arbitration_id)
        if group is None:
            continue
        counter = db.decode_message(message.arbitration_id, message.data)[f"PotSamples{group}_AliveCounter"]
        if current is not None and current[0] == counter and message.timestamp - current[1] <= 0.005:
            current[2].add(group)
            continue
        tight += current is not None and len(current[2]) == 4
        current = (counter, message.timestamp, {group})
    tight += current is not None and len(current[2]) == 4
    return tight
