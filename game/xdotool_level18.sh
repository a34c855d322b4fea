#!/bin/sh
# Plays level 18 (Filter Bed) with real mouse input: xdotool drags the mouse in
# a TaiCro window on an X display (for example Xvfb) along five strokes, while
# the game records them (--record), then saves a screenshot of the win (F12
# writes taicro-shot-NNN.png in the game's working directory).
# levels/18.solution is such a recording.
# Usage: DISPLAY=:59 game/xdotool_level18.sh build/taicro [RECORDING]
# Needs xdotool (apt-get install xdotool). Exit 0 if the level was won.
set -u
. "$(dirname "$0")/xdotool_drive.sh"
REC=${2:-${TMPDIR:-/tmp}/rec18.script}
xdo_start "${1:-build/taicro}" 18 --no-audio --record "$REC"
drag 210 156 320 276             # the pool down into the algae bed
drag 80 156 120 256              # a stub from its floor to the first duck
drag 600 146 440 286             # the poison pool into the bed's other side
drag 440 356 900 406 850 456     # from the bed's low corner round the third duck to the pipe
drag 600 376 560 466             # a stub down to the second duck
echo "recording in $REC"
xdo_finish 18
