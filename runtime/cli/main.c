/* The strata command. */
#define _POSIX_C_SOURCE 200809L /* setenv, execv */
#include "lua/host.h"
#include "core/core.h"
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <unistd.h>

static void usage(FILE *f) {
    fprintf(f,
            "usage: strata [run] [RECIPE] [options]\n"
            "  Runs a Lua recipe (default recipes/canyon.lua); outputs go to out/<recipe name>/.\n"
            "       strata help [OPERATION]   the operations by kind, or one in full (strata help mesh:displace)\n"
            "       strata params RECIPE [-p key=value ...] [--params FILE ...]\n"
            "                                 the recipe's parameters: name, type, default, value, where\n"
            "                                 the value came from, comment\n"
            "       strata stubs DIR          write DIR/strata.lua, type annotations for lua-language-server\n"
            "       strata doc --check|--write FILE\n"
            "                                 check or regenerate the reference part of docs/lua-api.md\n"
            "options:\n"
            "  --out DIR            output folder (default out/<recipe name>)\n"
            "  -p key.path=value    override a parameter declared with S.params (repeatable)\n"
            "  --params FILE        read parameters from FILE: key.path=value lines, FILE.lua (a chunk\n"
            "                       returning a table) or FILE.json (an object); repeatable, and with\n"
            "                       -p applied in command-line order, a later one winning\n"
            "  --threads N          threads for every stage, 1 to 256 (default: all cores)\n"
            "  --preview            also write preview.png beside the outputs\n"
            "  --memory-cap GIB     the most memory the whole run may hold, Lua included; steps\n"
            "                       that would pass it are refused (default 3/4 of RAM)\n"
            "  --timeout SECONDS    stop the run (no outputs committed, exit 124) after this long\n"
            "  --sandbox            run the recipe with allow-listed Lua: no io, os, debug, C modules\n"
            "                       or bytecode; reads only under its folder and --allow-read paths,\n"
            "                       writes only its outputs\n"
            "  --allow-read PATH    with --sandbox: a file or folder the recipe may also read (repeatable)\n"
            "  --quiet              print only warnings and errors\n"
            "  --version            print the version\n");
}

/* Transparent huge pages for the heap. A 1 km level's grids, ray-tracing
 * trees and reduction arrays are hundreds of MB touched once each, and with
 * 4 KiB pages a fifth to a third of some stages went to the kernel mapping
 * and zeroing pages (perf: clear_page_erms and the page-fault path on top of
 * the stamp, path and UV stages of canyon-1000). glibc (2.35 and later)
 * backs its large allocations with transparent huge pages when the tunable
 * glibc.malloc.hugetlb=1 is set, and it reads tunables only when a program
 * starts: so strata starts itself once more with the tunable added. Results
 * do not change (nothing depends on addresses); canyon-1000 went from 13.9 s
 * to 12.3 s (docs/bench.md). Skipped when the kernel has THP off, when the
 * tunable is already given, on the second start, and with STRATA_HUGEPAGES=0
 * (e.g. under valgrind, where /proc/self/exe is not strata). */
static void restart_with_huge_pages(char **argv) {
    const char *opt = getenv("STRATA_HUGEPAGES");
    if ((opt && !strcmp(opt, "0")) || getenv("STRATA_RESTARTED")) return;
    const char *t = getenv("GLIBC_TUNABLES");
    if (t && strstr(t, "glibc.malloc.hugetlb")) return;
    FILE *f = fopen("/sys/kernel/mm/transparent_hugepage/enabled", "r");
    if (!f) return;
    char mode[128] = "";
    size_t n = fread(mode, 1, sizeof mode - 1, f);
    fclose(f);
    mode[n] = 0;
    if (!strstr(mode, "[always]") && !strstr(mode, "[madvise]")) return;
    char value[4096];
    int len = snprintf(value, sizeof value, "%s%sglibc.malloc.hugetlb=1", t ? t : "", t && *t ? ":" : "");
    if (len < 0 || (size_t)len >= sizeof value) return;
    if (setenv("GLIBC_TUNABLES", value, 1) || setenv("STRATA_RESTARTED", "1", 1)) return;
    fflush(NULL);
    execv("/proc/self/exe", argv);
    /* could not start again: go on as we are, without leaving a false trail */
    if (t) setenv("GLIBC_TUNABLES", t, 1);
    else unsetenv("GLIBC_TUNABLES");
    unsetenv("STRATA_RESTARTED");
}

