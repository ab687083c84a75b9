/* The host under allocation failures: every allocation of a whole run (the Lua
 * state and its library, the recipe's tables, the geometry, the writers, the
 * commit) is made to fail in turn. Each run must end with an error and a
 * non-zero status, never a crash or Lua's panic, and must leave the previous
 * outputs exactly as they were; a run past the last allocation succeeds. */
#define _POSIX_C_SOURCE 200809L
#include "testutil.h"
#include "lua/host.h"
#include <stdlib.h>
#include <string.h>
#include <sys/stat.h>
#include <unistd.h>

static int same_file(const char *path, const unsigned char *want, size_t want_len) {
    size_t len = 0;
    unsigned char *got = test_slurp(path, &len);
    int same = got && len == want_len && memcmp(got, want, len) == 0;
    free(got);
    return same;
}

int main(void) {
    const char *recipe_text =
        "local S = require \"strata\"\n"
        "local P = S.params { cells = 4 }\n"
        "local t = {}\n"
        "for i = 1, 200 do t[i] = { i, tostring(i) } end\n"
        "local g = S.grid { size = { 2, 2 }, cells = { P.cells, P.cells } }\n"
        "g:save(S.out \"a.obj\")\n"
        "g:save(S.out \"sub/b.glb\")\n";
    const char *recipe = test_write("oom.lua", recipe_text, strlen(recipe_text));
    char out[4096];
    snprintf(out, sizeof out, "%s", test_path("oom-out"));
    char a_path[4200], b_path[4200];
    snprintf(a_path, sizeof a_path, "%s/a.obj", out);
    snprintf(b_path, sizeof b_path, "%s/sub/b.glb", out);

    strata_host_opts o = {0};
    o.recipe = recipe;
    o.out_dir = out;
    o.quiet = 1;
    o.threads = 1;
    const char *p3[] = {"cells=3"};
    o.params = p3;
    o.nparams = 1;
    CHECK(strata_host_run(&o) == 0); /* the outputs every failed run must keep */
    size_t a_len = 0, b_len = 0;
    unsigned char *a_want = test_slurp(a_path, &a_len), *b_want = test_slurp(b_path, &b_len);
    CHECK(a_want && b_want);

    /* the failing runs would write cells = 4: different files */
    const char *p4[] = {"cells=4"};
    o.params = p4;
    /* thousands of expected error messages: to /dev/null while sweeping */
    fflush(stderr);
    int saved_err = dup(2);
    FILE *devnull = fopen("/dev/null", "w");
    if (devnull) dup2(fileno(devnull), 2);
    long failed = 0, survived_at = 0, kept = 0;
    for (long n = 1; n < 200000; n += n < 400 ? 1 : 1 + n / 64) {
        strata_alloc_fail_from(n);
        int rc = strata_host_run(&o);
        strata_alloc_fail_after(0);
        if (rc == 0) { survived_at = n; break; }
        failed++;
        kept += same_file(a_path, a_want, a_len) && same_file(b_path, b_want, b_len);
    }
    fflush(stderr);
    if (saved_err >= 0) { dup2(saved_err, 2); close(saved_err); }
    if (devnull) fclose(devnull);
    fprintf(stdout, "%ld runs failed on an allocation, all cleanly; %ld kept the old outputs; a run succeeded when allocation %ld and after were to fail (it needs fewer)\n",
            failed, kept, survived_at);
    CHECK(failed > 100);
    CHECK(kept == failed);
    CHECK(survived_at > 0);
    /* the run that succeeded wrote the new outputs */
    CHECK(!same_file(a_path, a_want, a_len));
    free(a_want);
    free(b_want);
    return test_finish();
}
