#!/usr/bin/env python3
"""Compare, byte for byte and instant for instant, the frames two controllers sent.

Reads two candump logs (`handctl sim ... --log`, `handctl plan ... --log`)
with python-can, keeps the frames the controller sends according to the DBC
(cantools: messages whose sender is CONTROLLER, the Status heartbeat
included), and compares each one's instant from the log's first entry (to
the microsecond), identifier and all eight data bytes (CRC and alive
counter included), frame by frame. In virtual time the firmware in QEMU and
the in-process core must agree on all of it.

    frames_compare.py A.log B.log              # every controller frame
    frames_compare.py --frames-only A.log B.log   # identifiers and data only

Exit status 0 when the frames agree, 1 when they differ.
"""

import argparse
import pathlib
import sys

import can
import cantools

ROOT = pathlib.Path(__file__).resolve().parent.parent


def controller_frames(path, outgoing, with_instants):
    frames = []
    start = None
    for message in can.CanutilsLogReader(str(path)):
        if start is None:
            start = message.timestamp
        if message.arbitration_id not in outgoing:
            continue
        instant = round((message.timestamp - start) * 1e6) if with_instants else None
        frames.append((instant, message.arbitration_id, bytes(message.data)))
    return frames


def show(frame):
    instant, ident, data = frame
    at = "" if instant is None else f" at {instant} us"
    return f"{ident:03X}#{data.hex().upper()}{at}"


def main():
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("a", type=pathlib.Path)
    parser.add_argument("b", type=pathlib.Path)
    parser.add_argument("--frames-only", action="store_true",
                        help="compare identifiers and data, not instants")
    parser.add_argument("--dbc", type=pathlib.Path, default=ROOT / "can" / "handctl.dbc")
    args = parser.parse_args()

    db = cantools.database.load_file(str(args.dbc))
    outgoing = {m.frame_id for m in db.messages if "CONTROLLER" in m.senders}
    a = controller_frames(args.a, outgoing, not args.frames_only)
    b = controller_frames(args.b, outgoing, not args.frames_only)
    if len(a) != len(b):
        print(f"frames: {args.a.name} has {len(a)} controller frames, {args.b.name} {len(b)}")
        # Fall through to name the first difference.
    for k, (x, y) in enumerate(zip(a, b)):
        if x != y:
            print(f"frames: frame {k} differs: {show(x)} against {show(y)}")
            return 1
    if len(a) != len(b) or not a:
        return 1
    print(f"frames: {len(a)} controller frames identical, byte for byte and instant for instant "
          f"({args.a.name} and {args.b.name})")
    return 0


if __name__ == "__main__":
    sys.exit(main())
