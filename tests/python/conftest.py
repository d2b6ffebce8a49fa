"""Shared fixtures: the handctl binary, the DBC and an independent CRC-8H2F."""

import os
import pathlib

import cantools
import pytest

ROOT = pathlib.Path(__file__).resolve().parents[2]


def crc8h2f(data: bytes) -> int:
    """AUTOSAR CRC-8H2F: poly 0x2F, init 0xFF, xorout 0xFF (bitwise, written
    independently of the Rust table-driven one)."""
    crc = 0xFF
    for byte in data:
        crc ^= byte
        for _ in range(8):
            crc = ((crc << 1) ^ 0x2F) & 0xFF if crc & 0x80 else (crc << 1) & 0xFF
    return crc ^ 0xFF


assert crc8h2f(b"123456789") == 0xDF


def e2e_crc(db, frame_id: int, payload: bytes) -> int:
    """The CRC byte for an 8-byte payload: over the data ID (from the DBC's
    E2EDataId attribute, low byte first) and bytes 1..7."""
    data_id = db.get_message_by_frame_id(frame_id).dbc.attributes["E2EDataId"].value
    return crc8h2f(bytes([data_id & 0xFF, data_id >> 8]) + payload[1:8])


def encode(db, name: str, counter: int, **signals) -> tuple[int, bytes]:
    """Encodes a message with cantools, then seals it with counter and CRC."""
    message = db.get_message_by_name(name)
    values = {s.name: 0 for s in message.signals}
    values.update(signals)
    prefix = name
    values[f"{prefix}_AliveCounter"] = counter
    payload = bytearray(message.encode(values, strict=False))
    payload[0] = e2e_crc(db, message.frame_id, bytes(payload))
    return message.frame_id, bytes(payload)


@pytest.fixture(scope="session")
def db():
    return cantools.database.load_file(str(ROOT / "can" / "handctl.dbc"))


@pytest.fixture(scope="session")
def handctl():
    """Path of the handctl binary (HANDCTL_BIN, or the workspace's debug build)."""
    path = pathlib.Path(os.environ.get("HANDCTL_BIN", ROOT / "target" / "debug" / "handctl"))
    if not path.exists():
        pytest.fail(f"{path} not found: run `cargo build --bin handctl` first or set HANDCTL_BIN")
    return str(path)
