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

int progress_load(Progress *p, const char *path)
{
    progress_init(p);
    FILE *f = fopen(path, "r");
    if (!f)
        return errno == ENOENT ? 0 : -1;
    char line[256];
    while (fgets(line, sizeof line, f)) {
        int a, b;
        if (sscanf(line, "unlocked %d", &a) == 1) {
            if (a >= 1 && a <= PROGRESS_MAX_LEVELS)
                p->unlocked = a;
        } else if (sscanf(line, "best %d %d", &a, &b) == 2) {
            if (a >= 1 && a <= PROGRESS_MAX_LEVELS && b >= 0 && b <= 3)
                p->best[a - 1] = b;
        }
    }
    fclose(f);
    return 0;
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
    fprintf(f, "# TaiCro progress (levels unlocked, best ducks per level)\nunlocked %d\n", p->unlocked);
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
    int next = level + 1;
    if (next > level_count)
        next = level_count;
    if (next > p->unlocked)
        p->unlocked = next;
}
