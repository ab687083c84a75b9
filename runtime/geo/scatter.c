/* Rule-based scattering, placement along curves and proxy meshes (see scatter.h).
 *
 * Per rule:
 *  1. every triangle t with area A and corner densities d0, d1, d2 draws
 *     n = floor(A * dmax) + (u < frac(A * dmax)) candidates (dmax the largest
 *     corner density: the linear density inside never exceeds it), uniform on
 *     the triangle (Turk's square-root mapping, "Generating random points in
 *     triangles", Graphics Gems I, 1990); each is kept with probability
 *     d(b) / dmax, d(b) the density interpolated at its barycentrics. That is
 *     rejection sampling of the density field: the expected count is the
 *     integral of the density, sum A (d0 + d1 + d2) / 3, with less variance
 *     than a Poisson count because the whole part of A * dmax is not random;
 *  2. the candidates are sorted by a 64-bit random priority and accepted
 *     greedily (random sequential adsorption, the "dart throwing" of Cook,
 *     "Stochastic sampling in computer graphics", ACM TOG 5(1), 1986, with all
 *     darts drawn first): rejected when nearer than `avoid[k]` to an instance
 *     of an earlier rule k or nearer than `radius` to an accepted instance of
 *     its own rule, looked up in spatial hash grids;
 *  3. the survivors get their normal, up, roll, scale, asset and orientation.
 * Steps 1 and 3 run in parallel over fixed chunks; step 2 is sequential (its
 * order is the priority order, which is what makes it deterministic). */
#include "geo/scatter.h"
#include "geo/curve.h"
#include <math.h>
#include <stdio.h>
#include <string.h>

#define SCATTER_GRAIN 4096
/* per candidate: the record (48), two sort pairs (32), the accepted copy and
 * its grid links (~24), and room for the instance it may become (~110 in the
 * output points and the placed list) */
#define CANDIDATE_BYTES 220.0
#define PI_D 3.14159265358979323846

typedef struct cand {
    float p[3];
    float b1, b2;     /* barycentrics of corners 1 and 2 (canonical order), corner 0 gets 1 - b1 - b2 */
    uint32_t tri;
    uint32_t j;       /* its number within the triangle */
    uint32_t keep;    /* kept by the density */
    uint64_t key;     /* the triangle's key */
    uint64_t prio;
} cand;

/* ---- small vector and quaternion helpers ---- */
static void normalize3(double v[3]) {
    double l = sqrt(v[0] * v[0] + v[1] * v[1] + v[2] * v[2]);
    if (l > 0) { v[0] /= l; v[1] /= l; v[2] /= l; }
}
static void cross3(const double a[3], const double b[3], double o[3]) {
    o[0] = a[1] * b[2] - a[2] * b[1];
    o[1] = a[2] * b[0] - a[0] * b[2];
    o[2] = a[0] * b[1] - a[1] * b[0];
}
/* Hamilton product a * b of (x, y, z, w) quaternions. */
static void qmul(const double a[4], const double b[4], double o[4]) {
    double x = a[3] * b[0] + a[0] * b[3] + a[1] * b[2] - a[2] * b[1];
    double y = a[3] * b[1] - a[0] * b[2] + a[1] * b[3] + a[2] * b[0];
    double z = a[3] * b[2] + a[0] * b[1] - a[1] * b[0] + a[2] * b[3];
    double w = a[3] * b[3] - a[0] * b[0] - a[1] * b[1] - a[2] * b[2];
    o[0] = x; o[1] = y; o[2] = z; o[3] = w;
}
/* Shortest arc from unit a to unit t, with FORMATS.md's fallback for opposite
 * vectors: a half turn about normalize(a x X), or a x Y when that is zero. */
static void shortest_arc(const double a[3], const double t[3], double q[4]) {
    double d = a[0] * t[0] + a[1] * t[1] + a[2] * t[2];
    if (d > 1 - 1e-9) { q[0] = q[1] = q[2] = 0; q[3] = 1; return; }
    if (d < -1 + 1e-9) {
        double ax[3], X[3] = {1, 0, 0}, Y[3] = {0, 1, 0};
        cross3(a, X, ax);
        if (ax[0] * ax[0] + ax[1] * ax[1] + ax[2] * ax[2] < 1e-12) cross3(a, Y, ax);
        normalize3(ax);
        q[0] = ax[0]; q[1] = ax[1]; q[2] = ax[2]; q[3] = 0;
        return;
    }
    double c[3];
    cross3(a, t, c);
    double l = sqrt(c[0] * c[0] + c[1] * c[1] + c[2] * c[2] + (1 + d) * (1 + d));
    q[0] = c[0] / l; q[1] = c[1] / l; q[2] = c[2] / l; q[3] = (1 + d) / l;
}
/* orient = q_align(+Y -> up) * q_roll(+Y, roll) */
static void orient_of(const double up[3], double roll_deg, float out[4]) {
    static const double Y[3] = {0, 1, 0};
    double qa[4], qr[4], q[4], h = 0.5 * roll_deg * PI_D / 180.0;
    shortest_arc(Y, up, qa);
    qr[0] = 0; qr[1] = sin(h); qr[2] = 0; qr[3] = cos(h);
    qmul(qa, qr, q);
    for (int k = 0; k < 4; k++) out[k] = (float)q[k];
}
/* Rotates v by unit quaternion q. */
static void qrot(const double q[4], const double v[3], double o[3]) {
    double u[3] = {q[0], q[1], q[2]}, t[3], c[3];
    cross3(u, v, t);
    for (int k = 0; k < 3; k++) t[k] *= 2;
    cross3(u, t, c);
    for (int k = 0; k < 3; k++) o[k] = v[k] + q[3] * t[k] + c[k];
}
/* Slerp between +Y and unit n by t (0: +Y, 1: n). */
static void blend_up(const double n[3], double t, double up[3]) {
    if (t >= 1) { memcpy(up, n, sizeof(double) * 3); return; }
    if (t <= 0) { up[0] = 0; up[1] = 1; up[2] = 0; return; }
    double c = n[1] < -1 ? -1 : n[1] > 1 ? 1 : n[1];
    double th = acos(c), s = sin(th);
    if (th < 1e-9) { up[0] = 0; up[1] = 1; up[2] = 0; return; }
    if (s < 1e-9) { /* n = -Y: any great circle; turn about X */
        up[0] = 0; up[1] = cos(t * th); up[2] = sin(t * th);
        return;
    }
    double a = sin((1 - t) * th) / s, b = sin(t * th) / s;
    up[0] = b * n[0]; up[1] = a + b * n[1]; up[2] = b * n[2];
    normalize3(up);
}

static inline double u01(uint32_t v) { return (double)(v >> 8) * (1.0 / 16777216.0); }

/* An index in [0, n) drawn by the weights, from the random bits u. */
static int pick_weighted(const double *weights, int n, uint32_t u) {
    if (n <= 1) return 0;
    double total = 0;
    for (int k = 0; k < n; k++) total += weights[k];
    double x = u01(u) * total, acc = 0;
    for (int k = 0; k < n; k++) {
        acc += weights[k];
        if (x < acc) return k;
    }
    return n - 1;
}

/* ---- spatial hash grid over accepted instances: (x, z) columns ---- */
typedef struct hslot { uint64_t key; uint32_t head; uint32_t pad; } hslot; /* key 0: empty */
typedef struct hgrid {
    double cell, inv;
    size_t mask;       /* table size - 1 */
    size_t used;       /* occupied slots */
    hslot *slots;      /* key and head side by side: one cache line per probe */
    uint32_t *next;    /* items chained per cell */
    const float *pts;  /* 3 floats per item */
    size_t n, cap;
} hgrid;

static void hgrid_free(hgrid *g) {
    strata_free(g->slots); strata_free(g->next);
    memset(g, 0, sizeof *g);
}
/* The table starts small and doubles at half load: it holds occupied cells,
 * far fewer than the candidates, and a small table stays in cache. */
