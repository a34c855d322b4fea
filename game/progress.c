/* Saved progress, see progress.h. */
#define _POSIX_C_SOURCE 200809L
#include "progress.h"

#include <errno.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/stat.h>
#include <sys/types.h>

void progress_init(Progress *p)
{
    p->unlocked = 1;
    for (int i = 0; i < PROGRESS_MAX_LEVELS; i++)
        p->best[i] = -1;
    p->volume = PROGRESS_VOLUME_DEFAULT;
    p->muted = 0;
}

int progress_path(char *buf, size_t n)
{
    const char *xdg = getenv("XDG_DATA_HOME");
    int w;
    if (xdg && xdg[0] == '/') {
        w = snprintf(buf, n, "%s/taicro/progress.txt", xdg);
    } else {
        const char *home = getenv("HOME");
        if (!home || !home[0])
            return -1;
        w = snprintf(buf, n, "%s/.local/share/taicro/progress.txt", home);
    }
    return (w < 0 || (size_t)w >= n) ? -1 : 0;
}

/* The first problem of a damaged file, "line N: message". */
static void damage(char *why, size_t n, int *bad, int line, const char *msg)
{
    if (*bad)
        return;
    *bad = 1;
    if (why && n)
        snprintf(why, n, "line %d: %s", line, msg);
}

/* sscanf with "%n" at the end: 1 if the whole line (less its newline and
 * trailing blanks) matched. */
static int whole(const char *line, int used)
{
    for (const char *s = line + used; *s; s++)
        if (*s != ' ' && *s != '\t' && *s != '\n' && *s != '\r')
            return 0;
    return 1;
}

int progress_load(Progress *p, const char *path, char *why, size_t whylen)
{
    progress_init(p);
    if (why && whylen)
        why[0] = '\0';
    FILE *f = fopen(path, "r");
    if (!f) {
        if (errno == ENOENT)
            return 0;
        if (why && whylen)
            snprintf(why, whylen, "cannot open it: %s", strerror(errno));
        return -1;
    }
    char line[256];
    int lineno = 0, bad = 0, have_unlocked = 0;
    while (fgets(line, sizeof line, f)) {
        lineno++;
        size_t len = strlen(line);
        if (len + 1 < sizeof line || line[len - 1] == '\n') {
            /* a NUL byte cuts the line short: fgets stops at the newline, so a
             * line without one before the end of the buffer has a NUL in it */
            if ((len == 0 || line[len - 1] != '\n') && !feof(f))
                damage(why, whylen, &bad, lineno, "NUL byte");
        } else {
            damage(why, whylen, &bad, lineno, "line too long");
            int c;
            while ((c = fgetc(f)) != EOF && c != '\n')
                ;
            continue;
        }
        const char *s = line;
        while (*s == ' ' || *s == '\t')
            s++;
        if (*s == '\0' || *s == '\n' || *s == '\r' || *s == '#')
            continue;
        int a, b, used = 0;
        if (sscanf(s, "unlocked %d%n", &a, &used) == 1 && whole(s, used)) {
            if (a >= 1 && a <= PROGRESS_MAX_LEVELS) {
                p->unlocked = a;
                have_unlocked = 1;
            } else
                damage(why, whylen, &bad, lineno, "unlocked level out of range");
        } else if (used = 0, sscanf(s, "best %d %d%n", &a, &b, &used) == 2 && whole(s, used)) {
            if (a >= 1 && a <= PROGRESS_MAX_LEVELS && b >= 0 && b <= 3)
                p->best[a - 1] = b;
            else
                damage(why, whylen, &bad, lineno, "best: level or ducks out of range");
        } else if (used = 0, sscanf(s, "volume %d%n", &a, &used) == 1 && whole(s, used)) {
            if (a >= 0 && a <= PROGRESS_VOLUME_MAX)
                p->volume = a;
            else
                damage(why, whylen, &bad, lineno, "volume out of range");
        } else if (used = 0, sscanf(s, "muted %d%n", &a, &used) == 1 && whole(s, used)) {
            if (a == 0 || a == 1)
                p->muted = a;
            else
                damage(why, whylen, &bad, lineno, "muted must be 0 or 1");
        } else {
            damage(why, whylen, &bad, lineno, "not a progress line");
        }
    }
    int rerr = ferror(f);
    fclose(f);
    if (rerr) {
        if (why && whylen)
            snprintf(why, whylen, "read error");
        return -1;
    }
    if (!have_unlocked)
        damage(why, whylen, &bad, lineno + 1, "no 'unlocked' line");
    return bad ? 1 : 0;
}

