/* OBJ writer benchmark: the same large mesh written by the old printf-based
 * writer (kept below as the reference, as it was before runtime/io/fmt.c)
 * and by strata_obj_write, with 1 and 2 threads, in one run.
 *   bench_obj [--cells N] [--repeats R] [--dir DIR]
 * The mesh: an N x N cell grid (default 1000: 1,002,001 points, 2,000,000
 * triangles) displaced by a sum of sines, its points jittered off the
 * lattice, with point uv, N and Cd, so most numbers need 7 to 9 digits, as
 * in a finished terrain. Each writer runs R times (default 3; the
 * old one once, it takes seconds); the median is reported.
 *   "file": a real file in DIR, as strata writes it (temporary, fsync,
 *           rename): what a run waits for;
 *   "null": the same writer with its bytes sent to /dev/null
 *           (strata_outfile_test_device): the formatting alone, without the
 *           disk;
 *   "floor": the same number of bytes written from memory by
 *           strata_write_file_atomic to a file: the disk and the fsync,
 *           which no formatter can beat.
 * MB/s is bytes / wall seconds; cpu_s counts every thread. One JSON object
 * on stdout; scratch files go to DIR and are removed. */
#define _GNU_SOURCE /* strtof_l for the old writer's formatter */
#include "bench_util.h"
#include "geo/geo.h"
#include "io/io.h"
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/stat.h>
#include <unistd.h>

#define MAX_REPEATS 9

/* ---- the old writer (runtime/io/obj.c before the fast formatter), kept
 * verbatim in behaviour: the old strata_format_float ("%.7g", else "%.9g",
 * under the C locale; copied here because the library's now calls
 * strata_fmt_f32) for every float and snprintf for every face index, through
 * stdio ---- */
#include <locale.h>
static locale_t old_c_locale(void) {
    static locale_t l;
    if (!l) l = newlocale(LC_ALL_MASK, "C", (locale_t)0);
    return l;
}
static int old_format_float(char *buf, float v) {
    if (!isfinite(v)) v = 0;
    locale_t old = uselocale(old_c_locale());
    int n = snprintf(buf, 32, "%.7g", (double)v);
    if (strtof_l(buf, NULL, old_c_locale()) != v) n = snprintf(buf, 32, "%.9g", (double)v);
    uselocale(old);
    return n;
}

#define OLD_MAX_GROUPS 64

static void old_put_floats(strata_outfile *f, const char *prefix, const float *v, int n) {
    char line[8 + 4 * 33];
    size_t k = strlen(prefix);
    memcpy(line, prefix, k);
    for (int j = 0; j < n; j++) {
        line[k++] = ' ';
        k += (size_t)old_format_float(line + k, v[j]);
    }
    line[k++] = '\n';
    strata_outfile_write(f, line, k);
}

static const strata_attr *old_float_attr(const strata_geo *g, const char *name, int min_comps, int allow_vertex) {
    const strata_attr *a = strata_geo_find(g, STRATA_POINT, name);
    if (!a && allow_vertex) a = strata_geo_find(g, STRATA_VERTEX, name);
    if (a && (a->type != STRATA_FLOAT || a->components < min_comps)) a = NULL;
    return a;
}

static int old_write_poll(strata_context *ctx, strata_outfile *f, size_t i, strata_status *s) {
    if (i % STRATA_IO_POLL == 0 && (*s = strata_check_stop(ctx, f->path)) != STRATA_OK) return 1;
    return f->error != 0;
}

