/* The strata command. */
#include "lua/host.h"
#include "core/core.h"
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

static void usage(FILE *f) {
    fprintf(f,
            "usage: strata [run] [RECIPE] [options]\n"
            "  Runs a Lua recipe (default recipes/canyon.lua); outputs go to out/<recipe name>/.\n"
            "options:\n"
            "  --out DIR            output folder (default out/<recipe name>)\n"
            "  -p key.path=value    override a parameter declared with S.params (repeatable)\n"
            "  --params FILE        read key.path=value lines from FILE (then -p wins)\n"
            "  --threads N          threads for every stage (default: all cores)\n"
            "  --preview            also write preview.png beside the outputs\n"
            "  --memory-cap GIB     refuse any step estimated to need more (default 3/4 of RAM)\n"
            "  --quiet              print only warnings and errors\n"
            "  --version            print the version\n");
}

int main(int argc, char **argv) {
    strata_host_opts o = {0};
    o.recipe = "recipes/canyon.lua";
    const char **params = calloc((size_t)argc + 1, sizeof *params);
    int i = 1;
    if (i < argc && strcmp(argv[i], "run") == 0) i++;
    int have_recipe = 0;
    for (; i < argc; i++) {
        const char *a = argv[i];
        int more = i + 1 < argc;
        if (!strcmp(a, "--help") || !strcmp(a, "-h")) { usage(stdout); free(params); return 0; }
        else if (!strcmp(a, "--version")) { printf("strata %s\n", STRATA_VERSION); free(params); return 0; }
        else if (!strcmp(a, "--out") && more) o.out_dir = argv[++i];
        else if (!strcmp(a, "-p") && more) params[o.nparams++] = argv[++i];
        else if (!strncmp(a, "-p", 2) && a[2]) params[o.nparams++] = a + 2;
        else if (!strcmp(a, "--params") && more) o.params_file = argv[++i];
        else if (!strcmp(a, "--threads") && more) {
            char *end;
            long n = strtol(argv[++i], &end, 10);
            if (*end || n < 1 || n > 1024) {
                fprintf(stderr, "strata: --threads %s: expected a whole number from 1 to 1024\n", argv[i]);
                free(params);
                return 2;
            }
            o.threads = (int)n;
        } else if (!strcmp(a, "--memory-cap") && more) {
            char *end;
            double gib = strtod(argv[++i], &end);
            if (*end || !(gib > 0) || gib > 1e6) {
                fprintf(stderr, "strata: --memory-cap %s: expected a positive number of GiB\n", argv[i]);
                free(params);
                return 2;
            }
            o.memory_cap_bytes = (unsigned long long)(gib * 1073741824.0);
        } else if (!strcmp(a, "--preview")) o.preview = 1;
        else if (!strcmp(a, "--quiet")) o.quiet = 1;
        else if (a[0] == '-' ) {
            fprintf(stderr, "strata: unknown option '%s'%s\n", a, more ? "" : " (or missing value)");
            usage(stderr);
            free(params);
            return 2;
        } else if (!have_recipe) { o.recipe = a; have_recipe = 1; }
        else { fprintf(stderr, "strata: only one recipe per run (got '%s' and '%s')\n", o.recipe, a); free(params); return 2; }
    }
    o.params = params;
    int rc = strata_host_run(&o);
    free(params);
    return rc;
}
