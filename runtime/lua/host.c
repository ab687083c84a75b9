/* Runs a recipe: a Lua 5.4 state with the embedded standard library, the run's
 * settings in the registry, outputs written to a staging folder and moved into
 * place only when the whole recipe succeeded (a failed run never leaves a mix
 * of old and new outputs). */
#define _POSIX_C_SOURCE 200809L
#include "lua/host.h"
#include "lua/lstrata.h"
#include "bridge/vdb.h"
#include "io/io.h"
#include <lualib.h>
#include <dirent.h>
#include <errno.h>
#include <signal.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/stat.h>
#include <unistd.h>

extern const struct strata_embedded_module { const char *name, *chunkname, *source; size_t len; } strata_embedded_modules[];
void strata_lua_set_ctx(lua_State *L, strata_context *ctx);

static volatile sig_atomic_t interrupted;
static lua_State *running_state;

/* Stays armed: a recipe's pcall may catch the error, and the next instruction
 * raises it again, so a signal always ends the run. */
static void stop_hook(lua_State *L, lua_Debug *ar) {
    (void)ar;
    strata_lua_error(L, "interrupted by a signal; no outputs were written");
}

/* SIGINT, SIGTERM and SIGHUP all stop the run cleanly (the staging folder is
 * removed); a second signal ends the process at once. */
static void on_stop_signal(int sig) {
    signal(sig, SIG_DFL);
    interrupted = 1;
    strata_request_stop(STRATA_STOP_SIGNAL); /* long C loops poll this */
    /* as lua.c does: a hook stops the Lua code at its next instruction */
    if (running_state) lua_sethook(running_state, stop_hook, LUA_MASKCALL | LUA_MASKRET | LUA_MASKCOUNT, 1);
}

static int on_progress(void *user, const char *what, double fraction) {
    (void)user; (void)what; (void)fraction;
    return interrupted;
}

static int load_embedded(lua_State *L) {
    const struct strata_embedded_module *m = lua_touserdata(L, lua_upvalueindex(1));
    if (luaL_loadbufferx(L, m->source, m->len, m->chunkname, "t") != LUA_OK) return lua_error(L);
    lua_pushstring(L, m->name);
    lua_call(L, 1, 1);
    return 1;
}

static void preload(lua_State *L) {
    luaL_getsubtable(L, LUA_REGISTRYINDEX, LUA_PRELOAD_TABLE);
    lua_pushcfunction(L, luaopen_strata_core);
    lua_setfield(L, -2, "strata.core");
    for (const struct strata_embedded_module *m = strata_embedded_modules; m->name; m++) {
        lua_pushlightuserdata(L, (void *)m);
        lua_pushcclosure(L, load_embedded, 1);
        lua_setfield(L, -2, m->name);
    }
    lua_pop(L, 1);
}

/* Message handler: the cause, then a traceback (Lua's lua.c msghandler). */
static int msghandler(lua_State *L) {
    const char *msg = lua_tostring(L, 1);
    if (!msg) msg = lua_pushfstring(L, "(error object is a %s value)", luaL_typename(L, 1));
    luaL_traceback(L, L, msg, 1);
    return 1;
}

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

