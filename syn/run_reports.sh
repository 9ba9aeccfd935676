#!/bin/sh
# Regenerate the committed synthesis reports (syn/reports/*.json), one tool run at a time,
# from rtl/ as committed in $REV (default HEAD), so edits in the work tree do not leak in.
# What runs is what the .core files of that commit describe (`tarmac synth --list`): every
# core, every syn_<config> target, on each of its synthesis targets. No core is named here.
# Usage: sh syn/run_reports.sh [PATTERN]   (a core name or its start, e.g. common, remap,
#        common/skid_buffer; default: all)
set -e
cd "$(dirname "$0")/.."
TARMAC=${TARMAC:-tarmac}
REV=$(git rev-parse "${REV:-HEAD}")  # fixed once: others may commit meanwhile
what=${1:-all}
[ "$what" = all ] && what=""

list=$("$TARMAC" synth --list --rtl-rev "$REV")
echo "$list" | while read -r core config targets; do
    case "$core" in "$what"*) ;; *) continue ;; esac
    for t in $(echo "$targets" | tr , ' '); do
        seeds=""
        [ "$t" = ecp5 ] && seeds="--seeds 1,2,3"  # Fmax: the median of three placements
        name=$(echo "$core" | tr / _)_${config}_$t
        "$TARMAC" synth "$core" --config "$config" --target "$t" --rtl-rev "$REV" $seeds \
            --json "syn/reports/$name.json" </dev/null
    done
done
