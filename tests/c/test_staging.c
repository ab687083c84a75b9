/* The output transaction (runtime/io/staging.h), driven directly: a commit
 * replaces the previous folder and keeps files strata did not write, an
 * abort leaves the previous outputs and no staging folder, --out values that
 * would replace too much are refused, and the leftovers of a run killed
 * outright (a dead pid's staging folder or old folder set aside) are put
 * right by the next begin. */
#define _GNU_SOURCE
#include "testutil.h"
#include "io/io.h"
#include "io/staging.h"
#include <dirent.h>
#include <limits.h>
#include <stdlib.h>
#include <string.h>
#include <sys/stat.h>
#include <unistd.h>

/* Far above any pid_max (at most 2^22 on Linux): never a live process. */
#define DEAD_PID "999999999"

static void put(const char *path, const char *text) {
    FILE *f = fopen(path, "wb");
    if (f) { fputs(text, f); fclose(f); }
}

static int has_text(const char *path, const char *text) {
    size_t len;
    unsigned char *b = test_slurp(path, &len);
    int ok = b && len == strlen(text) && !memcmp(b, text, len);
    free(b);
    return ok;
}

/* Number of entries of dir whose name contains part. */
static int count_named(const char *dir, const char *part) {
    DIR *d = opendir(dir);
    if (!d) return -1;
    int n = 0;
    struct dirent *e;
    while ((e = readdir(d)))
        if (strstr(e->d_name, part)) n++;
    closedir(d);
    return n;
}

static void cat(char *buf, size_t n, const char *a, const char *b) {
    if (snprintf(buf, n, "%s/%s", a, b) >= (int)n) buf[0] = 0; /* too long: names nothing */
}

/* One whole run: begin, write the given files into the staging folder, commit. */
static strata_status run(strata_context *ctx, const char *out, const char *const *files, int nfiles) {
    strata_staging *st;
    strata_status s = strata_staging_begin(ctx, out, NULL, &st);
    if (s != STRATA_OK) return s;
    for (int i = 0; i < nfiles; i++) {
        char p[PATH_MAX + 64];
        cat(p, sizeof p, strata_staging_dir(st), files[i]);
        char *slash = strrchr(p, '/');
        if (strchr(files[i], '/')) { *slash = 0; mkdir(p, 0777); *slash = '/'; }
        if ((s = strata_write_file_atomic(ctx, p, files[i], strlen(files[i]))) != STRATA_OK) {
            strata_staging_abort(st);
            return s;
        }
    }
    return strata_staging_commit(ctx, st);
}

static void test_commit(strata_context *ctx) {
    const char *out = test_path("commit/o");
    const char *parent = test_path("commit");
    const char *first[] = {"a.obj", "sub/b.obj"};
    CHECK_OK(ctx, run(ctx, out, first, 2));
    char p[PATH_MAX + 64], q[PATH_MAX + 64];
    cat(p, sizeof p, out, "sub/b.obj");
    CHECK(has_text(p, "sub/b.obj"));
    cat(p, sizeof p, out, ".strata-outputs");
    CHECK(has_text(p, "a.obj\nsub/b.obj\n"));

    /* a designer's file and folder in the output folder */
    cat(p, sizeof p, out, "notes.txt");
    put(p, "mine");
    struct stat before, after;
    CHECK(stat(p, &before) == 0);
    cat(q, sizeof q, out, "theirs");
    mkdir(q, 0777);
    cat(q, sizeof q, out, "theirs/x.txt");
    put(q, "x");
    struct stat out_before;
    CHECK(stat(out, &out_before) == 0);

    const char *second[] = {"a.obj", "c.obj"};
    CHECK_OK(ctx, run(ctx, out, second, 2));
    /* the new set is in place: a new folder swapped in whole, not files
     * replaced one by one inside the old one */
    struct stat out_after;
    CHECK(stat(out, &out_after) == 0 && out_after.st_ino != out_before.st_ino);
    cat(p, sizeof p, out, "c.obj");
    CHECK(has_text(p, "c.obj"));
    cat(p, sizeof p, out, "sub/b.obj");
    CHECK(!test_exists(p)); /* strata's output of the last run, not written this time */
    cat(p, sizeof p, out, "sub");
    CHECK(!test_exists(p)); /* its folder went with it */
    cat(p, sizeof p, out, ".strata-outputs");
    CHECK(has_text(p, "a.obj\nc.obj\n"));
    /* foreign files kept, as hard links (the same file, nothing copied) */
    cat(p, sizeof p, out, "notes.txt");
    CHECK(has_text(p, "mine"));
    CHECK(stat(p, &after) == 0 && after.st_ino == before.st_ino);
    CHECK(has_text(q, "x"));
    CHECK(count_named(parent, "staging") == 0);
    CHECK(count_named(parent, ".old-") == 0);
}

