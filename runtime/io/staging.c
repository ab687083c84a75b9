/* The output transaction (staging.h): the checks on the output folder, the
 * staging folder, the manifest, the carry-over of foreign files, the swap,
 * and the clean-up after runs killed outright. Moved here from the Lua host
 * unchanged in behaviour and wording; docs/internals.md, "Outputs". */
#define _GNU_SOURCE
#include "io/staging.h"
#include "io/io.h"
#include <dirent.h>
#include <errno.h>
#include <fcntl.h>
#include <limits.h>
#include <signal.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/stat.h>
#include <unistd.h>

#define MANIFEST ".strata-outputs"

struct strata_staging {
    char given[PATH_MAX];    /* the output folder as the caller named it, for messages */
    char out[PATH_MAX];      /* the resolved output folder */
    char parent[PATH_MAX];
    char base[NAME_MAX + 1];
    char staging[PATH_MAX];  /* parent/.base.staging-PID: the new outputs */
    char old[PATH_MAX];      /* parent/.base.old-PID: the old outputs, while they are removed */
    int out_existed;         /* the output folder was there at begin: abort leaves it */
};

static int mkdirs(const char *path) {
    char buf[4096];
    if (snprintf(buf, sizeof buf, "%s", path) >= (int)sizeof buf) return -1;
    for (char *p = buf + 1; *p; p++)
        if (*p == '/') {
            *p = 0;
            if (mkdir(buf, 0777) && errno != EEXIST) return -1;
            *p = '/';
        }
    if (mkdir(buf, 0777) && errno != EEXIST) return -1;
    return 0;
}

static void remove_tree(const char *path) {
    DIR *d = opendir(path);
    if (d) {
        struct dirent *e;
        while ((e = readdir(d))) {
            if (!strcmp(e->d_name, ".") || !strcmp(e->d_name, "..")) continue;
            char s[4096];
            snprintf(s, sizeof s, "%s/%s", path, e->d_name);
            struct stat st;
            if (lstat(s, &st) == 0 && S_ISDIR(st.st_mode)) remove_tree(s);
            else remove(s);
        }
        closedir(d);
    }
    rmdir(path);
}

/* ---- lists of relative file names ---- */
typedef struct name_list { char **v; size_t n, cap; int failed; } name_list;

/* An allocation failure marks the list failed, so one check at the end covers
 * every add (commit then refuses with STRATA_ERR_NOMEM). */
static void list_add(name_list *l, const char *s) {
    if (l->failed) return;
    if (l->n == l->cap) {
        size_t cap = l->cap ? 2 * l->cap : 32;
        char **v = strata_realloc(l->v, cap * sizeof *v);
        if (!v) { l->failed = 1; return; }
        l->v = v;
        l->cap = cap;
    }
    size_t len = strlen(s) + 1;
    char *c = strata_malloc(len);
    if (!c) { l->failed = 1; return; }
    memcpy(c, s, len);
    l->v[l->n++] = c;
}

static void list_free(name_list *l) {
    for (size_t i = 0; i < l->n; i++) strata_free(l->v[i]);
    strata_free(l->v);
}

static int list_has(const name_list *l, const char *s) {
    for (size_t i = 0; i < l->n; i++)
        if (!strcmp(l->v[i], s)) return 1;
    return 0;
}

static void collect_files(const char *root, const char *rel, name_list *out) {
    char dir[4096];
    snprintf(dir, sizeof dir, "%s%s%s", root, *rel ? "/" : "", rel);
    DIR *d = opendir(dir);
    if (!d) return;
    struct dirent *e;
    while ((e = readdir(d))) {
        if (!strcmp(e->d_name, ".") || !strcmp(e->d_name, "..")) continue;
        char r[4096], full[8200];
        snprintf(r, sizeof r, "%s%s%s", rel, *rel ? "/" : "", e->d_name);
        snprintf(full, sizeof full, "%s/%s", root, r);
        struct stat st;
        if (lstat(full, &st) != 0) continue;
        if (S_ISDIR(st.st_mode)) collect_files(root, r, out);
        else list_add(out, r);
    }
    closedir(d);
}

