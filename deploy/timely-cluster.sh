#!/bin/sh
# Starts `cargo xtask train` as a timely cluster over ssh: one process per line of the hosts
# file, each given its index. Assumes the repository (built with `cargo build --release -p
# xtask`) and the data at the same paths on every host, e.g. a shared file system.
#
#   deploy/timely-cluster.sh hosts.txt --data /shared/icvl-synth --preset paper \
#       --out /shared/paper.forest --checkpoint /shared/ckpt
set -eu
hosts=$(cd "$(dirname "$1")" && pwd)/$(basename "$1")
shift
repo=$(cd "$(dirname "$0")/.." && pwd)
n=$(grep -cv '^[[:space:]]*\(#\|$\)' "$hosts")
i=0
# Read from the file, not a pipe, so that the ssh processes are this shell's to wait for.
while read -r line; do
    line=${line%%#*}
    [ -z "$(echo "$line" | tr -d '[:space:]')" ] && continue
    host=${line%%:*}
    ssh -n "$host" "cd '$repo' && target/release/xtask train $* \
        --processes $n --process $i --hosts '$hosts'" > "train-$i.log" 2>&1 &
    i=$((i + 1))
done < "$hosts"
wait
echo "process 0's log: train-0.log"