static int hgrid_init(hgrid *g, double cell, size_t cap, const float *pts) {
    memset(g, 0, sizeof *g);
    g->cell = cell; g->inv = 1.0 / cell; g->pts = pts; g->cap = cap;
    g->mask = 1023;
    g->slots = strata_calloc(g->mask + 1, sizeof(hslot));
    g->next = strata_malloc((cap ? cap : 1) * sizeof(uint32_t));
    if (!g->slots || !g->next) { hgrid_free(g); return -1; }
    return 0;
}
static inline uint64_t cell_key(int64_t x, int64_t z) {
    return ((uint64_t)(x & 0x7FFFFFFF) << 32) | (uint64_t)(uint32_t)z | (1ull << 63);
}
static inline size_t cell_slot(const hgrid *g, uint64_t key) {
    uint64_t h = key * 0x9E3779B97F4A7C15ull;
    size_t s = (size_t)(h >> 32) & g->mask;
    while (g->slots[s].key && g->slots[s].key != key) s = (s + 1) & g->mask;
    return s;
}
static int hgrid_grow(hgrid *g) {
    size_t old = g->mask + 1;
    hslot *os = g->slots;
    hslot *ns = strata_calloc(2 * old, sizeof(hslot));
    if (!ns) return -1;
    g->slots = ns;
    g->mask = 2 * old - 1;
    for (size_t i = 0; i < old; i++)
        if (os[i].key) g->slots[cell_slot(g, os[i].key)] = os[i];
    strata_free(os);
    return 0;
}
static int hgrid_insert(hgrid *g, uint32_t item) {
    if (2 * (g->used + 1) > g->mask + 1 && hgrid_grow(g)) return -1;
    const float *p = g->pts + 3 * (size_t)item;
    uint64_t key = cell_key((int64_t)floor(p[0] * g->inv), (int64_t)floor(p[2] * g->inv));
    size_t s = cell_slot(g, key);
    if (!g->slots[s].key) { g->slots[s].key = key; g->next[item] = UINT32_MAX; g->used++; }
    else g->next[item] = g->slots[s].head;
    g->slots[s].head = item;
    g->n++;
    return 0;
}
/* 1 when an item lies nearer than d to p (3D distance). The cells are
 * columns (x, z), 2d wide as the callers make them: the query's square spans
 * at most 2 x 2 of them, 4 lookups where cubes of size d take 27, and a lookup
 * (a hash probe, likely a cache miss) costs more than the few extra distance
 * tests with the points above or below in the same column (overhangs). */
static int hgrid_near(const hgrid *g, const float p[3], double d) {
    if (!g->n || d <= 0) return 0;
    double d2 = d * d;
    int64_t lo[3], hi[3];
    for (int k = 0; k < 3; k += 2) {
        lo[k] = (int64_t)floor((p[k] - d) * g->inv);
        hi[k] = (int64_t)floor((p[k] + d) * g->inv);
    }
    for (int64_t x = lo[0]; x <= hi[0]; x++)
            for (int64_t z = lo[2]; z <= hi[2]; z++) {
                size_t s = cell_slot(g, cell_key(x, z));
                if (!g->slots[s].key) continue;
                for (uint32_t i = g->slots[s].head; i != UINT32_MAX; i = g->next[i]) {
                    const float *q = g->pts + 3 * (size_t)i;
                    double dx = q[0] - p[0], dy = q[1] - p[1], dz = q[2] - p[2];
                    if (dx * dx + dy * dy + dz * dz < d2) return 1;
                }
            }
    return 0;
}

/* ---- LSD radix sort of (key, index) pairs by key, 8 bits per pass ---- */
typedef struct kv { uint64_t k; uint32_t v; uint32_t pad; } kv;
static void radix_sort(kv *a, kv *tmp, size_t n) {
    for (int shift = 0; shift < 64; shift += 8) {
        size_t count[257] = {0};
        for (size_t i = 0; i < n; i++) count[((a[i].k >> shift) & 0xff) + 1]++;
        if (count[((a[0].k >> shift) & 0xff) + 1] == n) continue; /* every key has this digit */
        for (int b = 0; b < 256; b++) count[b + 1] += count[b];
        for (size_t i = 0; i < n; i++) tmp[count[(a[i].k >> shift) & 0xff]++] = a[i];
        memcpy(a, tmp, n * sizeof(kv));
    }
}

/* ---- the mesh, prepared ---- */
typedef struct prep {
    const float *P, *N;
    const uint32_t *tri;     /* 3 per triangle */
    size_t ntris, npoints;
    uint64_t *key;           /* per triangle */
    uint8_t *perm;           /* canonical corner order per triangle: corner c of the key order is tri[3t + perm digit] */
} prep;

static int less_bits(const float *a, const float *b) {
    uint32_t x[3], y[3];
    memcpy(x, a, 12); memcpy(y, b, 12);
    for (int k = 0; k < 3; k++) if (x[k] != y[k]) return x[k] < y[k];
    return 0;
}
/* The three corners of triangle t in canonical order (by position bits). */
static void canonical(const prep *m, size_t t, uint32_t c[3]) {
    uint8_t p = m->perm[t];
    c[0] = m->tri[3 * t + (p & 3)]; c[1] = m->tri[3 * t + ((p >> 2) & 3)]; c[2] = m->tri[3 * t + ((p >> 4) & 3)];
}

typedef struct key_job { prep *m; } key_job;
static strata_status key_range(void *user, size_t begin, size_t end) {
    prep *m = ((key_job *)user)->m;
    for (size_t t = begin; t < end; t++) {
        const uint32_t *c = m->tri + 3 * t;
        int o[3] = {0, 1, 2};
        /* sort three by position bits */
        for (int i = 0; i < 2; i++)
            for (int j = 0; j < 2 - i; j++)
                if (less_bits(m->P + 3 * (size_t)c[o[j + 1]], m->P + 3 * (size_t)c[o[j]])) { int s = o[j]; o[j] = o[j + 1]; o[j + 1] = s; }
        m->perm[t] = (uint8_t)(o[0] | (o[1] << 2) | (o[2] << 4));
        float v[9];
        for (int k = 0; k < 3; k++) memcpy(v + 3 * k, m->P + 3 * (size_t)c[o[k]], 12);
        m->key[t] = strata_hash_bytes(v, sizeof v, 0x5ca77e2d1ce5ull);
    }
    return STRATA_OK;
}

typedef struct gen_job {
    const prep *m;
    const strata_scatter_rule *r;
    uint64_t seed;
    uint32_t *count;    /* pass 1: per triangle */
    double *expected;   /* per triangle: A * mean density */
    double *area;       /* per triangle with a non-zero density */
    const size_t *offset;
    cand *out;          /* pass 2 */
} gen_job;

static double corner_density(const strata_scatter_rule *r, uint32_t p) {
    double d = r->density ? (double)r->density[p] : (double)r->density_const;
    return d > 0 && d < INFINITY ? d : 0;
}

static double tri_area(const float *P, const uint32_t c[3]) {
    double u[3], v[3], n[3];
    for (int k = 0; k < 3; k++) {
        u[k] = (double)P[3 * (size_t)c[1] + k] - P[3 * (size_t)c[0] + k];
        v[k] = (double)P[3 * (size_t)c[2] + k] - P[3 * (size_t)c[0] + k];
    }
    cross3(u, v, n);
    return 0.5 * sqrt(n[0] * n[0] + n[1] * n[1] + n[2] * n[2]);
}

static strata_status count_range(void *user, size_t begin, size_t end) {
    gen_job *j = user;
    for (size_t t = begin; t < end; t++) {
        uint32_t c[3];
        canonical(j->m, t, c);
        double d0 = corner_density(j->r, c[0]), d1 = corner_density(j->r, c[1]), d2 = corner_density(j->r, c[2]);
        double dmax = fmax(d0, fmax(d1, d2)), A = tri_area(j->m->P, c);
        j->expected[t] = A * (d0 + d1 + d2) / 3.0;
        j->area[t] = dmax > 0 ? A : 0;
        double lam = A * dmax;
        if (!(lam > 0)) { j->count[t] = 0; continue; }
        if (lam > 4e9) lam = 4e9; /* refused by the caller's estimate anyway */
        double whole = floor(lam);
        strata_rng_out u = strata_philox(j->seed, j->m->key[t], 0);
        j->count[t] = (uint32_t)whole + (u01(u.v[0]) < lam - whole ? 1u : 0u);
    }
    return STRATA_OK;
}

