# Sourced by game/xdotool_level*.sh: drive a TaiCro window with real mouse
# input through xdotool on an X display (for example Xvfb).
#   xdo_start TAICRO LEVEL [GAME ARGS...]  start the game on LEVEL, wait for its window (sets W, pid, DIR)
#   drag X0 Y0 X1 Y1 ...                   hold the left button along the points (window pixels:
#                                          map cell x * 10, map cell y * 10 + 36)
#   xdo_finish LEVEL                       wait up to 60 s for the win, take a screenshot (F12),
#                                          stop the game; exit status 0 if LEVEL was won
xdo_start() {
    taicro=$1; level=$2; shift 2
    DIR=$(mktemp -d "${TMPDIR:-/tmp}/taicro-xdo.XXXXXX")
    XDG_DATA_HOME="$DIR" "$taicro" --levels levels --level "$level" --unlock-all "$@" > "$DIR/out.log" 2>&1 &
    pid=$!
    for i in 1 2 3 4 5 6 7 8 9 10; do
        W=$(xdotool search --name TaiCro 2>/dev/null | head -1)
        [ -n "$W" ] && break
        sleep 0.5
    done
    [ -n "$W" ] || { echo "no TaiCro window"; kill $pid; exit 2; }
    sleep 1
}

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

xdo_finish() {
    # the progress file is written when the level is won
    for i in $(seq 1 60); do
        grep -q "^best $1" "$DIR/taicro/progress.txt" 2>/dev/null && break
        sleep 1
    done
    xdotool key --window "$W" F12
    sleep 1
    kill $pid
    cat "$DIR/out.log"
    grep "^best $1" "$DIR/taicro/progress.txt" 2>/dev/null
    won=$(grep -c "^best $1" "$DIR/taicro/progress.txt" 2>/dev/null)
    rm -rf "$DIR"
    [ "${won:-0}" -ge 1 ]
}
