#!/bin/sh
# Regenerate the committed synthesis reports (syn/reports/*.json), one tool run at a time.
# Usage: sh syn/run_reports.sh [common|remap|all]   (default: all)
set -e
cd "$(dirname "$0")/.."
TARMAC=${TARMAC:-tarmac}
what=${1:-all}

run() {  # core config target
    name=$(echo "$1" | tr / _)_$2_$3
    "$TARMAC" synth "$1" --config "$2" --target "$3" --json "syn/reports/$name.json"
}

if [ "$what" = common ] || [ "$what" = all ]; then
    for t in xc6v ecp5; do
        for c in 1kx8 4kx8 32kx8 64kx8; do run common/sdp_ram $c $t; done
        for c in w10 w26; do run common/skid_buffer $c $t; done
        for b in sync_fifo line_buffer; do
            if [ -f "rtl/common/tarmac_$b.sv" ]; then
                for c in $("$TARMAC" synth --list-configs "common/$b"); do
                    run "common/$b" "$c" "$t"
                done
            fi
        done
    done
fi
if [ "$what" = remap ] || [ "$what" = all ]; then
    for t in xc6v ecp5; do
        for c in vga xga; do run remap $c $t; done
    done
fi