/* Moves every entry of src into dst (merging folders), then removes src. */
static int move_tree(const char *src, const char *dst) {
    DIR *d = opendir(src);
    if (!d) return -1;
    int rc = 0;
    struct dirent *e;
    while ((e = readdir(d))) {
        if (!strcmp(e->d_name, ".") || !strcmp(e->d_name, "..")) continue;
        char s[4096], t[4096];
        snprintf(s, sizeof s, "%s/%s", src, e->d_name);
        snprintf(t, sizeof t, "%s/%s", dst, e->d_name);
        struct stat st, tt;
        if (stat(s, &st)) { rc = -1; continue; }
        if (S_ISDIR(st.st_mode) && stat(t, &tt) == 0 && S_ISDIR(tt.st_mode)) {
            if (move_tree(s, t)) rc = -1;
        } else if (rename(s, t)) {
            fprintf(stderr, "strata: cannot move %s to %s: %s\n", s, t, strerror(errno));
            rc = -1;
        }
    }
    closedir(d);
    rmdir(src);
    return rc;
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

/* Removes staging folders and temporary files left in out by runs that were
 * killed outright (SIGKILL, power loss): their process id no longer exists. */
static void remove_stale(const char *out) {
    DIR *d = opendir(out);
    if (!d) return;
    struct dirent *e;
    while ((e = readdir(d))) {
        long pid = 0;
        const char *p = NULL;
        if (!strncmp(e->d_name, ".staging-", 9)) p = e->d_name + 9;
        else if (e->d_name[0] == '.' && (p = strstr(e->d_name, ".tmp."))) p += 5;
        if (!p) continue;
        char *end;
        pid = strtol(p, &end, 10);
        if (pid <= 0 || end == p || pid == (long)getpid()) continue;
        if (kill((pid_t)pid, 0) == 0 || errno != ESRCH) continue; /* alive, or not ours to judge */
        char path[4096];
        if (snprintf(path, sizeof path, "%s/%s", out, e->d_name) >= (int)sizeof path) continue;
        struct stat st;
        if (lstat(path, &st) == 0 && S_ISDIR(st.st_mode)) remove_tree(path);
        else remove(path);
    }
    closedir(d);
}

/* Prints a message with the staging folder replaced by the output folder, so
 * errors name the place the user will look. */
static void print_message(const char *prefix, const char *msg, const char *staging, const char *out) {
    size_t sl = strlen(staging);
    fputs(prefix, stderr);
    for (const char *p = msg; *p;) {
        const char *hit = sl ? strstr(p, staging) : NULL;
        if (!hit) { fputs(p, stderr); break; }
        fwrite(p, 1, (size_t)(hit - p), stderr);
        fputs(out, stderr);
        p = hit + sl;
    }
    fputc('\n', stderr);
}

typedef struct warn_paths { const char *staging, *out; } warn_paths;

static void on_warn_paths(void *user, const char *msg) {
    warn_paths *w = user;
    print_message("strata: warning: ", msg, w->staging, w->out);
}

static void on_note_paths(void *user, const char *msg) {
    warn_paths *w = user;
    print_message("strata: note: ", msg, w->staging, w->out);
}

/* ---- the output manifest: out/.strata-outputs lists the files the last
 * successful run wrote, so the next run can remove the ones it no longer
 * writes (a renamed output must not leave the old file behind to be picked up
 * by a build pipeline). Only files strata itself wrote are ever removed. ---- */
typedef struct name_list { char **v; size_t n, cap; } name_list;

static void list_add(name_list *l, const char *s) {
    if (l->n == l->cap) {
        l->cap = l->cap ? 2 * l->cap : 32;
        l->v = realloc(l->v, l->cap * sizeof *l->v);
    }
    l->v[l->n++] = strdup(s);
}

static void list_free(name_list *l) {
    for (size_t i = 0; i < l->n; i++) free(l->v[i]);
    free(l->v);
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

#define MANIFEST ".strata-outputs"

/* Removes files of the previous run's manifest that this run did not write,
 * then records this run's files. */
static void update_manifest(strata_context *ctx, const char *out, name_list *now) {
    if (now->n) qsort(now->v, now->n, sizeof *now->v, name_cmp); /* v is NULL when nothing was written */
    char path[4200];
    snprintf(path, sizeof path, "%s/" MANIFEST, out);
    FILE *f = fopen(path, "r");
    if (f) {
        char line[4096];
        while (fgets(line, sizeof line, f)) {
            line[strcspn(line, "\n")] = 0;
            if (!*line || strstr(line, "..") || line[0] == '/' || list_has(now, line)) continue;
            char old[8200];
            snprintf(old, sizeof old, "%s/%s", out, line);
            struct stat st;
            if (lstat(old, &st) == 0 && S_ISREG(st.st_mode)) remove(old);
            for (char *slash = strrchr(old, '/'); slash && slash > old + strlen(out); slash = strrchr(old, '/')) {
                *slash = 0;
                if (rmdir(old) != 0) break; /* stops at the first folder that is not empty */
            }
        }
        fclose(f);
    }
    size_t len = 0;
    for (size_t i = 0; i < now->n; i++) len += strlen(now->v[i]) + 1;
    char *text = malloc(len + 1), *p = text;
    for (size_t i = 0; i < now->n; i++) p += sprintf(p, "%s\n", now->v[i]);
    if (strata_write_file_atomic(ctx, path, text, (size_t)(p - text)) != STRATA_OK)
        fprintf(stderr, "strata: warning: %s\n", strata_last_error(ctx));
    free(text);
}

static char *recipe_name(const char *recipe) {
    const char *b = strrchr(recipe, '/');
    b = b ? b + 1 : recipe;
    size_t n = strlen(b);
    if (n > 4 && strcmp(b + n - 4, ".lua") == 0) n -= 4;
    char *r = malloc(n + 1);
    memcpy(r, b, n);
    r[n] = 0;
    return r;
}

/* Reads key.path=value lines (# comments, blank lines) into the overrides table
 * at the top of the stack, with the file and line kept for messages. */
static int read_params_file(lua_State *L, const char *path) {
    FILE *f = fopen(path, "r");
    if (!f) { fprintf(stderr, "strata: %s: cannot open params file: %s\n", path, strerror(errno)); return -1; }
    char line[4096];
    int n = 0;
    while (fgets(line, sizeof line, f)) {
        n++;
        char *p = line;
        while (*p == ' ' || *p == '\t') p++;
        size_t len = strlen(p);
        while (len && (p[len - 1] == '\n' || p[len - 1] == '\r' || p[len - 1] == ' ')) p[--len] = 0;
        if (!*p || *p == '#') continue;
        char *eq = strchr(p, '=');
        if (!eq) { fprintf(stderr, "strata: %s:%d: expected key.path=value\n", path, n); fclose(f); return -1; }
        *eq = 0;
        char *k = p, *v = eq + 1;
        size_t kl = strlen(k);
        while (kl && (k[kl - 1] == ' ' || k[kl - 1] == '\t')) k[--kl] = 0;
        while (*v == ' ' || *v == '\t') v++;
        lua_createtable(L, 0, 2);
        lua_pushstring(L, v);
        lua_setfield(L, -2, "value");
        lua_pushfstring(L, "%s:%d", path, n);
        lua_setfield(L, -2, "origin");
        lua_setfield(L, -2, k);
    }
    fclose(f);
    return 0;
}

int strata_host_run(const strata_host_opts *o) {
    strata_context *ctx = strata_context_new();
    if (!ctx) { fprintf(stderr, "strata: out of memory\n"); return 1; }
    strata_context_set_threads(ctx, o->threads);
    if (o->memory_cap_bytes > 0) strata_context_set_memory_cap(ctx, o->memory_cap_bytes);
    strata_context_set_progress(ctx, on_progress, NULL);
    strata_vdb_set_threads(strata_context_threads(ctx));

    char *name = recipe_name(o->recipe);
    char out[4096], staging[4200];
    if (o->out_dir) snprintf(out, sizeof out, "%s", o->out_dir);
    else snprintf(out, sizeof out, "out/%s", name);
    snprintf(staging, sizeof staging, "%s/.staging-%ld", out, (long)getpid());
    warn_paths wp = {staging, out};
    strata_context_set_warn(ctx, on_warn_paths, &wp);
    if (!o->quiet) strata_context_set_note(ctx, on_note_paths, &wp);
    struct stat out_st;
    int out_existed = stat(out, &out_st) == 0;
    if (out_existed) remove_stale(out);

    lua_State *L = luaL_newstate();
    if (!L) { fprintf(stderr, "strata: cannot create a Lua state\n"); free(name); strata_context_release(ctx); return 1; }
    luaL_openlibs(L);
    strata_lua_set_ctx(L, ctx);
    preload(L);

    /* run settings for lua/strata: registry["strata.run"] */
    lua_createtable(L, 0, 8);
    lua_pushstring(L, o->recipe); lua_setfield(L, -2, "recipe");
    lua_pushstring(L, name); lua_setfield(L, -2, "name");
    lua_pushstring(L, out); lua_setfield(L, -2, "out");
    lua_pushstring(L, staging); lua_setfield(L, -2, "staging");
    lua_pushboolean(L, o->preview); lua_setfield(L, -2, "preview");
    lua_pushboolean(L, o->quiet); lua_setfield(L, -2, "quiet");
    lua_pushinteger(L, strata_context_threads(ctx)); lua_setfield(L, -2, "threads");
    lua_newtable(L);
    int status = 0;
    if (o->params_file && read_params_file(L, o->params_file)) status = 2;
    for (int i = 0; status == 0 && i < o->nparams; i++) {
        const char *kv = o->params[i], *eq = strchr(kv, '=');
        if (!eq || eq == kv) {
            fprintf(stderr, "strata: -p %s: expected key.path=value\n", kv);
            status = 2;
            break;
        }
        lua_pushlstring(L, kv, (size_t)(eq - kv));
        lua_createtable(L, 0, 2);
        lua_pushstring(L, eq + 1);
        lua_setfield(L, -2, "value");
        lua_pushfstring(L, "-p %s", kv);
        lua_setfield(L, -2, "origin");
        lua_settable(L, -3);
    }
    lua_setfield(L, -2, "overrides");
    lua_setfield(L, LUA_REGISTRYINDEX, "strata.run");

    if (status == 0) {
        struct stat st;
        if (stat(o->recipe, &st) != 0 || !S_ISREG(st.st_mode)) {
            fprintf(stderr, "strata: %s: recipe not found (run from the repository root, or give a path)\n", o->recipe);
            status = 2;
        } else if (mkdirs(staging) != 0) {
            fprintf(stderr, "strata: %s: cannot create the output folder: %s\n", out, strerror(errno));
            status = 1;
        }
    }
    if (status == 0) {
        signal(SIGINT, on_stop_signal);
        signal(SIGTERM, on_stop_signal);
        signal(SIGHUP, on_stop_signal);
        running_state = L;
        lua_pushcfunction(L, msghandler);
        int base = lua_gettop(L);
        /* text chunks only: a recipe is never precompiled bytecode */
        int rc = luaL_loadfilex(L, o->recipe, "t");
        if (rc == LUA_OK) {
            lua_pushstring(L, o->recipe);
            rc = lua_pcall(L, 1, 0, base);
        }
        if (rc == LUA_OK) {
            /* lua/strata checks unused -p keys and renders the preview */
            lua_getglobal(L, "require");
            lua_pushliteral(L, "strata");
            rc = lua_pcall(L, 1, 1, base);
            if (rc == LUA_OK) {
                lua_getfield(L, -1, "_finish");
                rc = lua_pcall(L, 0, 0, base);
            }
        }
        running_state = NULL;
        lua_sethook(L, NULL, 0, 0);
        if (rc == LUA_OK && interrupted) { /* a pcall swallowed the stop: still no outputs */
            lua_pushliteral(L, "interrupted by a signal; no outputs were written");
            rc = LUA_ERRRUN;
        }
        if (rc != LUA_OK) {
            const char *msg = lua_tostring(L, -1);
            print_message("strata: ", msg ? msg : "error", staging, out);
            status = 1;
        }
    }
    lua_close(L); /* finalizers run: every object is released before files move */
    if (status == 0) {
        name_list written = {0};
        collect_files(staging, "", &written);
        int moved = move_tree(staging, out);
        if (moved == 0) update_manifest(ctx, out, &written);
        list_free(&written);
        if (moved != 0) {
            fprintf(stderr, "strata: could not move every output into %s\n", out);
            status = 1;
        } else if (!o->quiet) {
            fprintf(stderr, "strata: outputs in %s\n", out);
        }
    } else {
        remove_tree(staging);
        if (!out_existed) rmdir(out); /* only if empty: a failed run leaves no new folder */
    }
    /* signals keep stopping cleanly until the outputs are in place */
    signal(SIGINT, SIG_DFL);
    signal(SIGTERM, SIG_DFL);
    signal(SIGHUP, SIG_DFL);
    free(name);
    strata_context_release(ctx);
    return status;
}