static strata_status old_obj_write(strata_context *ctx, const strata_geo *g, const char *path) {
    if (strata_geo_has_nonfinite(g, 1))
        return strata_fail(ctx, STRATA_ERR_INVALID, "%s: geometry has NaN or Inf values; not written", path);
    strata_status s = strata_check_stop(ctx, path);
    if (s) return s;
    strata_outfile f;
    if ((s = strata_outfile_open(ctx, &f, path))) return s;
    const float *P = strata_geo_P(g);
    const strata_attr *cd = old_float_attr(g, "Cd", 3, 0);
    const strata_attr *uv = g->kind == STRATA_MESH ? old_float_attr(g, "uv", 2, 1) : NULL;
    const strata_attr *N = g->kind == STRATA_MESH ? old_float_attr(g, "N", 3, 1) : NULL;
    strata_outfile_puts(&f, "# strata " STRATA_VERSION "\n");
    for (size_t i = 0; i < g->npoints; i++) {
        if (old_write_poll(ctx, &f, i, &s)) goto end;
        float v[6];
        memcpy(v, P + 3 * i, 12);
        if (cd) memcpy(v + 3, (const float *)cd->data->data + (size_t)cd->components * i, 12);
        old_put_floats(&f, "v", v, cd ? 6 : 3);
    }
    size_t n_uv = uv ? strata_geo_count(g, uv->cls) : 0, n_N = N ? strata_geo_count(g, N->cls) : 0;
    for (size_t i = 0; i < n_uv; i++) {
        if (old_write_poll(ctx, &f, i, &s)) goto end;
        old_put_floats(&f, "vt", (const float *)uv->data->data + (size_t)uv->components * i, 2);
    }
    for (size_t i = 0; i < n_N; i++) {
        if (old_write_poll(ctx, &f, i, &s)) goto end;
        old_put_floats(&f, "vn", (const float *)N->data->data + (size_t)N->components * i, 3);
    }
    char tok[80];
    if (g->kind == STRATA_CURVE && g->npoints) {
        strata_outfile_puts(&f, "l");
        for (size_t i = 0; i < g->npoints; i++) {
            if (old_write_poll(ctx, &f, i, &s)) goto end;
            strata_outfile_write(&f, tok, (size_t)snprintf(tok, sizeof tok, " %zu", i + 1));
        }
        if (g->closed) strata_outfile_puts(&f, " 1");
        strata_outfile_puts(&f, "\n");
    }
    const strata_attr *groups[OLD_MAX_GROUPS];
    int ngroups = 0;
    for (size_t i = 0; i < g->nattrs && ngroups < OLD_MAX_GROUPS; i++) {
        const strata_attr *a = &g->attrs[i];
        if (a->cls == STRATA_FACE && a->type == STRATA_INT && a->components == 1 && strncmp(a->name, "group:", 6) == 0 &&
            a->name[6] && !strpbrk(a->name + 6, " \t#"))
            groups[ngroups++] = a;
    }
    const uint32_t *fs = strata_geo_face_start(g), *cp = strata_geo_corners(g);
    uint64_t prev_mask = 0;
    for (size_t fi = 0; g->kind == STRATA_MESH && fi < g->nfaces; fi++) {
        if (old_write_poll(ctx, &f, fi, &s)) goto end;
        uint64_t mask = 0;
        for (int k = 0; k < ngroups; k++)
            if (((const int32_t *)groups[k]->data->data)[fi]) mask |= (uint64_t)1 << k;
        if (mask != prev_mask) {
            strata_outfile_puts(&f, "g");
            for (int k = 0; k < ngroups; k++)
                if (mask & ((uint64_t)1 << k)) {
                    strata_outfile_puts(&f, " ");
                    strata_outfile_puts(&f, groups[k]->name + 6);
                }
            strata_outfile_puts(&f, "\n");
            prev_mask = mask;
        }
        strata_outfile_puts(&f, "f");
        for (uint32_t c = fs[fi]; c < fs[fi + 1]; c++) {
            if (c % STRATA_IO_POLL == 0 && old_write_poll(ctx, &f, 0, &s)) goto end;
            unsigned long long v = (unsigned long long)cp[c] + 1;
            unsigned long long t = uv ? (uv->cls == STRATA_POINT ? v : (unsigned long long)c + 1) : 0;
            unsigned long long n = N ? (N->cls == STRATA_POINT ? v : (unsigned long long)c + 1) : 0;
            int k;
            if (uv && N) k = snprintf(tok, sizeof tok, " %llu/%llu/%llu", v, t, n);
            else if (uv) k = snprintf(tok, sizeof tok, " %llu/%llu", v, t);
            else if (N) k = snprintf(tok, sizeof tok, " %llu//%llu", v, n);
            else k = snprintf(tok, sizeof tok, " %llu", v);
            strata_outfile_write(&f, tok, (size_t)k);
        }
        strata_outfile_puts(&f, "\n");
    }
end:
    if (s) {
        strata_outfile_abort(&f);
        return s;
    }
    return strata_outfile_commit(ctx, &f);
}

