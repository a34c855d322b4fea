#!/bin/sh
# Plays level 13 (The Switch) with real mouse input: xdotool drags the mouse
# in a TaiCro window on an X display (for example Xvfb), along the same two
# strokes as levels/13.solution, then saves a screenshot of the win (F12 writes
# taicro-shot-NNN.png in the game's working directory).
# Usage: DISPLAY=:57 game/xdotool_level13.sh build/taicro
# Needs xdotool (apt-get install xdotool). Exit 0 if the level was won.
set -u
. "$(dirname "$0")/xdotool_drive.sh"
xdo_start "${1:-build/taicro}" 13
drag 210 96 210 136 250 186 350 236          # into the switch's basin
sleep 0.5
drag 380 231 440 256 580 306 880 346 830 401 # from its far rim to the gate
xdo_finish 13
