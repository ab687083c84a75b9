/* The stage cache's primitives (issue 15); its logic (keys, dependencies,
 * replay) is lua/strata/cache.lua.
 *
 *   _geo_pack(g) / _geo_unpack(s)   geometry <-> an exact binary string: kind,
 *                                   counts, topology and every attribute in
 *                                   its order, bit for bit
 *   _hash(s)                        32 hex digits: XXH64 of s under two seeds
 *   _file_hash(path)                the same over a file's bytes (nil, why)
 *   _cache_write(path, s)           whole file, atomically: a unique temporary
 *                                   beside it, then rename (two runs sharing a
 *                                   folder never see each other's half files)
 *   _cache_read(path)               the file's bytes, or nil
 *   _cache_list(dir)                the names in a folder, sorted
 *   _cache_touch(path)              mtime = now (least recently used order)
 *   _cache_evict(root, bytes)       removes the least recently used entries
 *                                   until the cache holds at most `bytes`
 *   _cache_clear(root)              removes every entry
 *
 * Every path must lie under the cache root the host set for this run
 * (registry "strata.cache_root"): a sandboxed recipe that reaches these
 * functions still cannot read or write anywhere else. The root holds a
 * CACHEDIR.TAG (the Cache Directory Tagging Specification, Bryan Ford), so
 * backup tools skip it and `strata cache clear` refuses a folder without one. */
#define _DEFAULT_SOURCE /* realpath, fsync */
#include "lua/lstrata.h"
#include "lua/host.h"
#include "geo/geo.h"
#include "bridge/vdb.h"
#include <dirent.h>
#include <errno.h>
#include <limits.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/stat.h>
#include <time.h>
#include <unistd.h>
#include <utime.h>

#define GEO_MAGIC "SGEO"
#define GEO_VERSION 1u
#define TAG_NAME "CACHEDIR.TAG"
#define TAG_TEXT "Signature: 8a477f597d28d172789f06886806bc55\n# strata's stage cache: safe to delete (strata cache clear)\n"

/* ---- paths: only under the run's cache root ---- */

/* The cache root as given to the host (absolute), or NULL (no cache). */
static const char *cache_root(lua_State *L) {
    lua_getfield(L, LUA_REGISTRYINDEX, "strata.cache_root");
    const char *r = lua_tostring(L, -1);
    lua_pop(L, 1); /* the string stays referenced by the registry */
    return r;
}

/* Refuses a path outside the cache root, or with "..". */
static const char *checked_path(lua_State *L, int idx, const char *what) {
    const char *path = luaL_checkstring(L, idx);
    const char *root = cache_root(L);
    if (!root) strata_lua_error(L, "%s: no stage cache in this run", what);
    size_t n = strlen(root);
    if (strncmp(path, root, n) != 0 || (path[n] != '/' && path[n] != 0) || strstr(path, "/.."))
        strata_lua_error(L, "%s: '%s' is outside the stage cache", what, path);
    return path;
}

/* mkdir -p: 0 when the folder exists afterwards (host.h) */
int strata_cache_make_dirs(const char *path) {
    char buf[PATH_MAX];
    if (snprintf(buf, sizeof buf, "%s", path) >= (int)sizeof buf) return -1;
    for (char *p = buf + 1; *p; p++) {
        if (*p != '/') continue;
        *p = 0;
        if (mkdir(buf, 0777) != 0 && errno != EEXIST) return -1;
        *p = '/';
    }
    return mkdir(buf, 0777) != 0 && errno != EEXIST ? -1 : 0;
}

/* The root's folder and its tag, made on first use; -1 when the folder
 * cannot be made (the stage is then not stored, and the run goes on). */
static int ensure_root(const char *root) {
    char tag[PATH_MAX];
    if (strata_cache_make_dirs(root) != 0) return -1;
    snprintf(tag, sizeof tag, "%s/%s", root, TAG_NAME);
    if (access(tag, F_OK) == 0) return 0;
    FILE *f = fopen(tag, "w");
    if (f) {
        fputs(TAG_TEXT, f);
        fclose(f);
    }
    return 0;
}

/* base + tag + "-PID-COUNTER-NANOSECONDS" + suffix: unique per process and
 * call, and across processes that share a cache folder (containers can
 * reuse PIDs; the clock tells them apart) */
