#!/bin/bash
# usage: ci.sh CLONE OUT
cd "$1"; export CI=true
s0=$(awk '/^cpu /{print $9}' /proc/stat); start=$(date +%s.%N)
bash .ci/run 2>&1 | while IFS= read -r l; do printf '%7.1f %s\n' "$(echo "$(date +%s.%N) - $start" | bc)" "$l"; done > "$2"
s1=$(awk '/^cpu /{print $9}' /proc/stat)
echo "total $(echo "$(date +%s.%N) - $start" | bc) steal_ticks $((s1-s0))" >> "$2"