int progress_keep_aside(const char *path, char *aside, size_t n)
{
    for (int k = 1; k < 100; k++) {
        int w = k == 1 ? snprintf(aside, n, "%s.damaged", path) : snprintf(aside, n, "%s.damaged-%d", path, k);
        if (w < 0 || (size_t)w >= n)
            return -1;
        struct stat st;
        if (stat(aside, &st) == 0)
            continue;
        return rename(path, aside) == 0 ? 0 : -1;
    }
    return -1;
}

/* mkdir -p of the directory part of path */
static int make_parent_dirs(const char *path)
{
    char tmp[1024];
    size_t n = strlen(path);
    if (n >= sizeof tmp)
        return -1;
    memcpy(tmp, path, n + 1);
    char *slash = strrchr(tmp, '/');
    if (!slash || slash == tmp)
        return 0;
    *slash = '\0';
    for (char *s = tmp + 1; *s; s++) {
        if (*s == '/') {
            *s = '\0';
            if (mkdir(tmp, 0755) != 0 && errno != EEXIST)
                return -1;
            *s = '/';
        }
    }
    if (mkdir(tmp, 0755) != 0 && errno != EEXIST)
        return -1;
    return 0;
}

int progress_save(const Progress *p, const char *path)
{
    if (make_parent_dirs(path) != 0)
        return -1;
    char tmp[1100];
    if (snprintf(tmp, sizeof tmp, "%s.tmp", path) >= (int)sizeof tmp)
        return -1;
    FILE *f = fopen(tmp, "w");
    if (!f)
        return -1;
    fprintf(f, "# TaiCro progress (levels unlocked, best ducks per level, sound)\nunlocked %d\nvolume %d\nmuted %d\n",
            p->unlocked, p->volume, p->muted ? 1 : 0);
    for (int i = 0; i < PROGRESS_MAX_LEVELS; i++)
        if (p->best[i] >= 0)
            fprintf(f, "best %d %d\n", i + 1, p->best[i]);
    if (fclose(f) != 0) {
        remove(tmp);
        return -1;
    }
    if (rename(tmp, path) != 0) {
        remove(tmp);
        return -1;
    }
    return 0;
}

void progress_record_win(Progress *p, int level, int ducks, int level_count)
{
    if (level < 1 || level > PROGRESS_MAX_LEVELS)
        return;
    if (ducks < 0) ducks = 0;
    if (ducks > 3) ducks = 3;
    if (ducks > p->best[level - 1])
        p->best[level - 1] = ducks;
    if (level > p->unlocked)
        return; /* played out of order: unlocks nothing */
    int next = level + 1;
    if (next > level_count)
        next = level_count;
    if (next > p->unlocked)
        p->unlocked = next;
}

int progress_chapter_of(int level)
{
    return level < 1 ? 1 : (level - 1) / PROGRESS_CHAPTER_SIZE + 1;
}

int progress_chapter_need(int chapter)
{
    return chapter <= 1 ? 0 : PROGRESS_CHAPTER2_NEED + (chapter - 2) * PROGRESS_CHAPTER_STEP;
}

int progress_ducks(const Progress *p)
{
    int n = 0;
    for (int i = 0; i < PROGRESS_MAX_LEVELS; i++)
        n += p->best[i] > 0 ? p->best[i] : 0;
    return n;
}

int progress_playable(const Progress *p, int level_count)
{
    int n = p->unlocked < level_count ? p->unlocked : level_count;
    if (n > PROGRESS_MAX_LEVELS)
        n = PROGRESS_MAX_LEVELS;
    int ducks = progress_ducks(p);
    for (int i = 0; i < n; i++)
        if (p->best[i] < 0 && ducks < progress_chapter_need(progress_chapter_of(i + 1)))
            return i;
    return n;
}

void progress_lock_reason(const Progress *p, int level, int level_count, char *buf, size_t n)
{
    if (!n)
        return;
    buf[0] = '\0';
    int open = progress_playable(p, level_count);
    if (level <= open || level < 1 || level > level_count)
        return;
    int first = open + 1; /* the first locked level */
    int chapter = progress_chapter_of(level), ducks = progress_ducks(p);
    if (ducks < progress_chapter_need(chapter) && p->best[level - 1] < 0)
        snprintf(buf, n, "Level %d opens with chapter %d: collect %d ducks (you have %d).", level, chapter,
                 progress_chapter_need(chapter), ducks);
    else if (first <= p->unlocked) /* an earlier chapter's ducks hold it back */
        snprintf(buf, n, "Level %d is locked: chapter %d opens with %d ducks (you have %d).", level,
                 progress_chapter_of(first), progress_chapter_need(progress_chapter_of(first)), ducks);
    else if (level == first)
        snprintf(buf, n, "Level %d is locked: win level %d to open it.", level, level - 1);
    else
        snprintf(buf, n, "Level %d is locked: win levels %d to %d first.", level, first - 1, level - 1);
}
