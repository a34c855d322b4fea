#!/bin/sh
# Plays level 18 (Filter Bed) with real mouse input: xdotool drags the mouse in
# a TaiCro window on an X display (for example Xvfb) along five strokes, while
# the game records them (--record), then saves a screenshot of the win (F12
# writes taicro-shot-NNN.png in the game's working directory).
# levels/18.solution is such a recording.
# Usage: DISPLAY=:59 game/xdotool_level18.sh build/taicro [RECORDING]
# Needs xdotool (apt-get install xdotool). Exit 0 if the level was won.
set -u
TAICRO=${1:-build/taicro}
DIR=$(mktemp -d "${TMPDIR:-/tmp}/taicro-xdo.XXXXXX")
REC=${2:-$DIR/rec18.script}
XDG_DATA_HOME="$DIR" "$TAICRO" --levels levels --level 18 --unlock-all --no-audio --record "$REC" \
    > "$DIR/out.log" 2>&1 &
pid=$!
for i in 1 2 3 4 5 6 7 8 9 10; do
    W=$(xdotool search --name TaiCro 2>/dev/null | head -1)
    [ -n "$W" ] && break
    sleep 0.5
done
[ -n "$W" ] || { echo "no TaiCro window"; kill $pid; exit 2; }
sleep 1
# drag X0 Y0 X1 Y1 ...: map cells (window pixels x * 10, y * 10 + 36)
drag() {
    x=$1; y=$2; shift 2
    xdotool mousemove --window "$W" $((x * 10)) $((y * 10 + 36)) mousedown 1
    while [ $# -ge 2 ]; do
        nx=$1; ny=$2; shift 2
        for i in 1 2 3 4 5 6 7 8; do
            xdotool mousemove --window "$W" $(((x + (nx - x) * i / 8) * 10)) $(((y + (ny - y) * i / 8) * 10 + 36))
            sleep 0.04
        done
        x=$nx; y=$ny
    done
    sleep 0.2
    xdotool mouseup 1
}
drag 21 12 32 24          # the pool down into the algae bed
drag 8 12 12 22           # a stub from its floor to the first duck
drag 60 11 44 25          # the poison pool into the bed's other side
drag 44 32 90 37 85 42    # from the bed's low corner round the third duck to the pipe
drag 60 34 56 43          # a stub down to the second duck
# the progress file is written when the level is won
for i in $(seq 1 60); do
    grep -q "^best 18" "$DIR/taicro/progress.txt" 2>/dev/null && break
    sleep 1
done
xdotool key --window "$W" F12
sleep 1
kill $pid
cat "$DIR/out.log"
grep "^best 18" "$DIR/taicro/progress.txt" 2>/dev/null
won=$(grep -c "^best 18" "$DIR/taicro/progress.txt" 2>/dev/null)
[ "$REC" = "$DIR/rec18.script" ] || echo "recording in $REC"
rm -rf "$DIR"
[ "${won:-0}" -ge 1 ]
