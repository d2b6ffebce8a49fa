#!/usr/bin/env python3
"""Compare, byte for byte, the frames two controllers sent for the same input.

Reads two candump logs (`handctl sim ... --log`, `handctl plan ... --log`)
with python-can, keeps the frames the controller sends according to the DBC
(cantools: messages whose sender is CONTROLLER), leaves out the Status
heartbeat (its instants follow each controller's own clock), and compares
identifier and all eight data bytes (CRC and alive counter included) frame
by frame.

    frames_compare.py A.log B.log                # every controller frame
    frames_compare.py --from PlanResult A B      # from the first PlanResult on,
        --min-frames 150                         # the common prefix, at least 150

Exit status 0 when the frames agree, 1 when they differ.
"""

import argparse
import pathlib
import sys

import can
import cantools

ROOT = pathlib.Path(__file__).resolve().parent.parent


def controller_frames(path, outgoing, start_id):
    frames = []
    started = start_id is None
    for message in can.CanutilsLogReader(str(path)):
        if message.arbitration_id not in outgoing:
            continue
        if not started:
            if message.arbitration_id != start_id:
                continue
            started = True
        frames.append((message.arbitration_id, bytes(message.data)))
    return frames


def main():
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("a", type=pathlib.Path)
    parser.add_argument("b", type=pathlib.Path)
    parser.add_argument("--from", dest="start", help="start at this message's first frame")
    parser.add_argument("--min-frames", type=int, default=0,
                        help="compare the common prefix, which must have at least this many frames")
    parser.add_argument("--dbc", type=pathlib.Path, default=ROOT / "can" / "handctl.dbc")
    args = parser.parse_args()

    db = cantools.database.load_file(str(args.dbc))
    outgoing = {m.frame_id for m in db.messages if "CONTROLLER" in m.senders and m.name != "Status"}
    start_id = db.get_message_by_name(args.start).frame_id if args.start else None
    a = controller_frames(args.a, outgoing, start_id)
    b = controller_frames(args.b, outgoing, start_id)
    if args.min_frames:
        n = min(len(a), len(b))
        if n < args.min_frames:
            print(f"frames: only {n} common frames, want {args.min_frames}")
            return 1
        a, b = a[:n], b[:n]
    elif len(a) != len(b):
        print(f"frames: {args.a.name} has {len(a)} controller frames, {args.b.name} {len(b)}")
        # Fall through to name the first difference.
    for k, (x, y) in enumerate(zip(a, b)):
        if x != y:
            print(f"frames: frame {k} differs: {x[0]:03X}#{x[1].hex().upper()} "
                  f"against {y[0]:03X}#{y[1].hex().upper()}")
            return 1
    if len(a) != len(b):
        return 1
    print(f"frames: {len(a)} controller frames identical, byte for byte "
          f"({args.a.name} and {args.b.name})")
    return 0


if __name__ == "__main__":
    sys.exit(main())