static strata_status fill_range(void *user, size_t begin, size_t end) {
    gen_job *j = user;
    const float *P = j->m->P;
    for (size_t t = begin; t < end; t++) {
        uint32_t n = j->count[t];
        if (!n) continue;
        uint32_t c[3];
        canonical(j->m, t, c);
        double d0 = corner_density(j->r, c[0]), d1 = corner_density(j->r, c[1]), d2 = corner_density(j->r, c[2]);
        double dmax = fmax(d0, fmax(d1, d2));
        cand *o = j->out + j->offset[t];
        for (uint32_t k = 0; k < n; k++) {
            strata_rng_out u = strata_philox(j->seed, j->m->key[t], 1 + 2 * (uint64_t)k);
            strata_rng_out w = strata_philox(j->seed, j->m->key[t], 2 + 2 * (uint64_t)k);
            double s = sqrt(u01(u.v[0])), r2 = u01(u.v[1]);
            double b1 = s * (1 - r2), b2 = s * r2, b0 = 1 - b1 - b2;
            double d = b0 * d0 + b1 * d1 + b2 * d2;
            cand *x = o + k;
            for (int a = 0; a < 3; a++)
                x->p[a] = (float)(b0 * P[3 * (size_t)c[0] + a] + b1 * P[3 * (size_t)c[1] + a] + b2 * P[3 * (size_t)c[2] + a]);
            x->b1 = (float)b1; x->b2 = (float)b2;
            x->tri = (uint32_t)t; x->j = k; x->key = j->m->key[t];
            x->keep = u01(u.v[2]) * dmax < d;
            x->prio = ((uint64_t)u.v[3] << 32) | w.v[0];
        }
    }
    return STRATA_OK;
}

/* the survivors of every rule, in output order */
typedef struct placed {
    cand c;
    int rule;
} placed;

typedef struct attr_job {
    const prep *m;
    const strata_scatter_rule *rules;
    const uint64_t *seeds;
    const placed *pl;
    float *P, *N, *up, *roll, *orient, *scale;
    int32_t *asset, *rule, *id;
} attr_job;

static void interp_normal(const prep *m, const cand *x, double n[3]) {
    uint32_t c[3];
    canonical(m, x->tri, c);
    double b[3] = {1.0 - x->b1 - x->b2, x->b1, x->b2};
    n[0] = n[1] = n[2] = 0;
    for (int k = 0; k < 3; k++)
        for (int a = 0; a < 3; a++) n[a] += b[k] * m->N[3 * (size_t)c[k] + a];
    double l = sqrt(n[0] * n[0] + n[1] * n[1] + n[2] * n[2]);
    if (l > 1e-12) { for (int a = 0; a < 3; a++) n[a] /= l; return; }
    /* opposing corner normals: the face normal of the triangle as stored */
    const uint32_t *t = m->tri + 3 * (size_t)x->tri;
    double u[3], v[3];
    for (int a = 0; a < 3; a++) {
        u[a] = (double)m->P[3 * (size_t)t[1] + a] - m->P[3 * (size_t)t[0] + a];
        v[a] = (double)m->P[3 * (size_t)t[2] + a] - m->P[3 * (size_t)t[0] + a];
    }
    cross3(u, v, n);
    normalize3(n);
    if (!(n[0] * n[0] + n[1] * n[1] + n[2] * n[2] > 0.5)) { n[0] = 0; n[1] = 1; n[2] = 0; }
}

static strata_status attr_range(void *user, size_t begin, size_t end) {
    attr_job *j = user;
    for (size_t i = begin; i < end; i++) {
        const placed *q = j->pl + i;
        const strata_scatter_rule *r = j->rules + q->rule;
        strata_rng_out w = strata_philox(j->seeds[q->rule], q->c.key, 2 + 2 * (uint64_t)q->c.j);
        double n[3], up[3];
        interp_normal(j->m, &q->c, n);
        blend_up(n, r->align, up);
        double roll = r->roll_mode == STRATA_ROLL_FIXED ? r->roll_deg : 360.0 * u01(w.v[2]);
        double sc = r->scale_min + (r->scale_max - r->scale_min) * u01(w.v[1]);
        memcpy(j->P + 3 * i, q->c.p, 12);
        for (int a = 0; a < 3; a++) { j->N[3 * i + a] = (float)n[a]; j->up[3 * i + a] = (float)up[a]; }
        j->roll[i] = (float)roll;
        j->scale[i] = (float)sc;
        orient_of(up, roll, j->orient + 4 * i);
        j->asset[i] = r->assets[pick_weighted(r->weights, r->nassets, w.v[3])];
        j->rule[i] = q->rule;
        j->id[i] = (int32_t)i;
    }
    return STRATA_OK;
}

/* Copies the `keep` attributes of the mesh onto the instances. */
static strata_status copy_kept(strata_context *ctx, const strata_geo *tm, const prep *m, const placed *pl, size_t n,
                               const char *const *keep, strata_geo *pts) {
    for (size_t k = 0; keep && keep[k]; k++) {
        const char *name = keep[k];
        const strata_attr *a = strata_geo_find(tm, STRATA_POINT, name);
        if (!a) a = strata_geo_find(tm, STRATA_VERTEX, name);
        if (!a) a = strata_geo_find(tm, STRATA_FACE, name);
        if (!a) return strata_fail(ctx, STRATA_ERR_INVALID, "S.scatter: keep: the mesh has no point, vertex or face attribute '%s'", name);
        if (strata_geo_find(pts, STRATA_POINT, name))
            return strata_fail(ctx, STRATA_ERR_INVALID, "S.scatter: keep: '%s' is one of the instances' own attributes", name);
        void *dst = strata_geo_add(ctx, pts, STRATA_POINT, name, a->type, a->components);
        if (!dst) return strata_last_status(ctx);
        const int nc = a->components;
        for (size_t i = 0; i < n; i++) {
            const cand *x = &pl[i].c;
            uint32_t c[3];
            canonical(m, x->tri, c);
            double b[3] = {1.0 - x->b1 - x->b2, x->b1, x->b2};
            size_t src[3];
            if (a->cls == STRATA_POINT) { for (int q = 0; q < 3; q++) src[q] = c[q]; }
            else if (a->cls == STRATA_VERTEX) {
                /* the corner of the triangle holding each canonical point */
                for (int q = 0; q < 3; q++) {
                    src[q] = 3 * (size_t)x->tri;
                    for (int e = 0; e < 3; e++) if (m->tri[3 * (size_t)x->tri + e] == c[q]) src[q] = 3 * (size_t)x->tri + e;
                }
            } else { src[0] = src[1] = src[2] = x->tri; }
            int nearest = b[0] >= b[1] && b[0] >= b[2] ? 0 : b[1] >= b[2] ? 1 : 2;
            for (int e = 0; e < nc; e++) {
                if (a->type == STRATA_FLOAT) {
                    const float *s = a->data->data;
                    double v = a->cls == STRATA_FACE ? s[src[0] * nc + e]
                                                     : b[0] * s[src[0] * nc + e] + b[1] * s[src[1] * nc + e] + b[2] * s[src[2] * nc + e];
                    ((float *)dst)[i * nc + e] = (float)v;
                } else {
                    const int32_t *s = a->data->data;
                    ((int32_t *)dst)[i * nc + e] = s[src[nearest] * nc + e];
                }
            }
        }
    }
    return STRATA_OK;
}

/* Adds the int detail attributes "<prefix>:<name>" = index. */
static strata_status name_table(strata_context *ctx, strata_geo *g, const char *prefix, const char *const *names, int n) {
    for (int i = 0; i < n; i++) {
        char an[STRATA_ATTR_NAME_MAX];
        int len = snprintf(an, sizeof an, "%s:%s", prefix, names[i]);
        if (len < 0 || len >= (int)sizeof an)
            return strata_fail(ctx, STRATA_ERR_INVALID, "S.scatter: the %s name '%s' is too long (at most %d characters)", prefix,
                               names[i], (int)(sizeof an - strlen(prefix) - 2));
        if (strata_geo_find(g, STRATA_DETAIL, an))
            return strata_fail(ctx, STRATA_ERR_INVALID, "S.scatter: the %s name '%s' is given twice", prefix, names[i]);
        int32_t *v = strata_geo_add(ctx, g, STRATA_DETAIL, an, STRATA_INT, 1);
        if (!v) return strata_last_status(ctx);
        *v = i;
    }
    return STRATA_OK;
}

