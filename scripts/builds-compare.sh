#!/usr/bin/env bash
# The host's outputs do not depend on how it was built: runs every report
# the repository's inputs give (the validation document and its figure,
# every scenario, fault plan, grasp scenario, profile, plan, circle
# configuration and grasp web, as JSON) with two handctl binaries, and
# requires identical bytes.
#
#   scripts/builds-compare.sh A B [OUT]    e.g. target/debug/handctl target/release/handctl
set -euo pipefail
cd "$(dirname "$0")/.."
a=${1:?usage: builds-compare.sh A B [OUT]}
b=${2:?usage: builds-compare.sh A B [OUT]}
out=${3:-out/builds}
mkdir -p "$out/a" "$out/b"
runs=0
run() {
    local name=$1
    shift
    runs=$((runs + 1))
    for side in a b; do
        local bin=$a
        [ "$side" = b ] && bin=$b
        # Exit status 1 is a run whose checks failed: its report still counts.
        "$bin" "$@" > "$out/$side/$name" || [ $? -eq 1 ]
    done
    if ! cmp -s "$out/a/$name" "$out/b/$name"; then
        echo "builds differ on: handctl $*" >&2
        diff -u "$out/a/$name" "$out/b/$name" | head -n 20 >&2
        exit 1
    fi
}
for side in a b; do
    bin=$a
    [ "$side" = b ] && bin=$b
    "$bin" validation --figures "$out/$side/figures" > "$out/$side/validation.md"
done
diff -ru "$out/a/figures" "$out/b/figures"
cmp "$out/a/validation.md" "$out/b/validation.md"
runs=1
run sim.json sim --json
for f in scenarios/*.toml scenarios/grasp/*.toml; do
    run "sim-$(basename "$f" .toml).json" sim "$f" --json
done
for f in faults/*.toml; do
    run "faults-$(basename "$f" .toml).json" sim scenarios/faults.toml --faults "$f" --json
done
run profile.json profile --json
for f in plans/*.toml; do
    name=$(basename "$f" .toml)
    run "plan-$name.json" plan "$f" --json
    run "plan-$name-inproc.json" plan "$f" --target inproc --json
done
for f in examples/circles/*.toml; do
    run "circles-$(basename "$f" .toml).json" circles "$f" --json
done
for f in examples/grasps/*.toml; do
    run "recognize-$(basename "$f" .toml).json" recognize "$f" --json
done
echo "builds-compare: $runs outputs identical from $a and $b"