static void unique_name(char *out, size_t n, const char *base, const char *tag, const char *suffix) {
    static unsigned long counter;
    struct timespec ts;
    clock_gettime(CLOCK_REALTIME, &ts);
    snprintf(out, n, "%s%s%s-%ld-%lu-%ld%s", base, base[0] && tag[0] != '.' ? "/" : "", tag, (long)getpid(), ++counter,
             (long)ts.tv_nsec, suffix);
}

/* ---- geometry <-> bytes ---- */

static void put_u32(luaL_Buffer *b, uint32_t v) { luaL_addlstring(b, (const char *)&v, 4); }
static void put_u64(luaL_Buffer *b, uint64_t v) { luaL_addlstring(b, (const char *)&v, 8); }

static int l_geo_pack(lua_State *L) {
    const strata_geo *g = strata_lua_check_geo(L, 1);
    /* sized first: one allocation, no regrowth copies of a large mesh */
    size_t total = 4 + 3 * 4 + 4 * 8;
    if (g->nfaces > 0) total += (g->nfaces + 1) * 4;
    total += g->ncorners * 4;
    for (size_t i = 0; i < g->nattrs; i++)
        total += STRATA_ATTR_NAME_MAX + 3 * 4 + 8 +
                 strata_geo_count(g, g->attrs[i].cls) * (size_t)g->attrs[i].components * 4;
    luaL_Buffer b;
    luaL_buffinitsize(L, &b, total);
    luaL_addlstring(&b, GEO_MAGIC, 4);
    put_u32(&b, GEO_VERSION);
    put_u32(&b, (uint32_t)g->kind);
    put_u32(&b, (uint32_t)g->closed);
    put_u64(&b, g->npoints);
    put_u64(&b, g->nfaces);
    put_u64(&b, g->ncorners);
    put_u64(&b, g->nattrs);
    if (g->nfaces > 0) luaL_addlstring(&b, g->face_start->data, (g->nfaces + 1) * 4);
    if (g->ncorners > 0) luaL_addlstring(&b, g->corner_point->data, g->ncorners * 4);
    for (size_t i = 0; i < g->nattrs; i++) {
        const strata_attr *a = &g->attrs[i];
        const size_t bytes = strata_geo_count(g, a->cls) * (size_t)a->components * 4;
        char name[STRATA_ATTR_NAME_MAX] = {0};
        memcpy(name, a->name, strnlen(a->name, STRATA_ATTR_NAME_MAX - 1));
        luaL_addlstring(&b, name, STRATA_ATTR_NAME_MAX);
        put_u32(&b, (uint32_t)a->cls);
        put_u32(&b, (uint32_t)a->type);
        put_u32(&b, (uint32_t)a->components);
        put_u64(&b, bytes);
        if (bytes) luaL_addlstring(&b, a->data->data, bytes);
    }
    luaL_pushresult(&b);
    return 1;
}

typedef struct reader {
    const unsigned char *p, *end;
} reader;

static int take(reader *r, void *out, size_t n) {
    if ((size_t)(r->end - r->p) < n) return 0;
    memcpy(out, r->p, n);
    r->p += n;
    return 1;
}

/* The bytes s[pos .. pos + len - 1] (1-based) of the string at idx, pos and
 * len at idx + 1 and idx + 2 (default: all of it): a piece of an entry read in
 * place, with no substring copy. */
static const char *piece(lua_State *L, int idx, size_t *len, const char *what) {
    size_t slen;
    const char *s = luaL_checklstring(L, idx, &slen);
    lua_Integer pos = luaL_optinteger(L, idx + 1, 1), n = luaL_optinteger(L, idx + 2, (lua_Integer)slen - pos + 1);
    if (pos < 1 || n < 0 || (size_t)(pos - 1 + n) > slen)
        strata_lua_error(L, "stage cache: %s lies outside its entry", what);
    *len = (size_t)n;
    return s + pos - 1;
}

