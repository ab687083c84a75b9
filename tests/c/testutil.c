#define _POSIX_C_SOURCE 200809L
#include "testutil.h"
#include <dirent.h>
#include <pthread.h>
#include <time.h>
#include <math.h>
#include <stdlib.h>
#define M_PI_TEST 3.14159265358979323846
#include <string.h>
#include <sys/stat.h>
#include <unistd.h>

int strata_test_passed, strata_test_failed;

#ifndef STRATA_TEST_TMP
#define STRATA_TEST_TMP "/tmp/strata-test"
#endif

static void mkdirs(const char *path) {
    char buf[1024];
    snprintf(buf, sizeof buf, "%s", path);
    for (char *p = buf + 1; *p; p++)
        if (*p == '/') { *p = 0; mkdir(buf, 0777); *p = '/'; }
    mkdir(buf, 0777);
}

const char *test_path(const char *name) {
    static char paths[16][1024];
    static int next;
    char dir[900];
    snprintf(dir, sizeof dir, "%s/c-%ld", STRATA_TEST_TMP, (long)getpid());
    mkdirs(dir);
    char *out = paths[next++ % 16];
    snprintf(out, 1024, "%s/%s", dir, name);
    return out;
}

const char *test_write(const char *name, const void *data, size_t len) {
    const char *p = test_path(name);
    /* a fresh file, not a truncated one: ext4 flushes truncated files on close
     * (auto_da_alloc), which makes thousands of rewrites take seconds */
    remove(p);
    FILE *f = fopen(p, "wb");
    if (!f) { perror(p); exit(2); }
    fwrite(data, 1, len, f);
    fclose(f);
    return p;
}

unsigned char *test_slurp(const char *path, size_t *len) {
    FILE *f = fopen(path, "rb");
    if (!f) return NULL;
    long n = fseek(f, 0, SEEK_END) == 0 ? ftell(f) : -1;
    unsigned char *b = n >= 0 && fseek(f, 0, SEEK_SET) == 0 ? malloc((size_t)n + 1) : NULL;
    if (b) {
        *len = fread(b, 1, (size_t)n, f);
        b[*len] = 0;
    }
    fclose(f);
    return b;
}

strata_geo *test_cube(strata_context *ctx) {
    static const float P[8][3] = {{0, 0, 0}, {1, 0, 0}, {1, 1, 0}, {0, 1, 0}, {0, 0, 1}, {1, 0, 1}, {1, 1, 1}, {0, 1, 1}};
    static const uint32_t fs[7] = {0, 4, 8, 12, 16, 20, 24};
    static const uint32_t cp[24] = {0, 3, 2, 1, 4, 5, 6, 7, 0, 1, 5, 4, 2, 3, 7, 6, 1, 2, 6, 5, 0, 4, 7, 3};
    strata_geo *g = strata_geo_new(STRATA_MESH, 8);
    if (!g) { fprintf(stderr, "test_cube: out of memory\n"); return NULL; }
    memcpy(strata_geo_P_write(g), P, sizeof P);
    strata_status s = strata_geo_set_faces(ctx, g, 6, fs, cp, 24);
    if (s != STRATA_OK) {
        fprintf(stderr, "test_cube: %s: %s\n", strata_status_name(s), strata_last_error(ctx));
        strata_geo_release(g);
        return NULL;
    }
    return g;
}

int test_survives_oom(strata_context *ctx, long max_steps,
                      strata_status (*op)(strata_context *ctx, void *user), void *user) {
    for (long k = 1; k <= max_steps; k++) {
        strata_alloc_fail_after(k);
        strata_status s = op(ctx, user);
        strata_alloc_fail_after(0);
        if (s == STRATA_OK) return 1;
        if (s != STRATA_ERR_NOMEM) {
            fprintf(stderr, "oom at allocation %ld: %s: %s\n", k, strata_status_name(s), strata_last_error(ctx));
            return 0;
        }
    }
    fprintf(stderr, "oom: still failing after %ld allocations\n", max_steps);
    return 0;
}

int test_finish(void) {
    printf("%d passed, %d failed\n", strata_test_passed, strata_test_failed);
    return strata_test_failed ? 1 : 0;
}

/* UV sphere of radius r around c, closed by construction (seam wraps by
 * index); noise > 0 displaces points radially by r * noise * a fixed
 * pattern (a bumpy "rock"). Normals out. */