static int name_cmp(const void *a, const void *b) { return strcmp(*(char *const *)a, *(char *const *)b); }

/* ---- the output folder ---- */

static int is_ancestor_or_same(const char *a, const char *b) {
    size_t n = strlen(a);
    if (n == 1 && a[0] == '/') return 1;
    return strncmp(a, b, n) == 0 && (b[n] == 0 || b[n] == '/');
}

/* Checks the output folder and fills p's paths (realpath of its parent when it
 * does not exist yet); STRATA_ERR_INVALID with the reason when refused. */
static strata_status resolve_out(strata_context *ctx, const char *given, const char *recipe_dir, strata_staging *p) {
    if (!given || !*given)
        return strata_fail(ctx, STRATA_ERR_INVALID,
                           "--out \"\": the output folder is empty; give a folder (such as out/level)");
    struct stat st;
    if (stat(given, &st) == 0) {
        if (!S_ISDIR(st.st_mode))
            return strata_fail(ctx, STRATA_ERR_INVALID, "--out %s: exists and is not a folder", given);
        if (!realpath(given, p->out)) return strata_fail(ctx, STRATA_ERR_INVALID, "--out %s: %s", given, strerror(errno));
    } else {
        /* not there yet: make its parent, then resolve that */
        char tmp[PATH_MAX];
        if (snprintf(tmp, sizeof tmp, "%s", given) >= (int)sizeof tmp)
            return strata_fail(ctx, STRATA_ERR_INVALID, "--out: path too long");
        size_t n = strlen(tmp);
        while (n > 1 && tmp[n - 1] == '/') tmp[--n] = 0;
        char *slash = strrchr(tmp, '/');
        const char *base = slash ? slash + 1 : tmp;
        char parent[PATH_MAX];
        if (!slash) snprintf(parent, sizeof parent, ".");
        else if (slash == tmp) snprintf(parent, sizeof parent, "/");
        else snprintf(parent, sizeof parent, "%.*s", (int)(slash - tmp), tmp);
        if (!strcmp(base, ".") || !strcmp(base, ".."))
            return strata_fail(ctx, STRATA_ERR_INVALID, "--out %s: name the output folder itself", given);
        if (mkdirs(parent) != 0)
            return strata_fail(ctx, STRATA_ERR_INVALID, "--out %s: cannot create %s: %s", given, parent, strerror(errno));
        char rp[PATH_MAX];
        if (!realpath(parent, rp) ||
            snprintf(p->out, sizeof p->out, "%s%s%s", rp, strcmp(rp, "/") ? "/" : "", base) >= (int)sizeof p->out)
            return strata_fail(ctx, STRATA_ERR_INVALID, "--out %s: %s", given, strerror(errno ? errno : ENAMETOOLONG));
    }
    if (!strcmp(p->out, "/"))
        return strata_fail(ctx, STRATA_ERR_INVALID, "--out %s: the root folder cannot be an output folder", given);
    /* the output folder is replaced as a whole at the end of a run: it must not
     * hold the working folder or the recipe */
    char cwd[PATH_MAX];
    if (getcwd(cwd, sizeof cwd) && is_ancestor_or_same(p->out, cwd))
        return strata_fail(ctx, STRATA_ERR_INVALID,
                           "--out %s: that folder holds the current folder; outputs replace their folder as a "
                           "whole, so give a folder of their own (such as out/level)", given);
    if (recipe_dir && *recipe_dir && is_ancestor_or_same(p->out, recipe_dir))
        return strata_fail(ctx, STRATA_ERR_INVALID,
                           "--out %s: that folder holds the recipe; give the outputs a folder of their own", given);
    char *slash = strrchr(p->out, '/');
    snprintf(p->base, sizeof p->base, "%s", slash + 1);
    if (slash == p->out) snprintf(p->parent, sizeof p->parent, "/");
    else snprintf(p->parent, sizeof p->parent, "%.*s", (int)(slash - p->out), p->out);
    long pid = (long)getpid();
    if (snprintf(p->staging, sizeof p->staging, "%s/.%s.staging-%ld", p->parent, p->base, pid) >= (int)sizeof p->staging ||
        snprintf(p->old, sizeof p->old, "%s/.%s.old-%ld", p->parent, p->base, pid) >= (int)sizeof p->old)
        return strata_fail(ctx, STRATA_ERR_INVALID, "--out %s: path too long", given);
    return STRATA_OK;
}