/* _geo_unpack(s [, pos, len]): the geometry record at s[pos .. pos + len - 1] */
static int l_geo_unpack(lua_State *L) {
    size_t len;
    const char *s = piece(L, 1, &len, "a geometry record");
    reader r = {(const unsigned char *)s, (const unsigned char *)s + len};
    char magic[4];
    uint32_t version, kind, closed;
    uint64_t np, nf, nc, na;
    if (!take(&r, magic, 4) || memcmp(magic, GEO_MAGIC, 4) || !take(&r, &version, 4) || version != GEO_VERSION ||
        !take(&r, &kind, 4) || !take(&r, &closed, 4) || !take(&r, &np, 8) || !take(&r, &nf, 8) || !take(&r, &nc, 8) ||
        !take(&r, &na, 8) || kind > STRATA_CURVE || np > UINT32_MAX || nf > UINT32_MAX || nc > UINT32_MAX || na > 4096)
        return strata_lua_error(L, "stage cache: a geometry record is damaged (header)");
    strata_context *ctx = strata_lua_ctx(L);
    strata_geo **slot = strata_lua_new_geo(L);
    strata_geo *g = strata_geo_new((strata_geo_kind)kind, (size_t)np);
    if (!g) return strata_lua_error(L, "stage cache: out of memory for %llu points", (unsigned long long)np);
    *slot = g;
    g->closed = (int)closed;
    if (nf > 0) {
        if ((size_t)(r.end - r.p) < (nf + 1) * 4 + nc * 4)
            return strata_lua_error(L, "stage cache: a geometry record is damaged (faces)");
        const uint32_t *fs = (const uint32_t *)(const void *)r.p;
        const uint32_t *cp = (const uint32_t *)(const void *)(r.p + (nf + 1) * 4);
        /* set_faces checks the starts and the corners' points */
        if (strata_geo_set_faces(ctx, g, (size_t)nf, fs, cp, (size_t)nc)) return strata_lua_raise(L);
        r.p += (nf + 1) * 4 + nc * 4;
    } else if (nc > 0) {
        return strata_lua_error(L, "stage cache: a geometry record is damaged (corners without faces)");
    }
    for (uint64_t i = 0; i < na; i++) {
        char name[STRATA_ATTR_NAME_MAX];
        uint32_t cls, type, comps;
        uint64_t bytes;
        if (!take(&r, name, sizeof name) || !take(&r, &cls, 4) || !take(&r, &type, 4) || !take(&r, &comps, 4) ||
            !take(&r, &bytes, 8) || cls > STRATA_DETAIL || type > STRATA_INT || comps < 1 || comps > 4 ||
            memchr(name, 0, sizeof name) == NULL ||
            bytes != strata_geo_count(g, (strata_attr_class)cls) * (uint64_t)comps * 4 ||
            (uint64_t)(r.end - r.p) < bytes)
            return strata_lua_error(L, "stage cache: a geometry record is damaged (attribute %llu)",
                                    (unsigned long long)i + 1);
        void *d;
        const int is_P = cls == STRATA_POINT && strcmp(name, "P") == 0;
        if ((is_P && (type != STRATA_FLOAT || comps != 3)) ||
            (!is_P && strata_geo_find(g, (strata_attr_class)cls, name)))
            return strata_lua_error(L, "stage cache: a geometry record is damaged (attribute '%s')", name);
        if (is_P) d = strata_geo_P_write(g);
        else d = strata_geo_add(ctx, g, (strata_attr_class)cls, name, (strata_attr_type)type, (int)comps);
        if (!d) return strata_lua_raise(L);
        if (bytes) memcpy(d, r.p, (size_t)bytes);
        r.p += bytes;
    }
    if (r.p != r.end) return strata_lua_error(L, "stage cache: a geometry record is damaged (trailing bytes)");
    strata_lua_geo_ready(L, -1); /* a Points or a Curve gets its own type, as when it was made */
    return 1;
}

/* ---- hashes ---- */

static void push_hash128(lua_State *L, const strata_hasher *a, const strata_hasher *b) {
    char hex[33];
    snprintf(hex, sizeof hex, "%016llx%016llx", (unsigned long long)strata_hash_final(a),
             (unsigned long long)strata_hash_final(b));
    lua_pushstring(L, hex);
}

/* Two seeds: 128 bits, so an accidental collision between two keys of one
 * cache is not a practical concern (a 64-bit key would reach a one-in-a-
 * billion chance at ~190 000 entries). */
