/* The strata host: one Lua state running one recipe (used by cli/main.c). */
#ifndef STRATA_HOST_H
#define STRATA_HOST_H

typedef struct strata_host_opts {
    const char *recipe;       /* path of the recipe file */
    const char *out_dir;      /* NULL: out/<recipe name> */
    int threads;              /* < 1: all cores */
    int preview;              /* write preview.png */
    int nparams;
    const char **params;      /* "key.path=value" (-p), or a --params FILE where params_is_file[i] */
    const char *params_is_file; /* NULL (every entry is -p) or 1 for each params[i] that is a --params
                                   file: the sources apply in this order, a later one wins */
    const char *params_file;  /* NULL or one more --params file, read before params */
    int quiet;
    unsigned long long memory_cap_bytes; /* 0: 3/4 of the machine's memory */
    int sandbox;              /* --sandbox: allow-listed Lua, reads and writes checked */
    int nallow_read;
    const char **allow_read;  /* --allow-read PATH: more places a sandboxed recipe may read */
    double timeout_seconds;   /* --timeout: > 0 stops the run after this long */
    int params_only;          /* `strata params`: list S.params's parameters, run no stage, write nothing */
    int no_cache;             /* --no-cache: every stage runs, nothing is stored */
    const char *cache_dir;    /* --cache DIR; NULL: .strata-cache beside the output folder */
    double cache_size_gib;    /* --cache-size: > 0 caps the cache (least recently used entries go); 0: 4 GiB */
    /* `strata watch`: called at the end of the run (also a failed one) with
     * every file the run read: Lua parts, inputs, files a stage loaded */
    void (*on_file)(void *user, const char *path);
    void *on_file_user;
} strata_host_opts;

/* Runs the recipe; returns the process exit status (0 on success). Errors are
 * printed to stderr as "strata: FILE:LINE: cause" followed by a traceback. */
int strata_host_run(const strata_host_opts *o);

/* `strata help [NAME]`, `strata stubs DIR`, `strata doc --check|--write FILE`:
 * a Lua state with the embedded library, no recipe; runs strata.tools[tool]
 * with the arguments and returns its exit status. */
int strata_host_tool(const char *tool, int argc, const char *const *argv);

/* `strata cache clear`: removes every entry of the stage cache at root (a
 * folder holding strata's CACHEDIR.TAG); returns the entries removed, or -1
 * when root is not a stage cache. runtime/lua/l_cache.c. */
int strata_cache_clear(const char *root, unsigned long long *bytes);
/* mkdir -p (runtime/lua/l_cache.c): 0 when the folder exists afterwards. */
int strata_cache_make_dirs(const char *path);

#endif
