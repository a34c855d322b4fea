# TaiCro, the game. Included by the root Makefile, which defines CC,
# WARN, BUILD, LIB_A, INCLUDE, deps-check and deps-game.
#   make game         build $(BUILD)/taicro
#   make play         build and run it in a window
#   make test-game    loader/unit tests, the screenshot writer's test, every level's
#                     solution replay (must win), a no-digging run (must not win) and
#                     its .naive replay if it has one (must not get 3 ducks)
#   make screenshots  write docs/screenshots/*.png

GAME_CORE_SRC := game/level.c game/script.c game/progress.c game/sfx.c game/tick.c
GAME_SRC      := $(GAME_CORE_SRC) game/image.c game/audio.c game/play.c game/render.c game/canvas.c game/font.c game/main.c
GAME_HDR      := $(wildcard game/*.h)
GAME_CFLAGS   := $(WARN) -O2 -fopenmp -I$(INCLUDE)
TAICRO        := $(BUILD)/taicro
GAME_UNITS    := $(BUILD)/taicro_units
GAME_IMGTEST  := $(BUILD)/taicro_image_test
# SDL2 for the window and the sound, SDL2_image for PNG screenshots (IMG_SavePNG)
GAME_SDL      = $$(pkg-config --cflags --libs sdl2 SDL2_image)
GAME_SHOTS    := docs/screenshots

.PHONY: game play test-game test-game-units test-game-levels screenshots

game: $(TAICRO)

$(TAICRO): $(GAME_SRC) $(GAME_HDR) $(LIB_A) libmpm/include/mpm.h | deps-game
	$(CC) $(GAME_CFLAGS) $(GAME_SRC) $(LIB_A) $(GAME_SDL) -fopenmp -lm -o $@

# The unit tests cover the SDL-free, libmpm-free modules and run under the
# address and undefined-behaviour sanitizers.
$(GAME_UNITS): game/test_units.c $(GAME_CORE_SRC) $(GAME_HDR)
	@mkdir -p $(BUILD)
	$(CC) $(WARN) -O1 -g -fsanitize=address,undefined -fno-sanitize-recover=all game/test_units.c $(GAME_CORE_SRC) -lm -o $@

# The screenshot writer: PNG and BMP written and read back through SDL2_image and SDL.
$(GAME_IMGTEST): game/test_image.c game/image.c game/image.h | deps-game
	@mkdir -p $(BUILD)
	$(CC) $(WARN) -O1 -g -fsanitize=address,undefined -fno-sanitize-recover=all game/test_image.c game/image.c $(GAME_SDL) -o $@

# Passive OpenMP waiting: on a busy 2-core machine, spinning worker threads make
# libmpm's step several times slower (see game/README.md); override to taste.
play: $(TAICRO)
	OMP_WAIT_POLICY=$${OMP_WAIT_POLICY:-passive} $(TAICRO) --levels levels

test-game-units: $(GAME_UNITS) $(GAME_IMGTEST)
	$(GAME_UNITS) levels
	$(GAME_IMGTEST) $(BUILD)

test-game-levels: $(TAICRO)
	game/test_levels.sh $(TAICRO) levels

test-game: test-game-units test-game-levels
	@echo "test-game: all TaiCro tests passed"

# Headless runs exit 1 when the level is not (yet) won at the last frame; that
# is fine for a picture, 2 (an error) is not.
SHOT = $(TAICRO) --headless --quiet
screenshots: $(TAICRO)
	@mkdir -p $(GAME_SHOTS)
	printf 'unlocked 12\nbest 1 3\nbest 2 2\nbest 3 3\nbest 4 1\nbest 5 3\nbest 6 2\nbest 7 3\nbest 8 1\nbest 9 2\nbest 10 3\nbest 11 1\n' > $(BUILD)/shot-progress.txt
	$(SHOT) --menu --progress $(BUILD)/shot-progress.txt --screenshot $(GAME_SHOTS)/menu.png
	$(SHOT) --level 3 --replay levels/03.solution --frames 150 --screenshot $(GAME_SHOTS)/level03-sand.png || [ $$? -eq 1 ]
	$(SHOT) --level 8 --replay levels/08.solution --frames 200 --screenshot $(GAME_SHOTS)/level08-poison.png || [ $$? -eq 1 ]
	$(SHOT) --level 10 --replay levels/10.solution --frames 440 --screenshot $(GAME_SHOTS)/level10-poison-rain.png || [ $$? -eq 1 ]
	$(SHOT) --level 12 --replay levels/12.solution --frames 400 --screenshot $(GAME_SHOTS)/level12-flood.png || [ $$? -eq 1 ]
	$(SHOT) --level 6 --replay levels/06.solution --screenshot $(GAME_SHOTS)/level06-clear.png
	$(SHOT) --level 1 --replay levels/01.solution --frames 200 --screenshot $(GAME_SHOTS)/level01-bath.png || [ $$? -eq 1 ]
	$(SHOT) --level 10 --screenshot $(GAME_SHOTS)/level10-poisoned-bath.png || [ $$? -eq 1 ]
	$(SHOT) --level 13 --replay levels/13.solution --frames 700 --screenshot $(GAME_SHOTS)/level13-switch-gate.png || [ $$? -eq 1 ]
	$(SHOT) --level 14 --replay levels/14.solution --frames 400 --screenshot $(GAME_SHOTS)/level14-algae.png || [ $$? -eq 1 ]
	$(SHOT) --level 16 --replay levels/16.solution --frames 400 --screenshot $(GAME_SHOTS)/level16-jelly.png || [ $$? -eq 1 ]
	$(SHOT) --level 17 --replay levels/17.solution --frames 700 --screenshot $(GAME_SHOTS)/level17-two-gates.png || [ $$? -eq 1 ]
	$(SHOT) --level 24 --replay levels/24.solution --frames 600 --screenshot $(GAME_SHOTS)/level24-finale.png || [ $$? -eq 1 ]
	printf 'unlocked 24\n' > $(BUILD)/shot-end.txt
	for l in 1 2 3 4 5 6 7 8 9 10 11 12 13 14 15 16 17 18 19 20 21 22 23 24; do \
	  echo "best $$l $$(( (l * 7) % 4 == 0 ? 2 : 3 ))" >> $(BUILD)/shot-end.txt; done
	$(SHOT) --end-screen --progress $(BUILD)/shot-end.txt --screenshot $(GAME_SHOTS)/end.png
	@ls -l $(GAME_SHOTS)