static const uint64_t SEED_A = 0x5354524154413135ull, SEED_B = 0x63616368654b6579ull;

/* _hash(s), _hash(a, b, from): the hash of a .. b:sub(from), or
 * _hash({part, ...}): of the parts joined; without building that string */
static int l_hash(lua_State *L) {
    strata_hasher a, b;
    strata_hash_init(&a, SEED_A);
    strata_hash_init(&b, SEED_B);
    if (lua_istable(L, 1)) {
        for (lua_Integer i = 1, n = (lua_Integer)lua_rawlen(L, 1); i <= n; i++) {
            lua_rawgeti(L, 1, i);
            size_t len;
            const char *part = luaL_checklstring(L, -1, &len);
            strata_hash_update(&a, part, len);
            strata_hash_update(&b, part, len);
            lua_pop(L, 1);
        }
        push_hash128(L, &a, &b);
        return 1;
    }
    size_t len;
    const char *s = luaL_checklstring(L, 1, &len);
    strata_hash_update(&a, s, len);
    strata_hash_update(&b, s, len);
    if (lua_gettop(L) >= 2) {
        size_t len2;
        const char *s2 = luaL_checklstring(L, 2, &len2);
        lua_Integer from = luaL_optinteger(L, 3, 1);
        if (from < 1) from = 1;
        if ((size_t)from <= len2) {
            strata_hash_update(&a, s2 + from - 1, len2 - (size_t)(from - 1));
            strata_hash_update(&b, s2 + from - 1, len2 - (size_t)(from - 1));
        }
    }
    push_hash128(L, &a, &b);
    return 1;
}

/* _file_hash(path): any file the recipe read (its reads were checked then) */
static int l_file_hash(lua_State *L) {
    const char *path = luaL_checkstring(L, 1);
    FILE *f = fopen(path, "rb");
    if (!f) {
        lua_pushnil(L);
        lua_pushfstring(L, "%s: %s", path, strerror(errno));
        return 2;
    }
    strata_hasher a, b;
    strata_hash_init(&a, SEED_A);
    strata_hash_init(&b, SEED_B);
    char buf[1 << 16];
    size_t n;
    while ((n = fread(buf, 1, sizeof buf, f)) > 0) {
        strata_hash_update(&a, buf, n);
        strata_hash_update(&b, buf, n);
    }
    int bad = ferror(f);
    fclose(f);
    if (bad) {
        lua_pushnil(L);
        lua_pushfstring(L, "%s: read error", path);
        return 2;
    }
    push_hash128(L, &a, &b);
    return 1;
}

/* ---- files ---- */

/* _cache_write(path, s) or _cache_write(path, {part, ...}): the parts are
 * written one after another, never joined into one string first (an entry
 * holding a stage's output files would otherwise be copied several times). */
static int l_cache_write(lua_State *L) {
    const char *path = checked_path(L, 1, "stage cache");
    size_t len = 0;
    const char *s = NULL;
    lua_Integer nparts = 0;
    if (lua_istable(L, 2)) nparts = (lua_Integer)lua_rawlen(L, 2);
    else s = luaL_checklstring(L, 2, &len);
    if (ensure_root(cache_root(L)) != 0) goto fail;
    char dir[PATH_MAX], tmp[PATH_MAX];
    snprintf(dir, sizeof dir, "%s", path);
    char *slash = strrchr(dir, '/');
    if (slash) *slash = 0;
    if (strata_cache_make_dirs(dir) != 0) goto fail;
    unique_name(tmp, sizeof tmp, path, ".tmp", "");
    FILE *f = fopen(tmp, "wb");
    if (!f) goto fail;
    /* no fsync: after a crash a renamed entry may hold garbage, which its
     * checksum catches (the stage is recomputed); a cache need not be durable,
     * and fsync of a large entry cost more than the stage it saved */
    int ok = 1;
    if (s) ok = fwrite(s, 1, len, f) == len;
    for (lua_Integer i = 1; ok && i <= nparts; i++) {
        lua_rawgeti(L, 2, i);
        size_t n;
        const char *part = lua_tolstring(L, -1, &n);
        ok = part && fwrite(part, 1, n, f) == n;
        lua_pop(L, 1);
    }
    ok = fclose(f) == 0 && ok;
    if (!ok || rename(tmp, path) != 0) {
        remove(tmp);
        goto fail;
    }
    lua_pushboolean(L, 1);
    return 1;
fail:
    lua_pushnil(L);
    lua_pushfstring(L, "%s: %s", path, strerror(errno));
    return 2;
}