/* Whether the digits at p name a process that is gone (killed outright);
 * *end is set past them. */
static int pid_gone(const char *p, char **end) {
    long pid = strtol(p, end, 10);
    if (pid <= 0 || *end == p || pid == (long)getpid()) return 0;
    return kill((pid_t)pid, 0) != 0 && errno == ESRCH; /* alive, or not ours to judge: kept */
}

/* Whether name is "PREFIX<pid>" of a process that is gone. */
static int dead_pid(const char *name, const char *prefix) {
    size_t n = strlen(prefix);
    char *end;
    return strncmp(name, prefix, n) == 0 && pid_gone(name + n, &end) && !*end;
}

/* Finishes what runs killed outright (SIGKILL, power loss) left: their staging
 * folders are removed; an old output folder set aside by the two-rename
 * fallback is put back when the new one never arrived, else removed; inside
 * the output folder, temporary files and staging folders of older versions. */
static void remove_stale(const strata_staging *p) {
    char staging_prefix[NAME_MAX + 32], old_prefix[NAME_MAX + 32];
    snprintf(staging_prefix, sizeof staging_prefix, ".%s.staging-", p->base);
    snprintf(old_prefix, sizeof old_prefix, ".%s.old-", p->base);
    DIR *d = opendir(p->parent);
    if (d) {
        struct dirent *e;
        while ((e = readdir(d))) {
            int staging = dead_pid(e->d_name, staging_prefix);
            int old = !staging && dead_pid(e->d_name, old_prefix);
            if (!staging && !old) continue;
            char path[PATH_MAX + NAME_MAX + 2];
            snprintf(path, sizeof path, "%s/%s", p->parent, e->d_name);
            struct stat st;
            if (old && stat(p->out, &st) != 0 && rename(path, p->out) == 0) continue;
            remove_tree(path);
        }
        closedir(d);
    }
    d = opendir(p->out);
    if (!d) return;
    struct dirent *e;
    while ((e = readdir(d))) {
        const char *q = NULL;
        if (!strncmp(e->d_name, ".staging-", 9)) q = e->d_name + 9;
        else if (e->d_name[0] == '.' && (q = strstr(e->d_name, ".tmp."))) q += 5;
        char *end;
        if (!q || !pid_gone(q, &end)) continue;
        char path[PATH_MAX + NAME_MAX + 2];
        snprintf(path, sizeof path, "%s/%s", p->out, e->d_name);
        struct stat st;
        if (lstat(path, &st) == 0 && S_ISDIR(st.st_mode)) remove_tree(path);
        else remove(path);
    }
    closedir(d);
}

strata_status strata_staging_begin(strata_context *ctx, const char *out_dir, const char *recipe_dir,
                                   strata_staging **out) {
    *out = NULL;
    /* large (five paths): on the heap, not the caller's stack */
    strata_staging *st = strata_calloc(1, sizeof *st);
    if (!st) return strata_fail(ctx, STRATA_ERR_NOMEM, "%s: out of memory", out_dir ? out_dir : "--out");
    strata_status s = resolve_out(ctx, out_dir, recipe_dir, st);
    if (s != STRATA_OK) {
        strata_free(st);
        return s;
    }
    snprintf(st->given, sizeof st->given, "%s", out_dir);
    remove_stale(st);
    struct stat sb;
    st->out_existed = stat(st->out, &sb) == 0; /* after remove_stale: it may have put the old folder back */
    if (mkdirs(st->staging) != 0) {
        int e = errno;
        strata_free(st);
        return strata_fail(ctx, STRATA_ERR_IO, "%s: cannot create the output folder: %s", out_dir, strerror(e));
    }
    *out = st;
    return STRATA_OK;
}