typedef struct out_attrs {
    float *P, *N, *up, *roll, *orient, *scale;
    int32_t *asset, *rule, *id;
} out_attrs;

static strata_status instance_attrs(strata_context *ctx, strata_geo *g, out_attrs *o) {
    o->P = strata_geo_P_write(g);
    if (!o->P && g->npoints) return strata_fail(ctx, STRATA_ERR_NOMEM, "S.scatter: out of memory");
    if (!(o->N = strata_geo_add(ctx, g, STRATA_POINT, "N", STRATA_FLOAT, 3)) ||
        !(o->up = strata_geo_add(ctx, g, STRATA_POINT, "up", STRATA_FLOAT, 3)) ||
        !(o->roll = strata_geo_add(ctx, g, STRATA_POINT, "roll", STRATA_FLOAT, 1)) ||
        !(o->orient = strata_geo_add(ctx, g, STRATA_POINT, "orient", STRATA_FLOAT, 4)) ||
        !(o->scale = strata_geo_add(ctx, g, STRATA_POINT, "scale", STRATA_FLOAT, 1)) ||
        !(o->asset = strata_geo_add(ctx, g, STRATA_POINT, "asset", STRATA_INT, 1)) ||
        !(o->rule = strata_geo_add(ctx, g, STRATA_POINT, "rule", STRATA_INT, 1)) ||
        !(o->id = strata_geo_add(ctx, g, STRATA_POINT, "id", STRATA_INT, 1)))
        return strata_last_status(ctx);
    return STRATA_OK;
}

strata_status strata_scatter(strata_context *ctx, const strata_geo *mesh, const strata_scatter_rule *rules,
                             int nrules, const char *const *asset_names, int nasset_names,
                             const char *const *keep, double max_instances, strata_geo **out,
                             strata_scatter_stats *stats) {
    *out = NULL;
    if (!mesh || mesh->kind != STRATA_MESH) return strata_fail(ctx, STRATA_ERR_INVALID, "S.scatter: the surface must be a mesh");
    if (nrules < 1) return strata_fail(ctx, STRATA_ERR_INVALID, "S.scatter: give at least one rule");
    for (int r = 0; r < nrules; r++) {
        const strata_scatter_rule *x = rules + r;
        if (!(x->radius >= 0) || !isfinite(x->radius))
            return strata_fail(ctx, STRATA_ERR_INVALID, "S.scatter: rule '%s': radius must be >= 0", x->name);
        if (x->nassets < 1) return strata_fail(ctx, STRATA_ERR_INVALID, "S.scatter: rule '%s': no asset", x->name);
        for (int k = 0; k < x->nassets; k++)
            if (x->assets[k] < 0 || x->assets[k] >= nasset_names || !(x->weights[k] > 0) || !isfinite(x->weights[k]))
                return strata_fail(ctx, STRATA_ERR_INVALID, "S.scatter: rule '%s': asset %d has a bad index or weight", x->name, k + 1);
        if (!x->density && !(x->density_const >= 0 && isfinite(x->density_const)))
            return strata_fail(ctx, STRATA_ERR_INVALID, "S.scatter: rule '%s': density must be >= 0", x->name);
        for (size_t p = 0; x->density && p < mesh->npoints; p++)
            if (!isfinite(x->density[p]))
                return strata_fail(ctx, STRATA_ERR_INVALID,
                                   "S.scatter: rule '%s': the mask is %s at point %zu (the mask, its ramp or the density "
                                   "gives no number there)", x->name, isnan(x->density[p]) ? "NaN" : "infinite", p + 1);
    }
    strata_status s = STRATA_OK;
    strata_geo *tm = NULL, *pts = NULL;
    prep m;
    memset(&m, 0, sizeof m);
    uint32_t *count = NULL;
    double *expected = NULL, *area = NULL;
    size_t *offset = NULL;
    cand *cands = NULL;
    kv *pairs = NULL, *tmp = NULL;
    placed *pl = NULL;
    size_t npl = 0, cap_pl = 0;
    uint64_t *seeds = NULL;
    hgrid *grids = NULL; /* per rule: its instances, for later rules' avoid */
    float **pos = NULL;  /* per rule: its instances' positions (the grids point into them) */

    if ((s = strata_geo_triangulate(ctx, mesh, &tm))) goto done;
    const strata_attr *na = strata_geo_find(tm, STRATA_POINT, "N");
    if ((!na || na->components != 3 || na->type != STRATA_FLOAT) && (s = strata_geo_compute_normals(ctx, tm))) goto done;
    m.P = strata_geo_P(tm);
    m.N = strata_geo_find(tm, STRATA_POINT, "N")->data->data;
    m.tri = strata_geo_corners(tm);
    m.ntris = tm->nfaces;
    m.npoints = tm->npoints;
    if ((s = strata_check_memory(ctx, "S.scatter: triangle keys", (double)m.ntris * 41.0, NULL))) goto done;
    m.key = strata_malloc((m.ntris ? m.ntris : 1) * sizeof(uint64_t));
    m.perm = strata_malloc(m.ntris ? m.ntris : 1);
    count = strata_malloc((m.ntris ? m.ntris : 1) * sizeof(uint32_t));
    expected = strata_malloc((m.ntris ? m.ntris : 1) * sizeof(double));
    area = strata_malloc((m.ntris ? m.ntris : 1) * sizeof(double));
    offset = strata_malloc((m.ntris + 1) * sizeof(size_t));
    seeds = strata_malloc((size_t)nrules * sizeof(uint64_t));
    grids = strata_malloc((size_t)nrules * sizeof(hgrid));
    pos = strata_calloc((size_t)nrules, sizeof *pos);
    if (!m.key || !m.perm || !count || !expected || !area || !offset || !seeds || !grids || !pos) {
        s = strata_fail(ctx, STRATA_ERR_NOMEM, "S.scatter: out of memory");
        goto done;
    }
    memset(grids, 0, (size_t)nrules * sizeof(hgrid));
    key_job kj = {&m};
    if ((s = strata_parallel_for(ctx, m.ntris, SCATTER_GRAIN, key_range, &kj))) goto done;

    for (int r = 0; r < nrules; r++) {
        const strata_scatter_rule *R = rules + r;
        strata_hasher h;
        strata_hash_init(&h, R->seed);
        strata_hash_str(&h, R->name);
        seeds[r] = strata_hash_final(&h);
        gen_job gj = {&m, R, seeds[r], count, expected, area, offset, NULL};
        if ((s = strata_parallel_for(ctx, m.ntris, SCATTER_GRAIN, count_range, &gj))) goto done;
        double total_expected = 0, total_area = 0, ncand = 0;
        for (size_t t = 0; t < m.ntris; t++) { total_expected += expected[t]; total_area += area[t]; ncand += count[t]; }
        if (ncand > max_instances) {
            s = strata_fail(ctx, STRATA_ERR_LIMIT,
                            "S.scatter: rule '%s' would draw about %.0f candidates (%.0f m^2 at up to its density), more than "
                            "max_instances = %.0f; lower its density or raise max_instances",
                            R->name, ncand, total_area, max_instances);
            goto done;
        }
        if ((s = strata_check_memory(ctx, "S.scatter: candidates", ncand * CANDIDATE_BYTES + (double)npl * sizeof(placed),
                                     "lower the rule's density"))) goto done;
        size_t nc = (size_t)ncand;
        offset[0] = 0;
        for (size_t t = 0; t < m.ntris; t++) offset[t + 1] = offset[t] + count[t];
        strata_free(cands); strata_free(pairs); strata_free(tmp);
        cands = strata_malloc((nc ? nc : 1) * sizeof(cand));
        pairs = strata_malloc((nc ? nc : 1) * sizeof(kv));
        tmp = strata_malloc((nc ? nc : 1) * sizeof(kv));
        if (!cands || !pairs || !tmp) { s = strata_fail(ctx, STRATA_ERR_NOMEM, "S.scatter: out of memory for %zu candidates", nc); goto done; }
        gj.out = cands;
        if ((s = strata_parallel_for(ctx, m.ntris, SCATTER_GRAIN, fill_range, &gj))) goto done;
        size_t kept = 0;
        for (size_t i = 0; i < nc; i++)
            if (cands[i].keep) { pairs[kept].k = cands[i].prio; pairs[kept].v = (uint32_t)i; pairs[kept].pad = 0; kept++; }
        if (kept) radix_sort(pairs, tmp, kept);
        /* greedy acceptance; the accepted positions go into a scratch array the grid points into */
        float *mine = pos[r] = strata_malloc((kept ? kept : 1) * 3 * sizeof(float));
        uint32_t *mine_idx = strata_malloc((kept ? kept : 1) * sizeof(uint32_t));
        hgrid own;
        memset(&own, 0, sizeof own);
        if (!mine || !mine_idx || (R->radius > 0 && hgrid_init(&own, 2 * R->radius, kept, mine))) {
            strata_free(mine_idx);
            s = strata_fail(ctx, STRATA_ERR_NOMEM, "S.scatter: out of memory");
            goto done;
        }
        size_t nmine = 0, rm_radius = 0, rm_avoid = 0;
        for (size_t i = 0; i < kept; i++) {
            if ((i & 0xffff) == 0xffff && (s = strata_check_stop(ctx, "scatter"))) break;
            const cand *x = cands + pairs[i].v;
            int blocked = 0;
            for (int k = 0; k < r && !blocked; k++)
                if (R->avoid && R->avoid[k] > 0 && hgrid_near(&grids[k], x->p, R->avoid[k])) blocked = 1;
            if (blocked) { rm_avoid++; continue; }
            if (R->radius > 0 && hgrid_near(&own, x->p, R->radius)) { rm_radius++; continue; }
            memcpy(mine + 3 * nmine, x->p, 12);
            mine_idx[nmine] = pairs[i].v;
            if (R->radius > 0 && hgrid_insert(&own, (uint32_t)nmine)) {
                s = strata_fail(ctx, STRATA_ERR_NOMEM, "S.scatter: out of memory");
                break;
            }
            nmine++;
        }
        hgrid_free(&own);
        if (s) { strata_free(mine_idx); goto done; }
        /* the rule's grid for the later rules' avoid: cell = the largest distance they ask */
        double cell = 0;
        for (int q = r + 1; q < nrules; q++) if (rules[q].avoid && rules[q].avoid[r] > cell) cell = rules[q].avoid[r];
        if (cell > 0) {
            int failed = hgrid_init(&grids[r], 2 * cell, nmine, mine);
            for (size_t i = 0; i < nmine && !failed; i++) failed = hgrid_insert(&grids[r], (uint32_t)i);
            if (failed) {
                strata_free(mine_idx);
                s = strata_fail(ctx, STRATA_ERR_NOMEM, "S.scatter: out of memory");
                goto done;
            }
        }
        if (npl + nmine > cap_pl) {
            size_t nc2 = cap_pl ? cap_pl : 1024;
            while (nc2 < npl + nmine) nc2 *= 2;
            placed *np = strata_realloc(pl, nc2 * sizeof(placed));
            if (!np) { strata_free(mine_idx); s = strata_fail(ctx, STRATA_ERR_NOMEM, "S.scatter: out of memory"); goto done; }
            pl = np; cap_pl = nc2;
        }
        for (size_t i = 0; i < nmine; i++) { pl[npl].c = cands[mine_idx[i]]; pl[npl].rule = r; npl++; }
        strata_free(mine_idx);
        if (stats) {
            stats[r].area = total_area;
            stats[r].expected = total_expected;
            stats[r].candidates = kept;
            stats[r].removed_radius = rm_radius;
            stats[r].removed_avoid = rm_avoid;
            stats[r].placed = nmine;
        }
    }

    if ((s = strata_check_memory(ctx, "S.scatter: instances", (double)npl * 96.0, NULL))) goto done;
    pts = strata_geo_new(STRATA_POINTS, npl);
    if (!pts) { s = strata_fail(ctx, STRATA_ERR_NOMEM, "S.scatter: out of memory for %zu instances", npl); goto done; }
    out_attrs oa;
    if ((s = instance_attrs(ctx, pts, &oa))) goto done;
    attr_job aj = {&m, rules, seeds, pl, oa.P, oa.N, oa.up, oa.roll, oa.orient, oa.scale, oa.asset, oa.rule, oa.id};
    if ((s = strata_parallel_for(ctx, npl, SCATTER_GRAIN, attr_range, &aj))) goto done;
    if ((s = copy_kept(ctx, tm, &m, pl, npl, keep, pts))) goto done;
    if ((s = name_table(ctx, pts, "asset", asset_names, nasset_names))) goto done;
    {
        const char *rn[256];
        if (nrules > 256) { s = strata_fail(ctx, STRATA_ERR_INVALID, "S.scatter: at most 256 rules"); goto done; }
        for (int r = 0; r < nrules; r++) rn[r] = rules[r].name;
        if ((s = name_table(ctx, pts, "rule", rn, nrules))) goto done;
    }
    *out = pts;
    pts = NULL;
done:
    if (grids) {
        for (int r = 0; r < nrules; r++) hgrid_free(&grids[r]);
        strata_free(grids);
    }
    if (pos) {
        for (int r = 0; r < nrules; r++) strata_free(pos[r]);
        strata_free(pos);
    }
    strata_free(seeds);
    strata_free(pl);
    strata_free(cands); strata_free(pairs); strata_free(tmp);
    strata_free(offset); strata_free(area); strata_free(expected); strata_free(count);
    strata_free(m.key); strata_free(m.perm);
    strata_geo_release(tm);
    strata_geo_release(pts);
    return s;
}

