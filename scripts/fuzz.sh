#!/usr/bin/env bash
# Runs every cargo-fuzz target (fuzz/fuzz_targets) for SECONDS each, from
# the corpus kept in fuzz/corpus. Any crash fails the run and leaves its
# input in fuzz/artifacts/TARGET/ (replay: cargo +nightly fuzz run TARGET FILE).
#
#   scripts/fuzz.sh 20            # the CI's short run, on a copy of the corpus
#   scripts/fuzz.sh 600 --keep    # a longer run that grows fuzz/corpus, then minimises it
#
# Needs the nightly toolchain and cargo-fuzz (cargo install cargo-fuzz --locked).
set -euo pipefail
seconds=${1:-20}
keep=${2:-}
cd "$(dirname "$0")/../fuzz"
targets=$(sed -n 's/^name = "\(.*\)"$/\1/p' Cargo.toml | grep -v '^handctl-fuzz$')
cargo +nightly fuzz build
for target in $targets; do
    if [ "$keep" = "--keep" ]; then
        corpus=corpus/$target
    else
        corpus=$(mktemp -d)
        cp -r "corpus/$target/." "$corpus/"
    fi
    echo "== $target: $seconds s from $(ls "corpus/$target" | wc -l) corpus inputs"
    log=$(mktemp)
    status=0
    cargo +nightly fuzz run "$target" "$corpus" -- -max_total_time="$seconds" -max_len=4096 \
        -print_final_stats=1 >"$log" 2>&1 || status=$?
    # The summary; finding none of these lines is not itself a failure.
    grep -E '^(Done|stat::number_of_executed_units|stat::new_units_added)|ERROR|panicked|SUMMARY' "$log" || true
    if [ "$status" -ne 0 ] || [ -n "$(ls -A "artifacts/$target" 2>/dev/null)" ]; then
        tail -n 40 "$log" >&2
        echo "fuzz: $target failed (exit status $status), inputs in fuzz/artifacts/$target" >&2
        exit 1
    fi
    rm -f "$log"
    if [ "$keep" = "--keep" ]; then
        cargo +nightly fuzz cmin "$target" "$corpus" -- -max_len=4096 >/dev/null 2>&1
    else
        rm -rf "$corpus"
    fi
done
echo "fuzz: $(echo $targets | wc -w) targets, $seconds s each, no crash"