/* ---- the bench ---- */

static double file_size(const char *path) {
    struct stat st;
    return stat(path, &st) == 0 ? (double)st.st_size : 0;
}

/* Height of the displaced grid and its gradient (for the normals). */
static double height(double x, double z, double *dx, double *dz) {
    *dx = 12.0 / 37.0 * cos(x / 37.0) * cos(z / 53.0) + 3.0 / 11.0 * cos((x + 2 * z) / 11.0) +
          0.7 * z / 900.0 * cos(x * z / 900.0);
    *dz = -12.0 / 53.0 * sin(x / 37.0) * sin(z / 53.0) + 6.0 / 11.0 * cos((x + 2 * z) / 11.0) +
          0.7 * x / 900.0 * cos(x * z / 900.0);
    return 12.0 * sin(x / 37.0) * cos(z / 53.0) + 3.0 * sin((x + 2 * z) / 11.0) + 0.7 * sin(x * z / 900.0);
}

/* Like a detailed terrain after subdivision and displacement: the points
 * moved off the lattice by up to a tenth of a cell, uv from the moved
 * positions, normals from the surface, colours from height and position. */
static strata_geo *displaced_grid(strata_context *ctx, int cells) {
    const double size = 500.0, jitter = 0.1 * size / cells;
    strata_grid_opts o = {{(float)size, (float)size}, {cells, cells}, {0, 0, 0}};
    strata_geo *g = NULL;
    if (strata_grid(ctx, &o, &g) != STRATA_OK) return NULL;
    float *P = strata_geo_P_write(g);
    float *cd = strata_geo_add(ctx, g, STRATA_POINT, "Cd", STRATA_FLOAT, 3);
    float *uv = strata_geo_write(g, STRATA_POINT, "uv"), *N = strata_geo_write(g, STRATA_POINT, "N");
    if (!cd || !uv || !N) return NULL;
    for (size_t i = 0; i < g->npoints; i++) {
        double x = P[3 * i] + jitter * sin(1.7 * (double)i), z = P[3 * i + 2] + jitter * cos(2.3 * (double)i), dx, dz;
        double h = height(x, z, &dx, &dz), len = sqrt(dx * dx + 1 + dz * dz);
        P[3 * i] = (float)x;
        P[3 * i + 1] = (float)h;
        P[3 * i + 2] = (float)z;
        uv[2 * i] = (float)(x / size + 0.5);
        uv[2 * i + 1] = (float)(z / size + 0.5);
        N[3 * i] = (float)(-dx / len);
        N[3 * i + 1] = (float)(1 / len);
        N[3 * i + 2] = (float)(-dz / len);
        cd[3 * i] = (float)(0.5 + h / 40.0);
        cd[3 * i + 1] = (float)(0.5 + 0.5 * sin(x / 7.0));
        cd[3 * i + 2] = (float)(0.5 + 0.5 * cos(z / 9.0));
    }
    return g;
}

typedef struct run {
    const char *writer, *target;
    int threads;
    double wall, cpu, bytes;
} run;

typedef strata_status (*writer_fn)(strata_context *, const strata_geo *, const char *);

/* Runs fn `repeats` times; to_null sends the bytes to /dev/null and counts
 * `bytes` for them (a device has no size to read back). */
static int measure(strata_context *ctx, const strata_geo *g, const char *path, writer_fn fn, int repeats, int to_null,
                   double bytes, run *out) {
    double wall[MAX_REPEATS], cpu[MAX_REPEATS];
    for (int r = 0; r < repeats; r++) {
        if (to_null) strata_outfile_test_device("/dev/null");
        double w0 = bench_wall_now(), c0 = bench_cpu_now();
        strata_status s = fn(ctx, g, path);
        wall[r] = bench_wall_now() - w0;
        cpu[r] = bench_cpu_now() - c0;
        strata_outfile_test_device(NULL);
        if (s != STRATA_OK) {
            fprintf(stderr, "bench_obj: %s\n", strata_last_error(ctx));
            return 0;
        }
        out->bytes = to_null ? bytes : file_size(path);
        remove(path);
    }
    out->wall = bench_median(wall, repeats);
    out->cpu = bench_median(cpu, repeats);
    return 1;
}

