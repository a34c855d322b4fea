/*
 * Dig-stroke scripts: level solutions (levels/NN.solution) and recordings
 * (taicro --record FILE). No SDL, no libmpm.
 *
 * Format, one command per line ('#' starts a comment, blank lines are ignored):
 *     F X Y     the brush is down at level coordinates (X, Y) at frame F
 *     F up      the brush is lifted at frame F
 * Frames count simulation steps of 1/60 s from the start of the level and never
 * decrease. Consecutive points (no "up" between them) form one stroke: between
 * two points the brush moves in a straight line at constant speed over the
 * frames between them, digging everything it passes over. Points that share a
 * frame are dug at once, as a polyline. After the last point of a stroke the
 * brush stays there (still digging) until its "up" (or lifts at once if there
 * is none).
 */
#ifndef TAICRO_SCRIPT_H
#define TAICRO_SCRIPT_H

#include <stddef.h>
#include <stdio.h>

typedef struct ScriptKey {
    int frame;
    float x, y; /* level cells */
    int up;     /* 1 for an "up" line */
} ScriptKey;

typedef struct Script {
    ScriptKey *keys;
    int count, cap;
} Script;

/* Parse a script. Returns 0, or -1 with "file:line:column: message" in err. The
 * Script must be freed with script_free either way. */
int script_parse(const char *text, size_t len, const char *file, Script *out, char *err, size_t errlen);
int script_load(const char *path, Script *out, char *err, size_t errlen);
void script_free(Script *s);

/* Last frame the script does anything (-1 if empty). */
int script_last_frame(const Script *s);

/* Digging callback: a brush stroke segment from (x0, y0) to (x1, y1), level cells. */
typedef void (*ScriptDigFn)(void *user, float x0, float y0, float x1, float y1);

/* Call dig for every segment the brush covers during frame `frame` (the path of
 * times in (frame-1, frame], or the single point at the start of a stroke).
 * Returns 1 if the brush is down at that frame (and stores its position in *bx,
 * *by if not NULL), 0 if it is up. */
int script_frame(const Script *s, int frame, ScriptDigFn dig, void *user, float *bx, float *by);

/* Recorder: writes the script format as the player digs. */
typedef struct ScriptRecorder {
    FILE *f;
    int down;
    int last_frame;
    float last_x, last_y;
} ScriptRecorder;

int script_recorder_open(ScriptRecorder *r, const char *path, const char *level_name);
/* The brush is down at (x, y) at frame (a press or a motion while pressed). */
void script_recorder_point(ScriptRecorder *r, int frame, float x, float y);
/* The brush was lifted at frame. */
void script_recorder_up(ScriptRecorder *r, int frame);
void script_recorder_close(ScriptRecorder *r);

#endif
