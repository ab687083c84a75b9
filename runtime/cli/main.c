/* The strata command. */
#define _POSIX_C_SOURCE 200809L /* setenv, execv, nanosleep */
#define _DEFAULT_SOURCE          /* strdup, st_mtim */
#include "lua/host.h"
#include "core/core.h"
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/stat.h>
#include <time.h>
#include <unistd.h>

static void usage(FILE *f) {
    fprintf(f,
            "usage: strata [run] [RECIPE] [options]\n"
            "  Runs a Lua recipe (default recipes/canyon.lua); outputs go to out/<recipe name>/.\n"
            "       strata help [OPERATION]   the operations by kind, or one in full (strata help mesh:displace)\n"
            "       strata params RECIPE [-p key=value ...] [--params FILE ...]\n"
            "                                 the recipe's parameters: name, type, default, value, where\n"
            "                                 the value came from, comment\n"
            "       strata watch RECIPE [options]\n"
            "                                 run, then run again on every change to the recipe, its parts,\n"
            "                                 its params files or the files it read (with the stage cache)\n"
            "       strata cache clear [--cache DIR | --out DIR]\n"
            "                                 remove every stage cache entry (default out/.strata-cache)\n"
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
            "  --no-cache           run every stage; read and store nothing in the stage cache\n"
            "  --cache DIR          the stage cache's folder (default .strata-cache beside the output\n"
            "                       folder: out/.strata-cache for out/<recipe name>)\n"
            "  --cache-size GIB     the cache's size cap; least recently used entries go (default 4)\n"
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

/* ---- strata cache clear ---- */
static int cache_tool(int argc, char **argv) {
    const char *dir = NULL, *out = NULL;
    if (argc < 1 || strcmp(argv[0], "clear") != 0) {
        fprintf(stderr, "usage: strata cache clear [--cache DIR | --out DIR]\n"
                        "  removes every stage cache entry (default: out/.strata-cache, the cache of runs\n"
                        "  whose outputs are under out/)\n");
        return 2;
    }
    for (int i = 1; i < argc; i++) {
        if (!strcmp(argv[i], "--cache") && i + 1 < argc) dir = argv[++i];
        else if (!strcmp(argv[i], "--out") && i + 1 < argc) out = argv[++i];
        else {
            fprintf(stderr, "strata cache clear: unknown argument '%s'\n", argv[i]);
            return 2;
        }
    }
    char root[4096];
    if (dir) snprintf(root, sizeof root, "%s", dir);
    else if (out) {
        /* beside the output folder, where a run with --out OUT keeps it */
        char buf[4096];
        snprintf(buf, sizeof buf, "%s", out);
        size_t n = strlen(buf);
        while (n > 1 && buf[n - 1] == '/') buf[--n] = 0;
        char *slash = strrchr(buf, '/');
        if (slash) snprintf(root, sizeof root, "%.*s/.strata-cache", (int)(slash - buf), buf);
        else snprintf(root, sizeof root, ".strata-cache");
    } else snprintf(root, sizeof root, "out/.strata-cache");
    unsigned long long bytes = 0;
    int n = strata_cache_clear(root, &bytes);
    if (n < 0) {
        struct stat st;
        if (stat(root, &st) != 0) {
            printf("strata cache clear: %s: no cache there (nothing to do)\n", root);
            return 0;
        }
        fprintf(stderr, "strata cache clear: %s is not a strata stage cache (no CACHEDIR.TAG); left as it is\n", root);
        return 1;
    }
    printf("strata cache clear: %s: removed %d entries (%.1f MB)\n", root, n, (double)bytes / 1e6);
    return 0;
}

/* ---- strata watch ---- */
typedef struct watched {
    char **path;
    struct stat *st;
    int *exists;
    size_t n, cap;
} watched;

static void watch_add(void *user, const char *path) {
    watched *w = user;
    if (!path || !*path) return;
    for (size_t i = 0; i < w->n; i++)
        if (!strcmp(w->path[i], path)) return;
    if (w->n == w->cap) {
        size_t cap = w->cap ? 2 * w->cap : 32;
        char **p = realloc(w->path, cap * sizeof *p);
        if (!p) return;
        w->path = p;
        w->cap = cap;
    }
    w->path[w->n++] = strdup(path);
}

static int same_stat(const struct stat *a, const struct stat *b) {
    return a->st_ino == b->st_ino && a->st_size == b->st_size && a->st_mtim.tv_sec == b->st_mtim.tv_sec &&
           a->st_mtim.tv_nsec == b->st_mtim.tv_nsec;
}

/* Runs the recipe, then again whenever the recipe, a part it required, its
 * params file or a file it read changes; each run goes through the stage
 * cache, so only what depends on the change is recomputed. A failed run
 * keeps the last good outputs (its staging folder is never committed) and
 * its error names the file and line. Polls every 0.25 s: inotify would miss
 * editors that save by renaming a new file over the old one unless the
 * folders were watched too, and a poll of a few dozen files costs nothing.
 * Ends with Ctrl-C. */
static int watch(strata_host_opts *o) {
    for (;;) {
        watched w = {0};
        watch_add(&w, o->recipe);
        watch_add(&w, o->params_file);
        for (int i = 0; o->params_is_file && i < o->nparams; i++)
            if (o->params_is_file[i]) watch_add(&w, o->params[i]);
        o->on_file = watch_add;
        o->on_file_user = &w;
        int rc = strata_host_run(o);
        if (rc == 130 || rc == 143) return rc; /* stopped by Ctrl-C or a kill during the run */
        w.st = calloc(w.n ? w.n : 1, sizeof *w.st);
        w.exists = calloc(w.n ? w.n : 1, sizeof *w.exists);
        if (!w.st || !w.exists) return 1;
        for (size_t i = 0; i < w.n; i++) w.exists[i] = stat(w.path[i], &w.st[i]) == 0;
        fprintf(stderr, "strata watch: %s; watching %zu files (Ctrl-C to stop)\n",
                rc ? "the run failed, the last good outputs are kept" : "outputs written", w.n);
        const char *changed = NULL;
        while (!changed) {
            struct timespec nap = {0, 250 * 1000 * 1000};
            nanosleep(&nap, NULL);
            for (size_t i = 0; i < w.n && !changed; i++) {
                struct stat st;
                int e = stat(w.path[i], &st) == 0;
                if (e != w.exists[i] || (e && !same_stat(&st, &w.st[i]))) changed = w.path[i];
            }
        }
        /* an editor may write in several steps: let it finish */
        struct timespec settle = {0, 150 * 1000 * 1000};
        nanosleep(&settle, NULL);
        fprintf(stderr, "strata watch: %s changed; running again\n", changed);
        for (size_t i = 0; i < w.n; i++) free(w.path[i]);
        free(w.path);
        free(w.st);
        free(w.exists);
    }
}

/* The commands that do geometry (run, watch, a bare recipe) are worth the
 * restart's 0.1 s; help, doc, stubs, params, cache and --version are not. */
static int heavy_command(int argc, char **argv) {
    static const char *const light[] = {"help", "stubs", "doc", "params", "cache", "--version", "--help", "-h", NULL};
    for (int i = 0; argc >= 2 && light[i]; i++)
        if (!strcmp(argv[1], light[i])) return 0;
    return 1;
}

int main(int argc, char **argv) {
    if (heavy_command(argc, argv)) restart_with_huge_pages(argv);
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
    if (argc >= 2 && !strcmp(argv[1], "cache")) {
        free(params); free(allow);
        return cache_tool(argc - 2, argv + 2);
    }
    int watching = 0;
    if (i < argc && strcmp(argv[i], "run") == 0) i++;
    else if (i < argc && strcmp(argv[i], "watch") == 0) { watching = 1; i++; }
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
        else if (!strcmp(a, "--no-cache")) o.no_cache = 1;
        else if (!strcmp(a, "--cache") && more) o.cache_dir = argv[++i];
        else if (!strcmp(a, "--cache-size") && more) {
            char *end;
            double gib = strtod(argv[++i], &end);
            if (*end || end == argv[i] || !(gib > 0) || gib > 1e6) {
                fprintf(stderr, "strata: --cache-size %s: expected a positive number of GiB\n", argv[i]);
                free(params); free(allow);
                return 2;
            }
            o.cache_size_gib = gib;
        }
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
    int rc = watching ? watch(&o) : strata_host_run(&o);
    free(params); free(allow);
    return rc;
}
