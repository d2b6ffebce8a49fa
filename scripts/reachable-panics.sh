#!/usr/bin/env bash
# Where a board's release firmware can still panic. The normal build refuses
# to link then (firmware/app/src/panic.rs); this links it anyway, with the
# panic handler's symbol left undefined, and prints the source location
# (inlined frames included) of every call into core's panic functions
# (core::panicking, unwrap_failed, slice_index_fail, ...).
# Usage: scripts/reachable-panics.sh [mps2-an386|nucleo-f446re]
#   (the emulated board unless named; needs llvm-objdump and llvm-addr2line)
#
# The emulated board must have none (its build does not link otherwise).
# The F446's panic handler resets the chip, and its build links: there the
# sites may only be the known asserts of its libraries (ALLOWED: the flash
# store's sequential-storage, the HAL's flash driver, bxcan's filter bank
# index and frame length, defmt-rtt's reentrancy check; docs/board.md says
# why each cannot fire), never handctl's code. A site is its innermost
# frame outside core, named by its source file.
ALLOWED='(sequential_storage|/sequential-storage-[0-9.]+/|/stm32f4xx-hal-[0-9.]+/src/flash\.rs|bxcan-[0-9.]+/src/(filter|frame)\.rs|defmt-rtt-[0-9.]+/)'
set -euo pipefail
board=${1:-mps2-an386}
case "$board" in
    mps2-an386) package=handctl-firmware ;;
    nucleo-f446re) package=handctl-nucleo-f446re ;;
    *) echo "unknown board $board: mps2-an386 or nucleo-f446re" >&2; exit 2 ;;
esac
# In the board's folder, so that its own cargo configuration applies.
cd "$(dirname "$0")/../firmware/$board"
out=${TMPDIR:-/tmp}/handctl-reachable-panics
RUSTFLAGS="-C link-arg=-Tlink.x -C link-arg=--unresolved-symbols=ignore-all" \
    cargo build --release --quiet --locked --target-dir "$out" -p "$package"
elf="$out/thumbv7em-none-eabihf/release/$package"
pick() { for t in "$@"; do command -v "$t" >/dev/null 2>&1 && { echo "$t"; return; }; done; echo "none of $* found" >&2; exit 2; }
objdump=$(pick llvm-objdump llvm-objdump-19 llvm-objdump-14)
addr2line=$(pick llvm-addr2line llvm-addr2line-19 llvm-addr2line-14)
sites=$("$objdump" -d --no-show-raw-insn -C "$elf" | awk '/\tbl?(\.w)?\t.*<core::([a-z_]+::)*[a-z_]*(panic|_fail|failed)[a-z_]*(::|>)/ {sub(":", "", $1); print "0x" $1}')
if [ -z "$sites" ]; then echo "no reachable panic"; exit 0; fi
allowed=0 refused=0
for site in $sites; do
    # The inlined frames, innermost first, without core's own (the panic
    # functions and the slice indexing that calls them): the first left is
    # the code that owns the site. None left: a call inside core's panic
    # machinery, reachable only through a site of its own.
    frames=$("$addr2line" -f -C -i -e "$elf" "$site" | paste - - |
        { grep -Ev '^(core::|_\$LT\$core\.\.|<core::)' || true; } | head -8)
    if [ -z "$frames" ]; then
        continue
    fi
    if [ "$board" = nucleo-f446re ] && head -n 1 <<<"$frames" | grep -Eq "$ALLOWED"; then
        allowed=$((allowed + 1))
        continue
    fi
    refused=$((refused + 1))
    echo "== call at $site"
    echo "$frames"
done
echo "$board: $refused reachable panic sites outside the allowed, $allowed allowed"
[ "$refused" -eq 0 ]