/* ---- placement along a curve ---- */
/* Quaternion of the rotation matrix with columns x, y, z (Shepperd's method). */
static void quat_from_basis(const double x[3], const double y[3], const double z[3], double q[4]) {
    double m00 = x[0], m11 = y[1], m22 = z[2], tr = m00 + m11 + m22;
    if (tr > 0) {
        double s = sqrt(tr + 1.0) * 2;
        q[3] = 0.25 * s; q[0] = (y[2] - z[1]) / s; q[1] = (z[0] - x[2]) / s; q[2] = (x[1] - y[0]) / s;
    } else if (m00 > m11 && m00 > m22) {
        double s = sqrt(1.0 + m00 - m11 - m22) * 2;
        q[3] = (y[2] - z[1]) / s; q[0] = 0.25 * s; q[1] = (y[0] + x[1]) / s; q[2] = (z[0] + x[2]) / s;
    } else if (m11 > m22) {
        double s = sqrt(1.0 + m11 - m00 - m22) * 2;
        q[3] = (z[0] - x[2]) / s; q[0] = (y[0] + x[1]) / s; q[1] = 0.25 * s; q[2] = (z[1] + y[2]) / s;
    } else {
        double s = sqrt(1.0 + m22 - m00 - m11) * 2;
        q[3] = (x[1] - y[0]) / s; q[0] = (z[0] + x[2]) / s; q[1] = (z[1] + y[2]) / s; q[2] = 0.25 * s;
    }
    double l = sqrt(q[0] * q[0] + q[1] * q[1] + q[2] * q[2] + q[3] * q[3]);
    for (int k = 0; k < 4; k++) q[k] /= l;
}

