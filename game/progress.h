/* Saved progress: which levels are unlocked and the best duck count of each.
 * Stored as a small text file in the user's data directory:
 * $XDG_DATA_HOME/taicro/progress.txt, else ~/.local/share/taicro/progress.txt.
 * No SDL. */
#ifndef TAICRO_PROGRESS_H
#define TAICRO_PROGRESS_H

#include <stddef.h>

#define PROGRESS_MAX_LEVELS 64

typedef struct Progress {
    int unlocked;                        /* levels 1..unlocked may be played (>= 1) */
    int best[PROGRESS_MAX_LEVELS];       /* best ducks of level i+1, -1 if never won */
} Progress;

void progress_init(Progress *p);
/* Path of the progress file; creates nothing. Returns 0, or -1 if neither
 * XDG_DATA_HOME nor HOME is set (or the path does not fit). */
int progress_path(char *buf, size_t n);
/* Load from path. A missing file gives the defaults and returns 0; unreadable
 * lines are skipped. Returns -1 only if the file exists but cannot be read. */
int progress_load(Progress *p, const char *path);
/* Save to path, creating the directories; writes a temporary file and renames it. */
int progress_save(const Progress *p, const char *path);
/* A win of level (1-based) with ducks: unlocks the next level, keeps the best. */
void progress_record_win(Progress *p, int level, int ducks, int level_count);

#endif
