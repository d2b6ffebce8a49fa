#!/usr/bin/env bash
# A bounded CPU load for testing under a busy machine: one busy loop per
# core (or $2 of them), each ending by itself after $1 seconds, so a load
# that its starter forgets to stop still ends.
#
#   scripts/cpu-load.sh SECONDS [WORKERS]   prints the workers' PIDs, one a line
#   kill $(cat pids)                        stops them early
set -euo pipefail
seconds=${1:?usage: cpu-load.sh SECONDS [WORKERS]}
workers=${2:-$(nproc)}
for _ in $(seq "$workers"); do
    timeout "$seconds" sh -c 'while :; do :; done' >/dev/null 2>&1 &
    echo $!
done