static void test_abort(strata_context *ctx) {
    const char *out = test_path("abort/o");
    const char *parent = test_path("abort");
    const char *files[] = {"a.obj"};
    CHECK_OK(ctx, run(ctx, out, files, 1));
    char p[PATH_MAX + 64];

    strata_staging *st;
    CHECK_OK(ctx, strata_staging_begin(ctx, out, NULL, &st));
    CHECK(count_named(parent, ".o.staging-") == 1);
    cat(p, sizeof p, strata_staging_dir(st), "a.obj");
    put(p, "half");
    cat(p, sizeof p, strata_staging_dir(st), "new.obj");
    put(p, "new");
    strata_staging_abort(st);
    cat(p, sizeof p, out, "a.obj");
    CHECK(has_text(p, "a.obj"));
    cat(p, sizeof p, out, "new.obj");
    CHECK(!test_exists(p));
    CHECK(count_named(parent, "staging") == 0);

    /* a stop before the swap commits nothing */
    CHECK_OK(ctx, strata_staging_begin(ctx, out, NULL, &st));
    cat(p, sizeof p, strata_staging_dir(st), "a.obj");
    put(p, "stopped");
    strata_request_stop(STRATA_STOP_SIGNAL);
    CHECK(strata_staging_commit(ctx, st) == STRATA_ERR_INTERRUPTED);
    strata_clear_stop();
    cat(p, sizeof p, out, "a.obj");
    CHECK(has_text(p, "a.obj"));
    CHECK(count_named(parent, "staging") == 0);

    /* an aborted first run leaves no output folder */
    const char *fresh = test_path("abort/fresh");
    CHECK_OK(ctx, strata_staging_begin(ctx, fresh, NULL, &st));
    strata_staging_abort(st);
    CHECK(!test_exists(fresh));
    CHECK(count_named(parent, "staging") == 0);
    strata_staging_abort(NULL);
}

/* begin refuses: status, a message with the wording and the folder, and nothing made. */
static void refused(strata_context *ctx, const char *out, const char *recipe_dir, const char *words) {
    strata_staging *st = (strata_staging *)1;
    strata_status s = strata_staging_begin(ctx, out, recipe_dir, &st);
    const char *msg = strata_last_error(ctx);
    int ok = s == STRATA_ERR_INVALID && st == NULL && strstr(msg, words) && strstr(msg, "--out");
    if (!ok) fprintf(stderr, "--out '%s': %s: %s\n", out, strata_status_name(s), msg);
    CHECK(ok);
    if (s == STRATA_OK) strata_staging_abort(st);
}