const char *strata_staging_dir(const strata_staging *st) { return st->staging; }
const char *strata_staging_out(const strata_staging *st) { return st->out; }

/* ---- the commit ---- */

/* The previous run's manifest: the files strata wrote there. */
static void read_manifest(const char *out, name_list *l) {
    char path[PATH_MAX + 32];
    snprintf(path, sizeof path, "%s/" MANIFEST, out);
    FILE *f = fopen(path, "r");
    if (!f) return;
    char line[4096];
    while (fgets(line, sizeof line, f)) {
        line[strcspn(line, "\n")] = 0;
        if (*line) list_add(l, line);
    }
    fclose(f);
}

/* Copies into the new folder what the old one holds that strata did not write
 * (a designer's notes, a folder another tool fills): hard links, so nothing is
 * copied; symbolic links are recreated. Strata's own files of the last run
 * that this run did not write are left behind: a renamed output must not
 * linger to be picked up by a build pipeline. The first failure is the
 * context's message; the others are still tried, the commit fails anyway. */
static int carry_foreign(strata_context *ctx, const char *old_root, const char *new_root, const char *rel,
                         const name_list *ours) {
    char dir[PATH_MAX];
    snprintf(dir, sizeof dir, "%s%s%s", old_root, *rel ? "/" : "", rel);
    DIR *d = opendir(dir);
    if (!d) return 0;
    int rc = 0;
    struct dirent *e;
    while ((e = readdir(d))) {
        if (!strcmp(e->d_name, ".") || !strcmp(e->d_name, "..")) continue;
        if (!*rel && !strcmp(e->d_name, MANIFEST)) continue;
        char r[PATH_MAX], from[2 * PATH_MAX], to[2 * PATH_MAX];
        snprintf(r, sizeof r, "%s%s%s", rel, *rel ? "/" : "", e->d_name);
        snprintf(from, sizeof from, "%s/%s", old_root, r);
        snprintf(to, sizeof to, "%s/%s", new_root, r);
        struct stat st, tt;
        if (lstat(from, &st) != 0) continue;
        int failed = 0;
        if (S_ISDIR(st.st_mode)) {
            int made = lstat(to, &tt) != 0;
            if (made && mkdir(to, st.st_mode & 07777) != 0) {
                failed = 1;
            } else {
                if (carry_foreign(ctx, old_root, new_root, r, ours)) rc = -1;
                /* a folder that held only strata's old files goes with them; an
                 * empty folder someone made stays */
                if (made && rmdir(to) == 0) {
                    DIR *od = opendir(from);
                    int empty = 1;
                    struct dirent *oe;
                    while (od && (oe = readdir(od)))
                        if (strcmp(oe->d_name, ".") && strcmp(oe->d_name, "..")) { empty = 0; break; }
                    if (od) closedir(od);
                    if (empty) mkdir(to, st.st_mode & 07777);
                }
            }
        } else if (list_has(ours, r) || lstat(to, &tt) == 0) {
            continue; /* strata's, or replaced by this run */
        } else if (S_ISLNK(st.st_mode)) {
            char target[PATH_MAX];
            ssize_t n = readlink(from, target, sizeof target - 1);
            if (n < 0) failed = 1;
            else {
                target[n] = 0;
                if (symlink(target, to) != 0) failed = 1;
            }
        } else if (link(from, to) != 0) {
            failed = 1;
        }
        if (failed) {
            if (!rc) strata_fail(ctx, STRATA_ERR_IO, "cannot keep %s in the new outputs: %s", from, strerror(errno));
            rc = -1;
        }
    }
    closedir(d);
    return rc;
}