strata_status strata_place_along(strata_context *ctx, const strata_geo *curve, const strata_place_opts *o,
                                 const char *rule_name, const char *const *asset_names, strata_geo **out) {
    *out = NULL;
    if (!curve || curve->kind != STRATA_CURVE) return strata_fail(ctx, STRATA_ERR_INVALID, "curve:place: give a curve");
    if (!(o->spacing > 0) || !isfinite(o->spacing)) return strata_fail(ctx, STRATA_ERR_INVALID, "curve:place: spacing must be > 0");
    if (o->nassets < 1) return strata_fail(ctx, STRATA_ERR_INVALID, "curve:place: no asset");
    strata_status s;
    strata_geo *rc = NULL, *pts = NULL;
    double *fr = NULL;
    if ((s = strata_curve_check(ctx, curve, "curve:place"))) return s;
    if ((s = strata_curve_resample(ctx, curve, o->spacing, &rc))) return s;
    size_t n = rc->npoints;
    if ((s = strata_check_memory(ctx, "curve:place: instances", (double)n * 168.0, NULL))) goto done;
    fr = strata_malloc(9 * n * sizeof(double));
    if (!fr) { s = strata_fail(ctx, STRATA_ERR_NOMEM, "curve:place: out of memory"); goto done; }
    if ((s = strata_curve_frames(ctx, rc, fr))) goto done;
    pts = strata_geo_new(STRATA_POINTS, n);
    if (!pts) { s = strata_fail(ctx, STRATA_ERR_NOMEM, "curve:place: out of memory"); goto done; }
    out_attrs oa;
    if ((s = instance_attrs(ctx, pts, &oa))) goto done;
    const strata_attr *tilt = strata_geo_find(rc, STRATA_POINT, "tilt");
    const float *P = strata_geo_P(rc);
    uint64_t seed = o->seed ^ strata_rng_stream(rule_name);
    for (size_t i = 0; i < n; i++) {
        double T[3], U[3], Rt[3];
        memcpy(T, fr + 9 * i, sizeof T); memcpy(U, fr + 9 * i + 3, sizeof U); memcpy(Rt, fr + 9 * i + 6, sizeof Rt);
        if (tilt && tilt->type == STRATA_FLOAT && tilt->components == 1) {
            /* the sweep's tilt: positive lowers the right side (right-hand rule about T) */
            double a = ((const float *)tilt->data->data)[i] * PI_D / 180.0, c = cos(a), sn = sin(a), U2[3];
            for (int k = 0; k < 3; k++) U2[k] = c * U[k] + sn * Rt[k];
            memcpy(U, U2, sizeof U);
            cross3(T, U, Rt);
        }
        if (o->align_world) {
            double f[3] = {T[0], 0, T[2]};
            normalize3(f);
            if (!(f[0] * f[0] + f[2] * f[2] > 0.5)) { f[0] = 0; f[1] = 0; f[2] = 1; }
            memcpy(T, f, sizeof T);
            U[0] = 0; U[1] = 1; U[2] = 0;
            cross3(T, U, Rt);
        }
        /* asset axes: +Y = up, +Z = along the curve, +X = Y x Z = U x T */
        double X[3], q[4], qa[4], qi[4], qr[4];
        cross3(U, T, X);
        quat_from_basis(X, U, T, q);
        /* its yaw about the asset's up relative to the shortest arc, kept as the base roll
         * so that orient = q_align(up) * q_roll(roll) holds as for scattered instances */
        static const double Y[3] = {0, 1, 0};
        shortest_arc(Y, U, qa);
        qi[0] = -qa[0]; qi[1] = -qa[1]; qi[2] = -qa[2]; qi[3] = qa[3];
        qmul(qi, q, qr);
        double base = 2.0 * atan2(qr[1], qr[3]) * 180.0 / PI_D;
        strata_rng_out w = strata_philox(seed, 0, (uint64_t)i);
        double roll = base + (o->roll_mode == STRATA_ROLL_FIXED ? o->roll_deg : 360.0 * u01(w.v[2]));
        roll = fmod(roll, 360.0);
        if (roll < 0) roll += 360.0;
        for (int k = 0; k < 3; k++)
            oa.P[3 * i + k] = (float)(P[3 * i + k] + o->offset[0] * Rt[k] + o->offset[1] * U[k] + o->offset[2] * T[k]);
        for (int k = 0; k < 3; k++) { oa.N[3 * i + k] = (float)U[k]; oa.up[3 * i + k] = (float)U[k]; }
        oa.roll[i] = (float)roll;
        orient_of(U, roll, oa.orient + 4 * i);
        oa.scale[i] = (float)(o->scale_min + (o->scale_max - o->scale_min) * u01(w.v[1]));
        oa.asset[i] = pick_weighted(o->weights, o->nassets, w.v[3]);
        oa.rule[i] = 0;
        oa.id[i] = (int32_t)i;
    }
    if ((s = name_table(ctx, pts, "asset", asset_names, o->nassets))) goto done;
    if ((s = name_table(ctx, pts, "rule", &rule_name, 1))) goto done;
    *out = pts;
    pts = NULL;
done:
    strata_free(fr);
    strata_geo_release(rc);
    strata_geo_release(pts);
    return s;
}

strata_status strata_scatter_orient(strata_context *ctx, strata_geo *points) {
    const strata_attr *up = strata_geo_find(points, STRATA_POINT, "up");
    const strata_attr *roll = strata_geo_find(points, STRATA_POINT, "roll");
    if (!up || up->type != STRATA_FLOAT || up->components != 3 || !roll || roll->type != STRATA_FLOAT || roll->components != 1)
        return strata_fail(ctx, STRATA_ERR_INVALID, "orient: the points need float attributes up (x3) and roll (x1)");
    const float *u = up->data->data, *r = roll->data->data;
    float *q = strata_geo_add(ctx, points, STRATA_POINT, "orient", STRATA_FLOAT, 4);
    if (!q) return strata_last_status(ctx);
    for (size_t i = 0; i < points->npoints; i++) {
        double v[3] = {u[3 * i], u[3 * i + 1], u[3 * i + 2]};
        normalize3(v);
        if (!(v[0] * v[0] + v[1] * v[1] + v[2] * v[2] > 0.5)) { v[0] = 0; v[1] = 1; v[2] = 0; }
        if (!isfinite(r[i])) return strata_fail(ctx, STRATA_ERR_INVALID, "orient: roll of instance %zu is not finite", i + 1);
        orient_of(v, r[i], q + 4 * i);
    }
    return STRATA_OK;
}

strata_status strata_instances_resolve(strata_context *ctx, const strata_geo *points, const strata_asset_spec *specs,
                                       int nspecs, uint64_t seed, float *q, float *pos, float *scale_out) {
    const strata_attr *up = strata_geo_find(points, STRATA_POINT, "up");
    const strata_attr *roll = strata_geo_find(points, STRATA_POINT, "roll");
    const strata_attr *sc = strata_geo_find(points, STRATA_POINT, "scale");
    const strata_attr *as = strata_geo_find(points, STRATA_POINT, "asset");
    if (!up || up->type != STRATA_FLOAT || up->components != 3 || !roll || roll->type != STRATA_FLOAT ||
        roll->components != 1 || !as || as->type != STRATA_INT || as->components != 1)
        return strata_fail(ctx, STRATA_ERR_INVALID,
                           "instances: the points need up (float x3), roll (float x1) and asset (int x1), as S.scatter makes them");
    if (sc && (sc->type != STRATA_FLOAT || sc->components != 1)) sc = NULL;
    const float *P = strata_geo_P(points), *U = up->data->data, *Rl = roll->data->data;
    const int32_t *A = as->data->data;
    for (size_t i = 0; i < points->npoints; i++) {
        int a = A[i];
        if (a < 0 || a >= nspecs)
            return strata_fail(ctx, STRATA_ERR_INVALID, "instances: instance %zu has asset %d, which the asset table does not have", i, a);
        const strata_asset_spec *x = specs + a;
        double t[3] = {U[3 * i], U[3 * i + 1], U[3 * i + 2]};
        normalize3(t);
        if (!(t[0] * t[0] + t[1] * t[1] + t[2] * t[2] > 0.5)) { t[0] = 0; t[1] = 1; t[2] = 0; }
        if (!isfinite(Rl[i])) return strata_fail(ctx, STRATA_ERR_INVALID, "instances: roll of instance %zu is not finite", i);
        double qa[4], qr[4], qar[4], qf[4], h = 0.5 * Rl[i] * PI_D / 180.0, sh = sin(h);
        shortest_arc(x->up, t, qa);
        qr[0] = x->up[0] * sh; qr[1] = x->up[1] * sh; qr[2] = x->up[2] * sh; qr[3] = cos(h);
        qmul(qa, qr, qar);
        qmul(qar, x->offset, qf);
        double l = sqrt(qf[0] * qf[0] + qf[1] * qf[1] + qf[2] * qf[2] + qf[3] * qf[3]);
        for (int k = 0; k < 4; k++) q[4 * i + k] = (float)(qf[k] / l);
        for (int k = 0; k < 3; k++) pos[3 * i + k] = (float)(P[3 * i + k] + x->pivot * t[k]);
        double s0 = sc ? ((const float *)sc->data->data)[i] : 1.0, u = 0;
        if (x->scale_max != x->scale_min) {
            uint64_t key = strata_hash_bytes(P + 3 * i, 12, seed);
            u = u01(strata_philox(seed, key, (uint64_t)a).v[0]);
        }
        scale_out[i] = (float)(s0 * (x->scale_min + (x->scale_max - x->scale_min) * u));
    }
    return STRATA_OK;
}

