#!/bin/sh
# Plays level 13 (The Switch) with real mouse input: xdotool drags the mouse
# in a TaiCro window on an X display (for example Xvfb), along the same two
# strokes as levels/13.solution, then saves a screenshot of the win (F12 writes
# taicro-shot-NNN.png in the game's working directory).
# Usage: DISPLAY=:57 game/xdotool_level13.sh build/taicro
# Needs xdotool (apt-get install xdotool). Exit 0 if the level was won.
set -u
TAICRO=${1:-build/taicro}
DIR=$(mktemp -d "${TMPDIR:-/tmp}/taicro-xdo.XXXXXX")
XDG_DATA_HOME="$DIR" "$TAICRO" --levels levels --level 13 --unlock-all > "$DIR/out.log" 2>&1 &
pid=$!
for i in 1 2 3 4 5 6 7 8 9 10; do
    W=$(xdotool search --name TaiCro 2>/dev/null | head -1)
    [ -n "$W" ] && break
    sleep 0.5
done
[ -n "$W" ] || { echo "no TaiCro window"; kill $pid; exit 2; }
sleep 1
# drag X0 Y0 X1 Y1 ...: window pixels (map cell x * 10, map cell y * 10 + 36)
drag() {
    px=$1; py=$2; shift 2
    xdotool mousemove --window "$W" "$px" "$py" mousedown 1
    while [ $# -ge 2 ]; do
        nx=$1; ny=$2; shift 2
        for i in 1 2 3 4 5 6 7 8; do
            xdotool mousemove --window "$W" $((px + (nx - px) * i / 8)) $((py + (ny - py) * i / 8))
            sleep 0.05
        done
        px=$nx; py=$ny
    done
    sleep 0.3
    xdotool mouseup 1
}
drag 210 96 210 136 250 186 350 236          # into the switch's basin
sleep 0.5
drag 380 231 440 256 580 306 880 346 830 401 # from its far rim to the gate
# the progress file is written when the level is won
for i in $(seq 1 60); do
    grep -q "^best 13" "$DIR/taicro/progress.txt" 2>/dev/null && break
    sleep 1
done
xdotool key --window "$W" F12
sleep 1
kill $pid
cat "$DIR/out.log"
won=$(grep -c "^best 13" "$DIR/taicro/progress.txt" 2>/dev/null)
rm -rf "$DIR"
[ "${won:-0}" -ge 1 ]