static void test_refused(strata_context *ctx) {
    refused(ctx, "", NULL, "--out \"\": the output folder is empty");
    refused(ctx, "/", NULL, "--out /: the root folder cannot be an output folder");
    const char *file = test_write("refused-file", "x", 1);
    refused(ctx, file, NULL, "exists and is not a folder");
    char msg[PATH_MAX + 64];
    snprintf(msg, sizeof msg, "--out %s: exists and is not a folder", file);
    refused(ctx, file, NULL, msg);

    char cwd[PATH_MAX];
    CHECK(getcwd(cwd, sizeof cwd) != NULL);
    const char *work = test_path("refused/work/deeper");
    char mk[PATH_MAX];
    snprintf(mk, sizeof mk, "mkdir -p '%s'", work);
    CHECK(system(mk) == 0);
    CHECK(chdir(work) == 0);
    refused(ctx, ".", NULL, "holds the current folder");
    refused(ctx, "..", NULL, "holds the current folder");
    refused(ctx, test_path("refused"), NULL, "holds the current folder");
    refused(ctx, "sub/..", NULL, "name the output folder itself"); /* not there yet, ends in .. */
    CHECK(chdir(cwd) == 0);

    const char *recipes = test_path("refused/recipes");
    mkdir(recipes, 0777);
    refused(ctx, recipes, recipes, "--out");
    refused(ctx, recipes, recipes, "that folder holds the recipe");
    refused(ctx, test_path("refused"), recipes, "that folder holds the recipe");
    /* a folder beside the recipe's is fine */
    strata_staging *st;
    CHECK_OK(ctx, strata_staging_begin(ctx, test_path("refused/out"), recipes, &st));
    strata_staging_abort(st);
    CHECK(!test_exists(test_path("refused/out")));
    CHECK(count_named(test_path("refused"), "staging") == 0);
}

static void test_recovery(strata_context *ctx) {
    const char *parent = test_path("stale");
    const char *out = test_path("stale/o");
    char p[PATH_MAX + 64], q[PATH_MAX + 64];
    mkdir(parent, 0777);

    /* killed between the two renames of the fallback: the old outputs set
     * aside, no output folder; the next begin puts them back */
    cat(p, sizeof p, parent, ".o.old-" DEAD_PID);
    mkdir(p, 0777);
    cat(q, sizeof q, p, "a.obj");
    put(q, "old");
    /* and a dead run's staging folder beside it */
    cat(p, sizeof p, parent, ".o.staging-" DEAD_PID);
    mkdir(p, 0777);
    cat(q, sizeof q, p, "half.obj");
    put(q, "half");
    /* a live process's staging folder (ours under another pid would be
     * someone else's run) is not touched: pid 1 is alive */
    cat(p, sizeof p, parent, ".o.staging-1");
    mkdir(p, 0777);

    strata_staging *st;
    CHECK_OK(ctx, strata_staging_begin(ctx, out, NULL, &st));
    cat(p, sizeof p, out, "a.obj");
    CHECK(has_text(p, "old"));
    cat(p, sizeof p, parent, ".o.old-" DEAD_PID);
    CHECK(!test_exists(p));
    cat(p, sizeof p, parent, ".o.staging-" DEAD_PID);
    CHECK(!test_exists(p));
    cat(p, sizeof p, parent, ".o.staging-1");
    CHECK(test_exists(p));
    strata_staging_abort(st);
    /* the restored folder existed at begin: an abort keeps it */
    cat(p, sizeof p, out, "a.obj");
    CHECK(has_text(p, "old"));

    /* a dead run's old folder when the output folder is there (the new one
     * arrived): removed, the outputs untouched */
    cat(p, sizeof p, parent, ".o.old-" DEAD_PID);
    mkdir(p, 0777);
    cat(q, sizeof q, p, "a.obj");
    put(q, "older");
    /* and inside the output folder: an older version's staging folder and a
     * writer's temporary file of a dead pid */
    cat(p, sizeof p, out, ".staging-" DEAD_PID);
    mkdir(p, 0777);
    cat(p, sizeof p, out, ".a.obj.tmp." DEAD_PID ".1");
    put(p, "tmp");
    CHECK_OK(ctx, strata_staging_begin(ctx, out, NULL, &st));
    cat(p, sizeof p, parent, ".o.old-" DEAD_PID);
    CHECK(!test_exists(p));
    cat(p, sizeof p, out, "a.obj");
    CHECK(has_text(p, "old"));
    cat(p, sizeof p, out, ".staging-" DEAD_PID);
    CHECK(!test_exists(p));
    cat(p, sizeof p, out, ".a.obj.tmp." DEAD_PID ".1");
    CHECK(!test_exists(p));
    strata_staging_abort(st);
    cat(p, sizeof p, parent, ".o.staging-1");
    rmdir(p);
}

int main(void) {
    strata_context *ctx = strata_context_new();
    test_commit(ctx);
    test_abort(ctx);
    test_refused(ctx);
    test_recovery(ctx);
    strata_context_release(ctx);
    return test_finish();
}