/* ---- proxies ---- */
typedef struct shape { int np, nt; double p[32][3]; int t[64][3]; } shape;

static void make_shape(strata_proxy_shape kind, double w, double h, double d, shape *s) {
    memset(s, 0, sizeof *s);
    double r = 0.5 * w, rz = d > 0 ? 0.5 * d : r;
    if (kind == STRATA_PROXY_CONE) { /* 8 sides, apex up, base at y = 0 */
        for (int k = 0; k < 8; k++) {
            double a = 2 * PI_D * k / 8;
            s->p[k][0] = r * cos(a); s->p[k][1] = 0; s->p[k][2] = r * sin(a);
        }
        s->p[8][1] = h; s->p[9][1] = 0;
        s->np = 10;
        for (int k = 0; k < 8; k++) {
            int a = k, b = (k + 1) % 8;
            s->t[s->nt][0] = a; s->t[s->nt][1] = 8; s->t[s->nt][2] = b; s->nt++;
            s->t[s->nt][0] = a; s->t[s->nt][1] = b; s->t[s->nt][2] = 9; s->nt++;
        }
    } else if (kind == STRATA_PROXY_SPHERE) { /* a 6 x 4 latitude-longitude ellipsoid standing on y = 0 */
        int lon = 6, lat = 4;
        s->p[0][1] = 0; s->p[1][1] = h;
        s->np = 2;
        for (int i = 1; i < lat; i++) {
            double th = PI_D * i / lat;
            for (int k = 0; k < lon; k++) {
                double a = 2 * PI_D * k / lon;
                s->p[s->np][0] = r * sin(th) * cos(a);
                s->p[s->np][1] = 0.5 * h * (1 - cos(th));
                s->p[s->np][2] = rz * sin(th) * sin(a);
                s->np++;
            }
        }
        for (int k = 0; k < lon; k++) {
            int a = 2 + k, b = 2 + (k + 1) % lon;
            s->t[s->nt][0] = 0; s->t[s->nt][1] = a; s->t[s->nt][2] = b; s->nt++;
            for (int i = 0; i < lat - 2; i++) {
                int a0 = 2 + i * lon + k, b0 = 2 + i * lon + (k + 1) % lon, a1 = a0 + lon, b1 = b0 + lon;
                s->t[s->nt][0] = a0; s->t[s->nt][1] = a1; s->t[s->nt][2] = b1; s->nt++;
                s->t[s->nt][0] = a0; s->t[s->nt][1] = b1; s->t[s->nt][2] = b0; s->nt++;
            }
            int a2 = 2 + (lat - 2) * lon + k, b2 = 2 + (lat - 2) * lon + (k + 1) % lon;
            s->t[s->nt][0] = a2; s->t[s->nt][1] = 1; s->t[s->nt][2] = b2; s->nt++;
        }
    } else { /* a box w x h x w on y = 0: 24 points so faces shade flat */
        static const int f[6][4][3] = {
            {{1, 0, 0}, {1, 1, 0}, {1, 1, 1}, {1, 0, 1}}, {{0, 0, 1}, {0, 1, 1}, {0, 1, 0}, {0, 0, 0}},
            {{0, 1, 0}, {0, 1, 1}, {1, 1, 1}, {1, 1, 0}}, {{0, 0, 0}, {1, 0, 0}, {1, 0, 1}, {0, 0, 1}},
            {{0, 0, 1}, {1, 0, 1}, {1, 1, 1}, {0, 1, 1}}, {{1, 0, 0}, {0, 0, 0}, {0, 1, 0}, {1, 1, 0}}};
        for (int q = 0; q < 6; q++) {
            for (int c = 0; c < 4; c++) {
                s->p[s->np + c][0] = (f[q][c][0] - 0.5) * w;
                s->p[s->np + c][1] = f[q][c][1] * h;
                s->p[s->np + c][2] = (f[q][c][2] - 0.5) * 2 * rz;
            }
            s->t[s->nt][0] = s->np; s->t[s->nt][1] = s->np + 1; s->t[s->nt][2] = s->np + 2; s->nt++;
            s->t[s->nt][0] = s->np; s->t[s->nt][1] = s->np + 2; s->t[s->nt][2] = s->np + 3; s->nt++;
            s->np += 4;
        }
    }
}

strata_status strata_scatter_proxies(strata_context *ctx, const strata_geo *points, const strata_proxy_style *styles,
                                     int nstyles, strata_geo **out) {
    *out = NULL;
    if (nstyles < 1) return strata_fail(ctx, STRATA_ERR_INVALID, "points:proxies: give at least one style");
    const size_t n = points->npoints;
    const float *P = strata_geo_P(points);
    const strata_attr *oq = strata_geo_find(points, STRATA_POINT, "orient");
    const strata_attr *sc = strata_geo_find(points, STRATA_POINT, "scale");
    const strata_attr *as = strata_geo_find(points, STRATA_POINT, "asset");
    if (oq && (oq->type != STRATA_FLOAT || oq->components != 4)) oq = NULL;
    if (sc && (sc->type != STRATA_FLOAT || sc->components != 1)) sc = NULL;
    if (as && (as->type != STRATA_INT || as->components != 1)) as = NULL;
    shape *sh = strata_malloc((size_t)nstyles * sizeof(shape));
    if (!sh) return strata_fail(ctx, STRATA_ERR_NOMEM, "points:proxies: out of memory");
    size_t np = 0, nt = 0;
    for (int k = 0; k < nstyles; k++) make_shape(styles[k].shape, styles[k].width, styles[k].height, styles[k].depth, &sh[k]);
    for (size_t i = 0; i < n; i++) {
        int a = as ? ((const int32_t *)as->data->data)[i] : 0;
        if (a < 0 || a >= nstyles) a = 0;
        np += (size_t)sh[a].np; nt += (size_t)sh[a].nt;
    }
    strata_status s = strata_check_memory(ctx, "proxies", (double)np * 24.0 + (double)nt * 16.0, "preview fewer instances");
    if (s) { strata_free(sh); return s; }
    if (np > UINT32_MAX) { strata_free(sh); return strata_fail(ctx, STRATA_ERR_LIMIT, "points:proxies: %zu points is too many", np); }
    float *V = strata_malloc((np ? np : 1) * 3 * sizeof(float));
    float *C = strata_malloc((np ? np : 1) * 3 * sizeof(float));
    uint32_t *T = strata_malloc((nt ? nt : 1) * 3 * sizeof(uint32_t));
    strata_geo *g = NULL;
    if (!V || !C || !T) { s = strata_fail(ctx, STRATA_ERR_NOMEM, "points:proxies: out of memory"); goto done; }
    size_t vp = 0, tp = 0;
    for (size_t i = 0; i < n; i++) {
        int a = as ? ((const int32_t *)as->data->data)[i] : 0;
        if (a < 0 || a >= nstyles) a = 0;
        double q[4] = {0, 0, 0, 1};
        if (oq) for (int k = 0; k < 4; k++) q[k] = ((const float *)oq->data->data)[4 * i + k];
        double l = sqrt(q[0] * q[0] + q[1] * q[1] + q[2] * q[2] + q[3] * q[3]);
        if (l > 0) for (int k = 0; k < 4; k++) q[k] /= l; else { q[0] = q[1] = q[2] = 0; q[3] = 1; }
        double scale = sc ? ((const float *)sc->data->data)[i] : 1.0;
        const shape *x = &sh[a];
        for (int t = 0; t < x->nt; t++)
            for (int c = 0; c < 3; c++) T[3 * (tp + t) + c] = (uint32_t)(vp + x->t[t][c]);
        for (int p = 0; p < x->np; p++) {
            double v[3] = {x->p[p][0] * scale, x->p[p][1] * scale, x->p[p][2] * scale}, w[3];
            qrot(q, v, w);
            for (int k = 0; k < 3; k++) {
                V[3 * (vp + p) + k] = (float)(P[3 * i + k] + w[k]);
                C[3 * (vp + p) + k] = styles[a].colour[k];
            }
        }
        vp += (size_t)x->np; tp += (size_t)x->nt;
    }
    if ((s = strata_mesh_from_triangles(ctx, V, np, T, nt, &g))) goto done;
    float *cd = strata_geo_add(ctx, g, STRATA_POINT, "Cd", STRATA_FLOAT, 3);
    if (!cd) { s = strata_last_status(ctx); goto done; }
    memcpy(cd, C, np * 3 * sizeof(float));
    *out = g;
    g = NULL;
done:
    strata_free(sh); strata_free(V); strata_free(C); strata_free(T);
    strata_geo_release(g);
    return s;
}