strata_geo *test_uv_sphere(strata_context *ctx, const double c[3], double r, int nlat, int nlon, double noise) {
    size_t np = 2 + (size_t)(nlat - 1) * nlon, nt = 2 * (size_t)nlon * (nlat - 1);
    float *P = malloc(np * 12);
    uint32_t *T = malloc(nt * 12);
    for (size_t i = 0; i < np; i++) {
        double th, ph = 0;
        if (i == 0) th = 0;
        else if (i == np - 1) th = M_PI_TEST;
        else {
            th = M_PI_TEST * (double)(1 + (i - 1) / nlon) / nlat;
            ph = 2 * M_PI_TEST * (double)((i - 1) % nlon) / nlon;
        }
        double rr = r * (1 + noise * sin(7 * th) * sin(9 * ph));
        P[3 * i] = (float)(c[0] + rr * sin(th) * cos(ph));
        P[3 * i + 1] = (float)(c[1] + rr * cos(th));
        P[3 * i + 2] = (float)(c[2] + rr * sin(th) * sin(ph));
    }
#define RING(i, j) (uint32_t)(1 + (size_t)((i) - 1) * nlon + (size_t)(((j) % nlon + nlon) % nlon))
    size_t t = 0;
    uint32_t south = (uint32_t)(np - 1);
    for (int j = 0; j < nlon; j++) {
        uint32_t *a = T + 3 * t++;
        a[0] = 0; a[1] = RING(1, j + 1); a[2] = RING(1, j);
    }
    for (int i = 1; i + 1 < nlat; i++)
        for (int j = 0; j < nlon; j++) {
            uint32_t a = RING(i, j), b = RING(i, j + 1), cc = RING(i + 1, j + 1), d = RING(i + 1, j);
            uint32_t *x = T + 3 * t++, *y = T + 3 * t++;
            x[0] = a; x[1] = b; x[2] = cc;
            y[0] = a; y[1] = cc; y[2] = d;
        }
    for (int j = 0; j < nlon; j++) {
        uint32_t *a = T + 3 * t++;
        a[0] = south; a[1] = RING(nlat - 1, j); a[2] = RING(nlat - 1, j + 1);
    }
#undef RING
    strata_geo *g = NULL;
    strata_status s = strata_mesh_from_triangles(ctx, P, np, T, nt, &g);
    free(P);
    free(T);
    if (s != STRATA_OK) return NULL;
    if (strata_geo_signed_volume(g) < 0) {
        uint32_t *cp = (uint32_t *)g->corner_point->data;
        for (size_t f = 0; f < g->nfaces; f++) { uint32_t tmp = cp[3 * f + 1]; cp[3 * f + 1] = cp[3 * f + 2]; cp[3 * f + 2] = tmp; }
    }
    return g;
}

/* Number of "*.tmp.*" names left in the directory holding path. */
int test_temp_files_beside(const char *path) {
    char dir[1024];
    snprintf(dir, sizeof dir, "%s", path);
    char *slash = strrchr(dir, '/');
    if (slash) *slash = 0;
    DIR *d = opendir(dir);
    if (!d) return 0;
    int count = 0;
    struct dirent *e;
    while ((e = readdir(d)))
        if (strstr(e->d_name, ".tmp.")) count++;
    closedir(d);
    return count;
}

int test_exists(const char *path) {
    FILE *f = fopen(path, "rb");
    if (f) fclose(f);
    return f != NULL;
}

/* ---- stops from a second thread ---- */
typedef struct stopper {
    pthread_t thread;
    double delay, sent;
} stopper;

static void *stop_later(void *user) {
    stopper *s = user;
    struct timespec ts = {0, (long)(s->delay * 1e9)};
    nanosleep(&ts, NULL);
    s->sent = strata_now();
    strata_request_stop(STRATA_STOP_SIGNAL);
    return NULL;
}

/* Runs op with a stop after 50 ms; checks the status, the latency and the message. */
void test_check_stop(strata_context *ctx, const char *name, strata_status (*op)(strata_context *, void *),
                       void *user) {
    stopper s = {0};
    s.delay = 0.05;
    strata_clear_stop();
    if (pthread_create(&s.thread, NULL, stop_later, &s) != 0) {
        CHECK(!"pthread_create");
        return;
    }
    strata_status st = op(ctx, user);
    double done = strata_now();
    pthread_join(s.thread, NULL);
    strata_clear_stop();
    double latency = done - s.sent;
    if (st != STRATA_ERR_INTERRUPTED || !(latency >= 0 && latency < 1.0))
        fprintf(stderr, "%s: %s (%s), %.3f s after the stop request\n", name, strata_status_name(st),
                strata_last_error(ctx), latency);
    CHECK(st == STRATA_ERR_INTERRUPTED);
    CHECK(latency >= 0 && latency < 1.0);
    CHECK(strstr(strata_last_error(ctx), name) != NULL);
    CHECK(strstr(strata_last_error(ctx), "stopped by a signal") != NULL);
    CHECK(strata_stop_requested() == 0);
}
