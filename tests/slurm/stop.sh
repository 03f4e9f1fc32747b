#!/usr/bin/env bash
# Stops the daemons tests/slurm/start.sh started in the folder $1, by their pids.
dir=$(realpath -m "$1")
for d in slurmd slurmctld munged; do
    if [ -s "$dir/$d.pid" ]; then
        pid=$(cat "$dir/$d.pid")
        kill "$pid" 2>/dev/null || true
        for _ in $(seq 50); do kill -0 "$pid" 2>/dev/null || break; sleep 0.1; done
        kill -9 "$pid" 2>/dev/null || true
    fi
done