strata_status strata_proxy_mesh(strata_context *ctx, const strata_proxy_style *style, const double up[3], strata_geo **out) {
    *out = NULL;
    strata_geo *one = strata_geo_new(STRATA_POINTS, 1);
    if (!one) return strata_fail(ctx, STRATA_ERR_NOMEM, "proxy: out of memory");
    float *q = strata_geo_add(ctx, one, STRATA_POINT, "orient", STRATA_FLOAT, 4);
    strata_status s = q ? STRATA_OK : strata_last_status(ctx);
    if (!s) {
        static const double Y[3] = {0, 1, 0};
        double qa[4];
        shortest_arc(Y, up, qa);
        for (int k = 0; k < 4; k++) q[k] = (float)qa[k];
        s = strata_scatter_proxies(ctx, one, style, 1, out);
    }
    strata_geo_release(one);
    return s;
}

/* ---- merging and filtering instance clouds ---- */
/* The index of `name` in the table "<prefix>:*" of g, or -1. */
static int table_lookup(const strata_geo *g, const char *prefix, int32_t index, const char **name) {
    size_t nl = strlen(prefix);
    for (size_t i = 0; i < g->nattrs; i++) {
        const strata_attr *a = &g->attrs[i];
        if (a->cls != STRATA_DETAIL || a->type != STRATA_INT || strncmp(a->name, prefix, nl) || a->name[nl] != ':') continue;
        if (((const int32_t *)a->data->data)[0] == index) { *name = a->name + nl + 1; return 1; }
    }
    return 0;
}

strata_status strata_points_merge(strata_context *ctx, const strata_geo *const *in, size_t n, strata_geo **out) {
    *out = NULL;
    if (n == 0) return strata_fail(ctx, STRATA_ERR_INVALID, "S.merge_instances: give at least one point cloud");
    size_t total = 0;
    for (size_t k = 0; k < n; k++) {
        if (!in[k] || in[k]->kind != STRATA_POINTS)
            return strata_fail(ctx, STRATA_ERR_INVALID, "S.merge_instances: input %zu is not a strata.Points", k + 1);
        total += in[k]->npoints;
    }
    if (total > UINT32_MAX) return strata_fail(ctx, STRATA_ERR_LIMIT, "S.merge_instances: %zu instances is too many", total);
    strata_status s = strata_check_memory(ctx, "S.merge_instances", (double)total * 120.0, NULL);
    if (s) return s;
    strata_geo *g = strata_geo_new(STRATA_POINTS, total);
    if (!g) return strata_fail(ctx, STRATA_ERR_NOMEM, "S.merge_instances: out of memory");
    /* the name tables: union, first appearance first */
    static const char *const tables[2] = {"asset", "rule"};
    const char *names[2][4096];
    int nnames[2] = {0, 0};
    for (size_t k = 0; k < n && !s; k++)
        for (int t = 0; t < 2 && !s; t++)
            for (int32_t idx = 0; idx < 4096; idx++) {
                const char *nm;
                if (!table_lookup(in[k], tables[t], idx, &nm)) break;
                int found = 0;
                for (int j = 0; j < nnames[t]; j++) found |= !strcmp(names[t][j], nm);
                if (!found) {
                    if (nnames[t] == 4096) { s = strata_fail(ctx, STRATA_ERR_LIMIT, "S.merge_instances: more than 4096 %s names", tables[t]); break; }
                    names[t][nnames[t]++] = nm;
                }
            }
    /* the point attributes every input has */
    const strata_geo *f = in[0];
    for (size_t i = 0; i < f->nattrs && !s; i++) {
        const strata_attr *a = &f->attrs[i];
        if (a->cls != STRATA_POINT) continue;
        int everywhere = 1;
        for (size_t k = 1; k < n && everywhere; k++) {
            const strata_attr *b = strata_geo_find(in[k], STRATA_POINT, a->name);
            everywhere = b && b->type == a->type && b->components == a->components;
        }
        if (!everywhere) continue;
        unsigned char *dst = strata_geo_add(ctx, g, STRATA_POINT, a->name, a->type, a->components);
        if (!dst) { s = strata_last_status(ctx); break; }
        size_t esz = 4 * (size_t)a->components, off = 0;
        int t = !strcmp(a->name, "asset") ? 0 : !strcmp(a->name, "rule") ? 1 : -1;
        for (size_t k = 0; k < n; k++) {
            const strata_attr *b = strata_geo_find(in[k], STRATA_POINT, a->name);
            memcpy(dst + off * esz, b->data->data, in[k]->npoints * esz);
            if (t >= 0 && a->type == STRATA_INT && a->components == 1) {
                int32_t *v = (int32_t *)dst + off;
                for (size_t i2 = 0; i2 < in[k]->npoints; i2++) {
                    const char *nm;
                    int32_t to = -1;
                    if (table_lookup(in[k], tables[t], v[i2], &nm))
                        for (int j = 0; j < nnames[t]; j++) if (!strcmp(names[t][j], nm)) to = j;
                    v[i2] = to;
                }
            } else if (!strcmp(a->name, "id") && a->type == STRATA_INT && a->components == 1) {
                int32_t *v = (int32_t *)dst + off;
                for (size_t i2 = 0; i2 < in[k]->npoints; i2++) v[i2] = (int32_t)(off + i2);
            }
            off += in[k]->npoints;
        }
    }
    for (int t = 0; t < 2 && !s; t++) s = name_table(ctx, g, tables[t], names[t], nnames[t]);
    if (s) { strata_geo_release(g); return s; }
    *out = g;
    return STRATA_OK;
}

strata_status strata_points_keep(strata_context *ctx, const strata_geo *p, const unsigned char *keep, strata_geo **out) {
    *out = NULL;
    size_t m = 0;
    for (size_t i = 0; i < p->npoints; i++) m += keep[i] != 0;
    strata_geo *g = strata_geo_new(STRATA_POINTS, m);
    if (!g) return strata_fail(ctx, STRATA_ERR_NOMEM, "points: out of memory");
    for (size_t i = 0; i < p->nattrs; i++) {
        const strata_attr *a = &p->attrs[i];
        if (a->cls == STRATA_DETAIL) {
            strata_buffer *b = strata_buffer_retain(a->data);
            strata_status s = strata_geo_set_buffer(ctx, g, STRATA_DETAIL, a->name, a->type, a->components, b);
            strata_buffer_release(b);
            if (s) { strata_geo_release(g); return s; }
            continue;
        }
        if (a->cls != STRATA_POINT) continue;
        unsigned char *dst = strata_geo_add(ctx, g, STRATA_POINT, a->name, a->type, a->components);
        if (!dst) { strata_geo_release(g); return strata_last_status(ctx); }
        size_t esz = 4 * (size_t)a->components, k = 0;
        for (size_t j = 0; j < p->npoints; j++)
            if (keep[j]) memcpy(dst + esz * k++, (const unsigned char *)a->data->data + esz * j, esz);
    }
    *out = g;
    return STRATA_OK;
}