/* The whole file (or its first `limit` bytes) as a string; nothing when it
 * cannot be read. */
static int read_whole(lua_State *L, const char *path, lua_Integer limit) {
    FILE *f = fopen(path, "rb");
    if (!f) return 0;
    struct stat st;
    if (fstat(fileno(f), &st) != 0 || !S_ISREG(st.st_mode)) {
        fclose(f);
        return 0;
    }
    size_t want = (size_t)st.st_size;
    if (limit > 0 && (size_t)limit < want) want = (size_t)limit;
    /* read straight into one buffer of the file's size */
    luaL_Buffer b;
    char *p = luaL_buffinitsize(L, &b, want);
    size_t got = want ? fread(p, 1, want, f) : 0;
    int bad = ferror(f) || got != want;
    fclose(f);
    if (bad) return 0;
    luaL_pushresultsize(&b, got);
    return 1;
}

/* _cache_read(path [, limit]) */
static int l_cache_read(lua_State *L) {
    const char *path = checked_path(L, 1, "stage cache");
    return read_whole(L, path, luaL_optinteger(L, 2, 0));
}

/* The run's staging folder: the outputs a stage wrote are read from it (to
 * store them) and written back into it (on a hit), nowhere else. */
static const char *staged_path(lua_State *L, int idx, const char *what) {
    const char *path = luaL_checkstring(L, idx);
    lua_getfield(L, LUA_REGISTRYINDEX, "strata.run");
    lua_getfield(L, -1, "staging");
    const char *staging = lua_tostring(L, -1);
    size_t n = staging ? strlen(staging) : 0;
    int ok = staging && strncmp(path, staging, n) == 0 && path[n] == '/' && !strstr(path, "/..");
    lua_pop(L, 2); /* the run table keeps the string */
    if (!ok) strata_lua_error(L, "%s: '%s' is outside this run's outputs", what, path);
    return path;
}

static int l_staged_read(lua_State *L) {
    const char *path = staged_path(L, 1, "stage cache");
    struct stat st;
    if (stat(path, &st) != 0 || !S_ISREG(st.st_mode)) return 0;
    return read_whole(L, path, 0);
}

/* _staged_write(path, s [, pos, len]): s (or s's bytes pos .. pos + len - 1)
 * as the file; folders made; written whole, then renamed */
static int l_staged_write(lua_State *L) {
    const char *path = staged_path(L, 1, "stage cache");
    size_t len;
    const char *s = piece(L, 2, &len, "a stored output");
    char dir[PATH_MAX], tmp[PATH_MAX];
    snprintf(dir, sizeof dir, "%s", path);
    char *slash = strrchr(dir, '/');
    if (slash) *slash = 0;
    snprintf(tmp, sizeof tmp, "%s.part", path);
    FILE *f = strata_cache_make_dirs(dir) == 0 ? fopen(tmp, "wb") : NULL;
    int ok = f && fwrite(s, 1, len, f) == len;
    if (f) ok = fclose(f) == 0 && ok;
    if (!ok || rename(tmp, path) != 0) {
        remove(tmp);
        return strata_lua_error(L, "stage cache: cannot restore the output '%s': %s", path, strerror(errno));
    }
    return 0;
}

/* Volumes go through a VDB file in the cache (strata_volume_save / load:
 * the format OpenVDB keeps exact, with strata's band metadata). */
static int l_volume_pack(lua_State *L) {
    strata_volume *v = ((lvolume *)luaL_checkudata(L, 1, STRATA_VOLUME_MT))->v;
    if (!v) return strata_lua_error(L, "stage cache: a released strata.Volume cannot be stored");
    const char *root = cache_root(L);
    if (!root) return strata_lua_error(L, "stage cache: no stage cache in this run");
    if (ensure_root(root) != 0) return strata_lua_error(L, "stage cache: cannot make '%s'", root);
    char tmp[PATH_MAX];
    unique_name(tmp, sizeof tmp, root, "volume", ".vdb");
    if (strata_volume_save(strata_lua_ctx(L), v, tmp)) return strata_lua_raise(L);
    int got = read_whole(L, tmp, 0);
    remove(tmp);
    if (!got) return strata_lua_error(L, "stage cache: cannot read back a stored volume");
    return 1;
}