int main(int argc, char **argv) {
    restart_with_huge_pages(argv);
    strata_host_opts o = {0};
    o.recipe = "recipes/canyon.lua";
    /* -p values and --params files in one list, in command-line order (a later
     * one wins); the flags marking the files share its block, so every
     * free(params) below frees both */
    const char **params = calloc((size_t)argc + 1, sizeof *params + 1);
    char *params_is_file = params ? (char *)(params + argc + 1) : NULL;
    const char **allow = calloc((size_t)argc + 1, sizeof *allow);
    int i = 1;
    if (argc >= 2 && (!strcmp(argv[1], "help") || !strcmp(argv[1], "stubs") || !strcmp(argv[1], "doc"))) {
        free(params); free(allow);
        return strata_host_tool(argv[1], argc - 2, (const char *const *)argv + 2);
    }
    if (i < argc && strcmp(argv[i], "run") == 0) i++;
    else if (i < argc && strcmp(argv[i], "params") == 0) { o.params_only = 1; i++; }
    int have_recipe = 0;
    for (; i < argc; i++) {
        const char *a = argv[i];
        int more = i + 1 < argc;
        if (!strcmp(a, "--help") || !strcmp(a, "-h")) { usage(stdout); free(params); free(allow); return 0; }
        else if (!strcmp(a, "--version")) { printf("strata %s\n", STRATA_VERSION); free(params); free(allow); return 0; }
        else if (!strcmp(a, "--out") && more) o.out_dir = argv[++i];
        else if (!strcmp(a, "-p") && more) params[o.nparams++] = argv[++i];
        else if (!strncmp(a, "-p", 2) && a[2]) params[o.nparams++] = a + 2;
        else if (!strcmp(a, "--params") && more) { params_is_file[o.nparams] = 1; params[o.nparams++] = argv[++i]; }
        else if (!strcmp(a, "--threads") && more) {
            char *end;
            long n = strtol(argv[++i], &end, 10);
            /* the pool's limit (core.h): refused, not silently cut to fewer threads */
            if (*end || n < 1 || n > STRATA_MAX_THREADS) {
                fprintf(stderr, "strata: --threads %s: expected a whole number from 1 to %d\n", argv[i],
                        STRATA_MAX_THREADS);
                free(params); free(allow);
                return 2;
            }
            o.threads = (int)n;
        } else if (!strcmp(a, "--memory-cap") && more) {
            char *end;
            double gib = strtod(argv[++i], &end);
            if (*end || !(gib > 0) || gib > 1e6) {
                fprintf(stderr, "strata: --memory-cap %s: expected a positive number of GiB\n", argv[i]);
                free(params); free(allow);
                return 2;
            }
            o.memory_cap_bytes = (unsigned long long)(gib * 1073741824.0);
            if (o.memory_cap_bytes < (16ull << 20)) {
                fprintf(stderr, "strata: --memory-cap %s: that is %llu bytes; a run needs at least 16 MiB (0.016 GiB)\n",
                        argv[i], o.memory_cap_bytes);
                free(params); free(allow);
                return 2;
            }
        } else if (!strcmp(a, "--timeout") && more) {
            char *end;
            double t = strtod(argv[++i], &end);
            if (*end || end == argv[i] || !(t > 0) || t > 1e7) {
                fprintf(stderr, "strata: --timeout %s: expected a positive number of seconds\n", argv[i]);
                free(params); free(allow);
                return 2;
            }
            o.timeout_seconds = t;
        } else if (!strcmp(a, "--sandbox")) o.sandbox = 1;
        else if (!strcmp(a, "--allow-read") && more) {
            allow[o.nallow_read++] = argv[++i];
        } else if (!strcmp(a, "--preview")) o.preview = 1;
        else if (!strcmp(a, "--quiet")) o.quiet = 1;
        else if (a[0] == '-' ) {
            fprintf(stderr, "strata: unknown option '%s'%s\n", a, more ? "" : " (or missing value)");
            usage(stderr);
            free(params); free(allow);
            return 2;
        } else if (!have_recipe) { o.recipe = a; have_recipe = 1; }
        else { fprintf(stderr, "strata: only one recipe per run (got '%s' and '%s')\n", o.recipe, a); free(params); free(allow); return 2; }
    }
    o.params = params;
    o.params_is_file = params_is_file;
    o.allow_read = allow;
    int rc = strata_host_run(&o);
    free(params); free(allow);
    return rc;
}
