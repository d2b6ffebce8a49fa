#!/usr/bin/env bash
# The CAN lab's test suite, run inside the guest by scripts/can-lab.sh (the
# host's root, read-only, with this repository as the working directory).
# It creates vcan0 (up) and vcan1 (down), then runs the tests that need the
# kernel's CAN stack: the SocketCAN transport's own test, the lab's Rust
# tests (tests/tests/can_lab.rs) and its Python tests
# (tests/python/test_can_lab.py), each required to run, not to skip.
#
# The binaries come from the host (.ci/run builds them):
#   target/can-lab/handctl           handctl built with --features socketcan
#   target/can-lab/tests.list        the test executables to run, one a line
set -euo pipefail
ip link add dev vcan0 type vcan
ip link set up vcan0
ip link add dev vcan1 type vcan
ip -brief link show type vcan

export HANDCTL_REQUIRE_SOCKETCAN=1
export HANDCTL_BIN=$PWD/target/can-lab/handctl
# candump writes to tmpfs: the shared output folder (9p) is too slow for a
# run in virtual time, whose frames would overflow candump's socket. The
# logs are copied out at the end.
export HANDCTL_LAB_LOGS=$TMPDIR/can-lab-logs
mkdir -p "$HANDCTL_LAB_LOGS"
trap 'mkdir -p "$HANDCTL_LAB_OUT/logs" && cp "$HANDCTL_LAB_LOGS"/* "$HANDCTL_LAB_OUT/logs/" 2>/dev/null' EXIT
"$HANDCTL_BIN" --version

while read -r test; do
    [ -n "$test" ] || continue
    echo "== $(basename "$test")"
    # One test at a time: they share vcan0.
    "$test" --test-threads 1
done < target/can-lab/tests.list

echo "== Python (python-can on vcan0, cantools, candump)"
.venv/bin/python -m pytest -q -p no:cacheprovider tests/python/test_can_lab.py
echo "== the lab's tests passed"
