#!/usr/bin/env bash
# The QEMU suite (tests/tests/qemu.rs: every run in the repository, in
# process and on the firmware in virtual time) N times while every core is
# kept busy by scripts/cpu-load.sh, then the firmware's cost table once more
# under the same load. Every repetition must give the same digests.
#
#   scripts/hil-repeat.sh [N] [OUT]     default 10 repetitions into out/
#
# Prints one line per repetition and a summary; exit status 0 when every
# repetition passed and every digest of every repetition is the same.
set -euo pipefail
cd "$(dirname "$0")/.."
repetitions=${1:-10}
out=${2:-out}
mkdir -p "$out"
out=$(cd "$out" && pwd)
rm -f "$out"/digests-*.txt
elf=firmware/target/thumbv7em-none-eabihf/release/handctl-firmware
# Sized beside it in the bench (built by .ci/run's board step).
board_elf=firmware/target/thumbv7em-none-eabihf/release/handctl-nucleo-f446re
cargo test -p handctl-tests --test qemu --locked --no-run --quiet 2>/dev/null
cargo build -p handctl-host-sim --bin handctl --locked --quiet
load=$(scripts/cpu-load.sh 1800)
trap 'kill $load 2>/dev/null || true' EXIT
echo "load: $(echo $load | wc -w) busy loops on $(nproc) cores"
started=$(date +%s)
for i in $(seq 1 "$repetitions"); do
    t0=$(date +%s)
    HANDCTL_REQUIRE_QEMU=1 HANDCTL_DIGESTS="$out/digests-$i.txt" \
        cargo test -p handctl-tests --test qemu --locked --quiet \
        every_run_in_the_repository > "$out/hil-$i.log" 2>&1
    echo "repetition $i: $(wc -l < "$out/digests-$i.txt") runs, $(( $(date +%s) - t0 )) s, load average $(cut -d' ' -f1 /proc/loadavg)"
done
seconds=$(( $(date +%s) - started ))
target/debug/handctl bench target --elf "$elf" --board-elf "$board_elf" --markdown > "$out/bench-loaded.md"
kill $load 2>/dev/null || true
trap - EXIT
for i in $(seq 2 "$repetitions"); do cmp "$out/digests-1.txt" "$out/digests-$i.txt"; done
echo "$repetitions repetitions in $seconds s, every digest identical:"
cat "$out/digests-1.txt"
