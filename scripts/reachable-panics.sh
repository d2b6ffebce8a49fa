#!/usr/bin/env bash
# Where the release firmware can still panic. The normal build refuses to
# link then (firmware/src/panic.rs); this links it anyway, with the panic
# handler's symbol left undefined, and prints the source location (inlined
# frames included) of every call into core::panicking.
# Usage: scripts/reachable-panics.sh   (needs llvm-objdump and llvm-addr2line)
set -euo pipefail
cd "$(dirname "$0")/../firmware"
out=${TMPDIR:-/tmp}/handctl-reachable-panics
RUSTFLAGS="-C link-arg=-Tlink.x -C link-arg=--unresolved-symbols=ignore-all" \
    cargo build --release --quiet --target-dir "$out"
elf="$out/thumbv7em-none-eabihf/release/handctl-firmware"
pick() { for t in "$@"; do command -v "$t" >/dev/null 2>&1 && { echo "$t"; return; }; done; echo "none of $* found" >&2; exit 2; }
objdump=$(pick llvm-objdump llvm-objdump-19 llvm-objdump-14)
addr2line=$(pick llvm-addr2line llvm-addr2line-19 llvm-addr2line-14)
sites=$("$objdump" -d --no-show-raw-insn -C "$elf" | awk '/\tbl?(\.w)?\t.*<core::panicking::/ {sub(":", "", $1); print "0x" $1}')
if [ -z "$sites" ]; then echo "no reachable panic"; exit 0; fi
for site in $sites; do
    echo "== call at $site"
    "$addr2line" -f -C -i -e "$elf" "$site" | paste - - | grep -v "^core::panicking" | head -8
done
exit 1