static void fsync_dir(const char *path) {
    int fd = open(path, O_RDONLY | O_DIRECTORY);
    if (fd >= 0) { fsync(fd); close(fd); }
}

/* The manifest of this run, inside the new folder before it goes live. */
static strata_status write_manifest(strata_context *ctx, const strata_staging *p, const name_list *written) {
    size_t len = 0;
    for (size_t i = 0; i < written->n; i++) len += strlen(written->v[i]) + 1;
    char *text = strata_malloc(len + 1), *q = text;
    if (!text) return strata_fail(ctx, STRATA_ERR_NOMEM, "%s: out of memory for the list of outputs", p->given);
    for (size_t i = 0; i < written->n; i++) q += sprintf(q, "%s\n", written->v[i]);
    char mpath[PATH_MAX + 32];
    snprintf(mpath, sizeof mpath, "%s/" MANIFEST, p->staging);
    strata_status s = strata_write_file_atomic(ctx, mpath, text, (size_t)(q - text));
    strata_free(text);
    return s;
}

/* Commits the staging folder as the output folder, in one step. */
static strata_status commit_outputs(strata_context *ctx, const strata_staging *p) {
    name_list written = {0}, ours = {0};
    collect_files(p->staging, "", &written);
    if (written.n) qsort(written.v, written.n, sizeof *written.v, name_cmp);
    struct stat st;
    int had_old = stat(p->out, &st) == 0;
    strata_status s = STRATA_OK;
    if (had_old) {
        read_manifest(p->out, &ours);
        if (!ours.failed && carry_foreign(ctx, p->out, p->staging, "", &ours)) s = STRATA_ERR_IO;
    }
    if (written.failed || ours.failed)
        s = strata_fail(ctx, STRATA_ERR_NOMEM, "%s: out of memory for the list of outputs", p->given);
    if (s == STRATA_OK) s = write_manifest(ctx, p, &written);
    list_free(&written);
    list_free(&ours);
    if (s != STRATA_OK) return s;
    fsync_dir(p->staging);
    /* a stop before the switch: nothing is committed */
    if ((s = strata_check_stop(ctx, p->given)) != STRATA_OK) return s;
    if (!had_old) {
        if (rename(p->staging, p->out) != 0)
            return strata_fail(ctx, STRATA_ERR_IO, "cannot move the outputs into %s: %s", p->out, strerror(errno));
    } else if (renameat2(AT_FDCWD, p->staging, AT_FDCWD, p->out, RENAME_EXCHANGE) == 0) {
        /* p->staging now holds the old outputs */
        remove_tree(p->staging);
    } else if (errno == EINVAL || errno == ENOSYS || errno == ENOTSUP) {
        /* a file system without the exchange: set the old folder aside, put the
         * new one in place; a kill in between leaves the old one set aside,
         * and the next run puts it back (remove_stale) */
        if (rename(p->out, p->old) != 0 || rename(p->staging, p->out) != 0) {
            s = strata_fail(ctx, STRATA_ERR_IO, "cannot move the outputs into %s: %s", p->out, strerror(errno));
            rename(p->old, p->out);
            return s;
        }
        remove_tree(p->old);
    } else {
        return strata_fail(ctx, STRATA_ERR_IO, "cannot switch %s to the new outputs: %s", p->out, strerror(errno));
    }
    fsync_dir(p->parent);
    return STRATA_OK;
}

strata_status strata_staging_commit(strata_context *ctx, strata_staging *st) {
    strata_status s = commit_outputs(ctx, st);
    if (s != STRATA_OK) strata_staging_abort(st);
    else strata_free(st);
    return s;
}

void strata_staging_abort(strata_staging *st) {
    if (!st) return;
    remove_tree(st->staging);
    if (!st->out_existed) rmdir(st->out); /* only if empty: a failed run leaves no new folder */
    strata_free(st);
}