/* The floor: the same bytes from memory through the same atomic writer. */
static const unsigned char *floor_data;
static size_t floor_len;
static strata_status floor_write(strata_context *ctx, const strata_geo *g, const char *path) {
    (void)g;
    return strata_write_file_atomic(ctx, path, floor_data, floor_len);
}

int main(int argc, char **argv) {
    int cells = 1000, repeats = 3;
    const char *dir = ".";
    for (int i = 1; i < argc; i++) {
        if (!strcmp(argv[i], "--cells") && i + 1 < argc) cells = atoi(argv[++i]);
        else if (!strcmp(argv[i], "--repeats") && i + 1 < argc) repeats = atoi(argv[++i]);
        else if (!strcmp(argv[i], "--dir") && i + 1 < argc) dir = argv[++i];
        else {
            fprintf(stderr, "usage: bench_obj [--cells N] [--repeats R] [--dir DIR]\n");
            return 2;
        }
    }
    if (repeats < 1) repeats = 1;
    if (repeats > MAX_REPEATS) repeats = MAX_REPEATS;
    strata_context *ctx = strata_context_new();
    strata_geo *g = displaced_grid(ctx, cells);
    if (!g) {
        fprintf(stderr, "bench_obj: %s\n", strata_last_error(ctx));
        return 1;
    }
    char path[1024];
    snprintf(path, sizeof path, "%s/.bench_obj.%ld.obj", dir, (long)getpid());

    run runs[8];
    int nruns = 0, ok = 1;
    /* old: file, then null with its byte count; new: the same at 1 and 2 threads */
    strata_context_set_threads(ctx, 1);
    runs[nruns] = (run){"old", "file", 1, 0, 0, 0};
    ok = measure(ctx, g, path, old_obj_write, 1, 0, 0, &runs[nruns++]);
    if (ok) {
        runs[nruns] = (run){"old", "null", 1, 0, 0, 0};
        ok = measure(ctx, g, path, old_obj_write, 1, 1, runs[nruns - 1].bytes, &runs[nruns]);
        nruns++;
    }
    for (int threads = 1; ok && threads <= 2; threads++) {
        strata_context_set_threads(ctx, threads);
        runs[nruns] = (run){"new", "file", threads, 0, 0, 0};
        ok = measure(ctx, g, path, strata_obj_write, repeats, 0, 0, &runs[nruns++]);
        if (!ok) break;
        runs[nruns] = (run){"new", "null", threads, 0, 0, 0};
        ok = measure(ctx, g, path, strata_obj_write, repeats, 1, runs[nruns - 1].bytes, &runs[nruns]);
        nruns++;
    }
    if (ok) {
        size_t len = (size_t)runs[2].bytes;
        unsigned char *data = malloc(len ? len : 1);
        if (data) memset(data, 'x', len);
        floor_data = data;
        floor_len = len;
        runs[nruns] = (run){"floor", "file", 1, 0, 0, 0};
        ok = data && measure(ctx, g, path, floor_write, repeats, 0, 0, &runs[nruns++]);
        free(data);
    }
    if (!ok) return 1;
    printf("{\"bench\":\"obj\",\"points\":%zu,\"triangles\":%zu,\"repeats\":%d,\"runs\":[", g->npoints, g->nfaces,
           repeats);
    for (int k = 0; k < nruns; k++)
        printf("%s{\"writer\":\"%s\",\"target\":\"%s\",\"threads\":%d,\"bytes\":%.0f,\"wall_s\":%.3f,\"cpu_s\":%.3f,"
               "\"mb_per_s\":%.1f}",
               k ? "," : "", runs[k].writer, runs[k].target, runs[k].threads, runs[k].bytes, runs[k].wall, runs[k].cpu,
               runs[k].wall > 0 ? runs[k].bytes / runs[k].wall / 1e6 : 0);
    printf("]}\n");
    strata_geo_release(g);
    strata_context_release(ctx);
    return 0;
}