static int l_volume_unpack(lua_State *L) {
    size_t len;
    const char *s = luaL_checklstring(L, 1, &len);
    const char *root = cache_root(L);
    if (!root) return strata_lua_error(L, "stage cache: no stage cache in this run");
    if (ensure_root(root) != 0) return strata_lua_error(L, "stage cache: cannot make '%s'", root);
    char tmp[PATH_MAX];
    unique_name(tmp, sizeof tmp, root, "volume-in", ".vdb");
    FILE *f = fopen(tmp, "wb");
    int ok = f && fwrite(s, 1, len, f) == len;
    if (f) ok = fclose(f) == 0 && ok;
    if (!ok) {
        remove(tmp);
        return strata_lua_error(L, "stage cache: cannot write a volume to '%s'", tmp);
    }
    strata_volume **out = strata_lua_new_volume(L);
    strata_status st = strata_volume_load(strata_lua_ctx(L), tmp, out);
    remove(tmp);
    if (st) return strata_lua_raise(L);
    return 1;
}

static int cmp_str(const void *a, const void *b) { return strcmp(*(char *const *)a, *(char *const *)b); }

/* Names in dir (no "." entries, no temporaries), sorted; calls fn for each. */
static int list_names(const char *dir, char ***out, size_t *n) {
    *out = NULL;
    *n = 0;
    DIR *d = opendir(dir);
    if (!d) return -1;
    size_t cap = 0;
    struct dirent *e;
    while ((e = readdir(d))) {
        if (e->d_name[0] == '.' || strstr(e->d_name, ".tmp-")) continue;
        if (*n == cap) {
            cap = cap ? 2 * cap : 16;
            char **grown = realloc(*out, cap * sizeof **out);
            if (!grown) break;
            *out = grown;
        }
        (*out)[(*n)++] = strdup(e->d_name);
    }
    closedir(d);
    if (*n) qsort(*out, *n, sizeof **out, cmp_str);
    return 0;
}

static void free_names(char **names, size_t n) {
    for (size_t i = 0; i < n; i++) free(names[i]);
    free(names);
}

static int l_cache_list(lua_State *L) {
    const char *dir = checked_path(L, 1, "stage cache");
    char **names;
    size_t n;
    lua_newtable(L);
    if (list_names(dir, &names, &n) != 0) return 1;
    for (size_t i = 0; i < n; i++) {
        lua_pushstring(L, names[i]);
        lua_rawseti(L, -2, (lua_Integer)i + 1);
    }
    free_names(names, n);
    return 1;
}

static int l_cache_touch(lua_State *L) {
    const char *path = checked_path(L, 1, "stage cache");
    utime(path, NULL);
    return 0;
}

static int l_cache_remove(lua_State *L) {
    const char *path = checked_path(L, 1, "stage cache");
    remove(path);
    return 0;
}

/* Entries are files two levels down: root/<stage key>/<entry>. */
typedef struct entry {
    char *path;
    off_t size;
    time_t mtime;
    long mtime_ns;
} entry;

static int older_first(const void *a, const void *b) {
    const entry *x = a, *y = b;
    if (x->mtime != y->mtime) return x->mtime < y->mtime ? -1 : 1;
    if (x->mtime_ns != y->mtime_ns) return x->mtime_ns < y->mtime_ns ? -1 : 1;
    return strcmp(x->path, y->path);
}

