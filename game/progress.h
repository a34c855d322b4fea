/* Saved progress: which levels are unlocked, the best duck count of each and the
 * sound settings. Stored as a small text file in the user's data directory:
 * $XDG_DATA_HOME/taicro/progress.txt, else ~/.local/share/taicro/progress.txt.
 * No SDL. */
#ifndef TAICRO_PROGRESS_H
#define TAICRO_PROGRESS_H

#include <stddef.h>

#define PROGRESS_MAX_LEVELS 64
#define PROGRESS_VOLUME_MAX 10
#define PROGRESS_VOLUME_DEFAULT 7

typedef struct Progress {
    int unlocked;                        /* levels 1..unlocked may be played (>= 1) */
    int best[PROGRESS_MAX_LEVELS];       /* best ducks of level i+1, -1 if never won */
    int volume;                          /* 0..PROGRESS_VOLUME_MAX */
    int muted;                           /* 0 or 1 */
} Progress;

void progress_init(Progress *p);
/* Path of the progress file; creates nothing. Returns 0, or -1 if neither
 * XDG_DATA_HOME nor HOME is set (or the path does not fit). */
int progress_path(char *buf, size_t n);
/* Load from path. Returns 0 when the file is missing (defaults) or sound (every
 * line is blank, a '#' comment, "unlocked N", "best LEVEL DUCKS", "volume V" or
 * "muted 0|1" with values in range, and an "unlocked" line is there). Returns 1
 * when the file is damaged: the readable lines are loaded all the same and why
 * gets the first problem as "line N: message". Returns -1 if the file exists but
 * cannot be read (why says so). why may be NULL. */
int progress_load(Progress *p, const char *path, char *why, size_t whylen);
/* Rename a damaged progress file out of the way, to PATH.damaged (or
 * PATH.damaged-2 ... -99 if that exists), so that saving does not overwrite it.
 * Returns 0 with the new name in aside, or -1. */
int progress_keep_aside(const char *path, char *aside, size_t n);
/* Save to path, creating the directories; writes a temporary file and renames it. */
int progress_save(const Progress *p, const char *path);
/* A win of level (1-based) with ducks: keeps the best duck count, and unlocks the
 * next level if the won level was itself unlocked (a level played out of order,
 * for example with --unlock-all, unlocks nothing). */
void progress_record_win(Progress *p, int level, int ducks, int level_count);

/* Chapters: levels 1-8 are chapter 1, 9-16 chapter 2, 17-24 chapter 3 (and so on
 * for more levels, each later chapter asking PROGRESS_CHAPTER_STEP more ducks).
 * A chapter opens once the ducks collected in all levels (the best of each)
 * reach its need; until then its levels stay locked even when "unlocked"
 * says otherwise, except a level already won (a progress file from before
 * the chapters keeps what it won). */
#define PROGRESS_CHAPTER_SIZE 8
#define PROGRESS_CHAPTER2_NEED 12
#define PROGRESS_CHAPTER_STEP 18
/* Chapter (1-based) of a level (1-based). */
int progress_chapter_of(int level);
/* Ducks the chapter (1-based) needs: 0 for chapter 1, 12 for 2, 30 for 3, ... */
int progress_chapter_need(int chapter);
/* Ducks collected: the sum of every level's best. */
int progress_ducks(const Progress *p);
/* Levels 1..N may be played: N is the unlocked count (at most level_count),
 * cut short at the first level that is in a chapter the ducks do not open
 * yet and has not been won. */
int progress_playable(const Progress *p, int level_count);
/* Why level (1-based) cannot be played yet, as one sentence in buf, e.g.
 * "Level 9 is locked: win level 8 to open it." or "Level 9 opens with
 * chapter 2: collect 12 ducks (you have 7)."; "" if it can be played. */
void progress_lock_reason(const Progress *p, int level, int level_count, char *buf, size_t n);

#endif
