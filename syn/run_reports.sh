#!/bin/sh
# Regenerate the committed synthesis reports (syn/reports/*.json), one tool run at a time,
# from rtl/ as committed in $REV (default HEAD), so edits in the work tree do not leak in.
# Usage: sh syn/run_reports.sh [common|remap|all]   (default: all)
set -e
cd "$(dirname "$0")/.."
TARMAC=${TARMAC:-tarmac}
REV=$(git rev-parse "${REV:-HEAD}")  # fixed once: others may commit meanwhile
what=${1:-all}

run() {  # core config target
    name=$(echo "$1" | tr / _)_$2_$3
    seeds=""
    [ "$3" = ecp5 ] && seeds="--seeds 1,2,3"  # Fmax: the median of three placements
    "$TARMAC" synth "$1" --config "$2" --target "$3" --rtl-rev "$REV" $seeds \
        --json "syn/reports/$name.json"
}

committed() {  # path: is it in $REV?
    git cat-file -e "$REV:$1" 2>/dev/null
}

for t in xc6v ecp5; do
    if [ "$what" = common ] || [ "$what" = all ]; then
        for b in sdp_ram sdp_ram_oreg skid_buffer sync_fifo line_buffer; do
            if committed "rtl/common/tarmac_$b.sv"; then
                for c in $("$TARMAC" synth --list-configs "common/$b"); do
                    run "common/$b" "$c" "$t"
                done
            fi
        done
    fi
    if [ "$what" = remap ] || [ "$what" = all ]; then
        for c in vga xga; do run remap "$c" "$t"; done
    fi
done
# RGB888 needs 240 DP16KD, more than the LFE5U-85F has (208): Virtex-6 counts only.
if [ "$what" = remap ] || [ "$what" = all ]; then
    run remap vga_rgb xc6v
fi