static int collect(const char *root, entry **out, size_t *n, unsigned long long *total) {
    char **keys;
    size_t nk, cap = 0;
    *out = NULL;
    *n = 0;
    *total = 0;
    if (list_names(root, &keys, &nk) != 0) return -1;
    for (size_t i = 0; i < nk; i++) {
        char dir[PATH_MAX];
        struct stat st;
        snprintf(dir, sizeof dir, "%s/%s", root, keys[i]);
        if (stat(dir, &st) != 0 || !S_ISDIR(st.st_mode)) continue;
        char **names;
        size_t nn;
        if (list_names(dir, &names, &nn) != 0) continue;
        for (size_t j = 0; j < nn; j++) {
            char path[PATH_MAX];
            snprintf(path, sizeof path, "%s/%s", dir, names[j]);
            if (stat(path, &st) != 0 || !S_ISREG(st.st_mode)) continue;
            if (*n == cap) {
                cap = cap ? 2 * cap : 64;
                entry *grown = realloc(*out, cap * sizeof **out);
                if (!grown) break;
                *out = grown;
            }
            (*out)[*n].path = strdup(path);
            (*out)[*n].size = st.st_size;
            (*out)[*n].mtime = st.st_mtim.tv_sec;
            (*out)[*n].mtime_ns = st.st_mtim.tv_nsec;
            *total += (unsigned long long)st.st_size;
            (*n)++;
        }
        free_names(names, nn);
    }
    free_names(keys, nk);
    return 0;
}

/* Removes the stage folders left empty. */
static void prune_dirs(const char *root) {
    char **keys;
    size_t nk;
    if (list_names(root, &keys, &nk) != 0) return;
    for (size_t i = 0; i < nk; i++) {
        char dir[PATH_MAX];
        snprintf(dir, sizeof dir, "%s/%s", root, keys[i]);
        rmdir(dir); /* fails, as it should, when not empty */
    }
    free_names(keys, nk);
}

/* _cache_evict(root, max_bytes) -> entries removed, bytes left */
static int l_cache_evict(lua_State *L) {
    const char *root = checked_path(L, 1, "stage cache");
    lua_Integer cap = luaL_checkinteger(L, 2);
    entry *es;
    size_t n;
    unsigned long long total;
    lua_Integer removed = 0;
    if (collect(root, &es, &n, &total) == 0) {
        qsort(es, n, sizeof *es, older_first);
        for (size_t i = 0; i < n && total > (unsigned long long)cap; i++) {
            if (remove(es[i].path) == 0) {
                total -= (unsigned long long)es[i].size;
                removed++;
            }
        }
        for (size_t i = 0; i < n; i++) free(es[i].path);
        free(es);
        prune_dirs(root);
    }
    lua_pushinteger(L, removed);
    lua_pushinteger(L, (lua_Integer)total);
    return 2;
}

/* Removes every entry of the cache at `root` (a folder with CACHEDIR.TAG);
 * returns the entries and bytes removed, or -1 when root is not a cache. */
int strata_cache_clear(const char *root, unsigned long long *bytes) {
    char tag[PATH_MAX];
    snprintf(tag, sizeof tag, "%s/%s", root, TAG_NAME);
    *bytes = 0;
    if (access(tag, F_OK) != 0) return -1;
    entry *es;
    size_t n;
    unsigned long long total;
    int removed = 0;
    if (collect(root, &es, &n, &total) != 0) return -1;
    for (size_t i = 0; i < n; i++) {
        if (remove(es[i].path) == 0) {
            removed++;
            *bytes += (unsigned long long)es[i].size;
        }
        free(es[i].path);
    }
    free(es);
    prune_dirs(root);
    return removed;
}

void strata_lua_open_cache(lua_State *L) {
    static const luaL_Reg fns[] = {{"_geo_pack", l_geo_pack},       {"_geo_unpack", l_geo_unpack},
                                   {"_hash", l_hash},               {"_file_hash", l_file_hash},
                                   {"_cache_write", l_cache_write}, {"_cache_read", l_cache_read},
                                   {"_cache_list", l_cache_list},   {"_cache_touch", l_cache_touch},
                                   {"_cache_remove", l_cache_remove}, {"_cache_evict", l_cache_evict},
                                   {"_staged_read", l_staged_read}, {"_staged_write", l_staged_write},
                                   {"_volume_pack", l_volume_pack}, {"_volume_unpack", l_volume_unpack},
                                   {NULL, NULL}};
    /* not in strata.core: a sandboxed recipe may require strata.core, and
     * must not read, forge or evict cache entries or probe files with these.
     * lua/strata/cache.lua takes them from the registry, which only the
     * library (with debug) can reach. */
    luaL_newlib(L, fns);
    lua_setfield(L, LUA_REGISTRYINDEX, "strata.cache_fns");
}
