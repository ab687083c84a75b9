/* PLY reader/writer: ascii and binary round trips, determinism, type handling,
 * hostile headers and data. */
#define _POSIX_C_SOURCE 200809L
#include "testutil.h"
#include "io/io.h"
#include <locale.h>
#include <stdlib.h>
#include <string.h>

static strata_geo *mesh(strata_context *ctx) {
    /* a square pyramid: one quad and four triangles */
    static const float P[5][3] = {{0, 0, 0}, {1, 0, 0}, {1, 0, 1}, {0, 0, 1}, {0.5f, 0.75f, 0.5f}};
    static const uint32_t fs[6] = {0, 4, 7, 10, 13, 16};
    static const uint32_t cp[16] = {0, 1, 2, 3, 0, 4, 1, 1, 4, 2, 2, 4, 3, 3, 4, 0};
    strata_geo *g = strata_geo_new(STRATA_MESH, 5);
    memcpy(strata_geo_P_write(g), P, sizeof P);
    if (strata_geo_set_faces(ctx, g, 5, fs, cp, 16)) return NULL;
    float *cd = strata_geo_add(ctx, g, STRATA_POINT, "Cd", STRATA_FLOAT, 3);
    float *uv = strata_geo_add(ctx, g, STRATA_POINT, "uv", STRATA_FLOAT, 2);
    strata_geo_compute_normals(ctx, g);
    for (int i = 0; i < 5; i++) {
        cd[3 * i] = i / 4.0f; cd[3 * i + 1] = 1.0f; cd[3 * i + 2] = 0.1f * i;
        uv[2 * i] = P[i][0]; uv[2 * i + 1] = P[i][2] * 0.5f + 0.125f;
    }
    return g;
}

static void compare(const strata_geo *a, const strata_geo *b) {
    CHECK(b->kind == STRATA_MESH && a->npoints == b->npoints && a->nfaces == b->nfaces && a->ncorners == b->ncorners);
    if (a->npoints != b->npoints || a->ncorners != b->ncorners) return;
    CHECK(memcmp(strata_geo_P(a), strata_geo_P(b), a->npoints * 12) == 0);
    CHECK(memcmp(strata_geo_corners(a), strata_geo_corners(b), a->ncorners * 4) == 0);
    CHECK(memcmp(strata_geo_face_start(a), strata_geo_face_start(b), (a->nfaces + 1) * 4) == 0);
    const char *exact[] = {"uv", "N"};
    for (int k = 0; k < 2; k++) {
        const strata_attr *x = strata_geo_find(a, STRATA_POINT, exact[k]), *y = strata_geo_find(b, STRATA_POINT, exact[k]);
        CHECK(x && y && x->data->bytes == y->data->bytes && memcmp(x->data->data, y->data->data, x->data->bytes) == 0);
    }
    const strata_attr *x = strata_geo_find(a, STRATA_POINT, "Cd"), *y = strata_geo_find(b, STRATA_POINT, "Cd");
    CHECK(x && y);
    if (x && y)
        for (size_t i = 0; i < a->npoints * 3; i++)
            CHECK_NEAR(((const float *)x->data->data)[i], ((const float *)y->data->data)[i], 0.5 / 255 + 1e-6);
}

static void test_round_trip(strata_context *ctx) {
    strata_geo *g = mesh(ctx);
    for (int ascii = 0; ascii < 2; ascii++) {
        const char *p1 = test_path(ascii ? "a1.ply" : "b1.ply"), *p2 = test_path(ascii ? "a2.ply" : "b2.ply");
        strata_geo *r = NULL;
        CHECK_OK(ctx, strata_ply_write(ctx, g, p1, ascii));
        CHECK_OK(ctx, strata_ply_write(ctx, g, p2, ascii));
        size_t n1 = 0, n2 = 0;
        unsigned char *a = test_slurp(p1, &n1), *b = test_slurp(p2, &n2);
        CHECK(a && b && n1 == n2 && memcmp(a, b, n1) == 0);
        CHECK(a && strstr((char *)a, ascii ? "format ascii 1.0" : "format binary_little_endian 1.0"));
        CHECK(a && strstr((char *)a, "property uchar red") && strstr((char *)a, "property float s"));
        free(a);
        free(b);
        CHECK_OK(ctx, strata_ply_read(ctx, p1, &r));
        if (r) compare(g, r);
        strata_geo_release(r);
    }
    /* strata_save: binary by default, ascii by option or ".ascii.ply" */
    size_t n;
    const char *pa = test_path("opt.ply");
    strata_save_opts opts = {1};
    CHECK_OK(ctx, strata_save(ctx, g, pa, &opts));
    unsigned char *t = test_slurp(pa, &n);
    CHECK(t && strstr((char *)t, "format ascii"));
    free(t);
    pa = test_path("name.ascii.ply");
    CHECK_OK(ctx, strata_save(ctx, g, pa, NULL));
    t = test_slurp(pa, &n);
    CHECK(t && strstr((char *)t, "format ascii"));
    free(t);
    if (setlocale(LC_NUMERIC, "de_DE.UTF-8")) {
        const char *pl = test_path("locale.ply");
        CHECK_OK(ctx, strata_ply_write(ctx, g, pl, 1));
        setlocale(LC_NUMERIC, "C");
        t = test_slurp(pl, &n);
        CHECK(t && strchr((char *)t, ',') == NULL && strstr((char *)t, "0.75"));
        free(t);
    } else {
        printf("skip: de_DE.UTF-8 locale not installed\n");
    }
    strata_geo_release(g);
}

/* little-endian byte builder */
typedef struct bb { unsigned char d[4096]; size_t n; } bb;
static void b_str(bb *b, const char *s) { size_t k = strlen(s); memcpy(b->d + b->n, s, k); b->n += k; }
static void b_u8(bb *b, unsigned v) { b->d[b->n++] = (unsigned char)v; }
static void b_u16(bb *b, unsigned v) { b_u8(b, v & 255); b_u8(b, v >> 8); }
static void b_u32(bb *b, uint32_t v) { for (int i = 0; i < 4; i++) b_u8(b, (v >> (8 * i)) & 255); }
static void b_f32(bb *b, float f) { uint32_t u; memcpy(&u, &f, 4); b_u32(b, u); }
static void b_f64(bb *b, double d) { uint64_t u; memcpy(&u, &d, 8); for (int i = 0; i < 8; i++) b_u8(b, (unsigned)(u >> (8 * i)) & 255); }

static void test_types(strata_context *ctx) {
    /* doubles, a skipped list and scalar in the vertex, ushort colour, an extra
     * element between vertex and face, uint count type and vertex_index alias */
    bb b = {{0}, 0};
    b_str(&b, "ply\r\nformat binary_little_endian 1.0\r\ncomment hello\nobj_info x\n"
              "element vertex 3\nproperty double x\nproperty float64 y\nproperty int16 z\n"
              "property list uint8 int32 junk\nproperty ushort red\nproperty uint16 green\nproperty uchar blue\n"
              "property float texture_u\nproperty float texture_v\nproperty uchar alpha\n"
              "element edge 1\nproperty int vertex1\nproperty int vertex2\n"
              "element face 1\nproperty char flags\nproperty list uint uint vertex_index\nend_header\n");
    for (int i = 0; i < 3; i++) {
        b_f64(&b, 0.5 * i);
        b_f64(&b, -1.25 * i);
        b_u16(&b, (unsigned)(-i) & 0xFFFF);
        b_u8(&b, 2); b_u32(&b, 7); b_u32(&b, 8);
        b_u16(&b, 65535); b_u16(&b, 0); b_u8(&b, 51);
        b_f32(&b, 0.25f * i); b_f32(&b, 1.0f);
        b_u8(&b, 255);
    }
    b_u32(&b, 0); b_u32(&b, 1);
    b_u8(&b, 9); b_u32(&b, 3); b_u32(&b, 2); b_u32(&b, 1); b_u32(&b, 0);
    strata_geo *g = NULL;
    CHECK_OK(ctx, strata_ply_read(ctx, test_write("types.ply", b.d, b.n), &g));
    if (g) {
        CHECK(g->npoints == 3 && g->nfaces == 1 && g->ncorners == 3);
        const float *P = strata_geo_P(g);
        CHECK(P[3] == 0.5f && P[4] == -1.25f && P[5] == -1.0f && P[8] == -2.0f);
        CHECK(strata_geo_corners(g)[0] == 2);
        const strata_attr *cd = strata_geo_find(g, STRATA_POINT, "Cd"), *uv = strata_geo_find(g, STRATA_POINT, "uv");
        CHECK(cd && uv && strata_geo_find(g, STRATA_POINT, "Alpha"));
        if (cd) {
            const float *c = cd->data->data;
            CHECK(c[0] == 1.0f && c[1] == 0.0f);
            CHECK_NEAR(c[2], 0.2, 1e-6);
        }
        if (uv) CHECK(((const float *)uv->data->data)[4] == 0.5f);
        strata_geo_release(g);
    }
    /* ascii with s/t naming, an unknown element with a list, extra blank lines */
    const char *a = "ply\nformat ascii 1.0\nelement vertex 4\nproperty float x\nproperty float y\nproperty float z\n"
                    "property float s\nproperty float t\nelement face 1\nproperty list uchar int vertex_indices\n"
                    "element material 1\nproperty list uchar float stuff\nend_header\n"
                    "0 0 0 0 0\n1 0 0 1 0\n1 1 0 1 1\n0 1 0 0 1\n\n4 0 1 2 3\n3 1.5 -2 1e3\n";
    CHECK_OK(ctx, strata_ply_read(ctx, test_write("ascii.ply", a, strlen(a)), &g));
    CHECK(g && g->nfaces == 1 && g->ncorners == 4 && strata_geo_find(g, STRATA_POINT, "uv"));
    strata_geo_release(g);
    /* no faces: a point cloud */
    const char *pc = "ply\nformat ascii 1.0\nelement vertex 2\nproperty float x\nproperty float y\nproperty float z\n"
                     "end_header\n1 2 3\n4 5 6\n";
    CHECK_OK(ctx, strata_ply_read(ctx, test_write("points.ply", pc, strlen(pc)), &g));
    CHECK(g && g->kind == STRATA_POINTS && g->npoints == 2);
    strata_geo_release(g);
}

static void expect_fail(strata_context *ctx, const char *name, const void *data, size_t len, const char *where) {
    strata_geo *g = (strata_geo *)1;
    const char *path = test_write(name, data, len);
    strata_status s = strata_ply_read(ctx, path, &g);
    const char *msg = strata_last_error(ctx);
    int ok = s != STRATA_OK && g == NULL && strstr(msg, path) != NULL && strstr(msg, where) != NULL;
    if (!ok) fprintf(stderr, "%s: status %s, message '%s' (expected '%s')\n", name, strata_status_name(s), msg, where);
    CHECK(ok);
}

#define HDR_A "ply\nformat ascii 1.0\nelement vertex 3\nproperty float x\nproperty float y\nproperty float z\n" \
              "element face 1\nproperty list uchar int vertex_indices\nend_header\n"
#define HDR_B "ply\nformat binary_little_endian 1.0\nelement vertex 3\nproperty float x\nproperty float y\nproperty float z\n" \
              "element face 1\nproperty list uchar int vertex_indices\nend_header\n"

static void test_malformed(strata_context *ctx) {
    struct { const char *name, *text, *where; } cases[] = {
        {"noply.ply", "plx\nformat ascii 1.0\n", ":1: not a PLY file"},
        {"noend.ply", "ply\nformat ascii 1.0\nelement vertex 1\nproperty float x\n", "missing end_header"},
        {"noend2.ply", "ply\nformat ascii 1.0\nelement vertex 1\nproperty float x\nend_head", ":5: missing end_header"},
        {"bigendian.ply", "ply\nformat binary_big_endian 1.0\nend_header\n", ":2: binary_big_endian PLY is not supported"},
        {"badtype.ply", "ply\nformat ascii 1.0\nelement vertex 1\nproperty float128 x\nend_header\n", ":4: unknown property type"},
        {"orphan.ply", "ply\nformat ascii 1.0\nproperty float x\nend_header\n", ":3: 'property' before any 'element'"},
        {"floatcount.ply", "ply\nformat ascii 1.0\nelement face 1\nproperty list float int vertex_indices\nend_header\n",
         ":4: list count type"},
        {"nocount.ply", "ply\nformat ascii 1.0\nelement vertex -3\nend_header\n", ":3: bad element count"},
        {"noxyz.ply", "ply\nformat ascii 1.0\nelement vertex 1\nproperty float x\nend_header\n1\n", ":3: element 'vertex' needs"},
        {"huge_ascii.ply", "ply\nformat ascii 1.0\nelement vertex 4000000000\nproperty float x\nproperty float y\n"
                           "property float z\nend_header\n0 0 0\n", ":3: element 'vertex' declares 4000000000 items"},
        {"range_a.ply", HDR_A "0 0 0\n1 0 0\n0 1 0\n3 0 1 3\n", ":13: face 0: vertex index 3 out of range"},
        {"negative_a.ply", HDR_A "0 0 0\n1 0 0\n0 1 0\n3 0 1 -1\n", ":13: face 0: vertex index -1"},
        {"few_a.ply", HDR_A "0 0 0\n1 0 0\n0 1 0\n2 0 1\n", ":13: face 0 has too few corners"},
        {"nan_a.ply", HDR_A "0 0 0\n1 nan 0\n0 1 0\n3 0 1 2\n", ":11: vertex 1: property 'y' is not a finite float"},
        {"absurd_a.ply", HDR_A "0 0 0\n1 0 0\n0 1e400 0\n3 0 1 2\n", ":12: vertex 2: property 'y' is not a finite float"},
        {"short_a.ply", HDR_A "0 0 0\n1 0 0\n0 1 0\n3 0 1\n", "unexpected end of file"},
        {"badnum_a.ply", HDR_A "0 0 0\n1 0 0\n0 1 0x\n3 0 1 2\n", ":12: bad number '0x'"},
        {"uchar_range.ply", HDR_A "0 0 0\n1 0 0\n0 1 0\n300 0 1 2\n", ":13: integer '300' out of range"},
    };
    for (size_t i = 0; i < sizeof cases / sizeof cases[0]; i++)
        expect_fail(ctx, cases[i].name, cases[i].text, strlen(cases[i].text), cases[i].where);

    /* binary: a valid file, then damaged copies */
    bb b = {{0}, 0};
    b_str(&b, HDR_B);
    size_t hdr = b.n;
    float P[9] = {0, 0, 0, 1, 0, 0, 0, 1, 0};
    for (int i = 0; i < 9; i++) b_f32(&b, P[i]);
    b_u8(&b, 3); b_u32(&b, 0); b_u32(&b, 1); b_u32(&b, 2);
    strata_geo *g = NULL;
    bb c = b;
    CHECK_OK(ctx, strata_ply_read(ctx, test_write("ok_b.ply", b.d, b.n), &g));
    CHECK(g && g->nfaces == 1);
    strata_geo_release(g);
    char where[64];
    snprintf(where, sizeof where, ": offset %zu: face 0: list of 3 items runs past", hdr + 36 + 1);
    expect_fail(ctx, "trunc_b.ply", b.d, b.n - 2, where);
    snprintf(where, sizeof where, ": offset %zu: element 'vertex' declares 3 items", hdr);
    expect_fail(ctx, "trunc_b2.ply", b.d, hdr + 10, where);
    /* truncated inside the last index: the list fits by count but the value does not */
    c = b;
    c.n = b.n - 1;
    memcpy(c.d + hdr + 36, "\x03", 1);
    expect_fail(ctx, "trunc_b3.ply", c.d, c.n, "unexpected end of file");
    c = b;
    memcpy(c.d + hdr + 36 + 1 + 8, "\x07\x00\x00\x00", 4);
    snprintf(where, sizeof where, ": offset %zu: face 0: vertex index 7 out of range", hdr + 36 + 1 + 12);
    expect_fail(ctx, "range_b.ply", c.d, c.n, where);
    c = b;
    memcpy(c.d + hdr + 4, "\x00\x00\xc0\x7f", 4); /* a NaN */
    expect_fail(ctx, "nan_b.ply", c.d, c.n, "vertex 0: property 'y' is not a finite float");
    c = b;
    c.d[hdr + 36] = 200; /* list longer than the file */
    expect_fail(ctx, "list_b.ply", c.d, c.n, "list of 200 items runs past the end");
    c = b;
    c.d[hdr + 36] = 1;
    expect_fail(ctx, "few_b.ply", c.d, c.n, "face 0 has too few corners");
    /* the count check happens before any allocation: 4e9 vertices in a small file */
    bb h = {{0}, 0};
    b_str(&h, "ply\nformat binary_little_endian 1.0\nelement vertex 4000000000\nproperty float x\nproperty float y\n"
              "property float z\nend_header\n");
    size_t hl = h.n;
    for (int i = 0; i < 40; i++) b_u32(&h, 0);
    snprintf(where, sizeof where, ": offset %zu: element 'vertex' declares 4000000000 items", hl);
    strata_alloc_fail_after(4); /* read_file + header bookkeeping only; a geometry allocation would fail */
    expect_fail(ctx, "huge_b.ply", h.d, h.n, where);
    strata_alloc_fail_after(0);
    CHECK(strata_last_status(ctx) == STRATA_ERR_PARSE);
    bb o = {{0}, 0};
    b_str(&o, "ply\nformat binary_little_endian 1.0\nelement vertex 18446744073709551615\nproperty float x\n"
              "property float y\nproperty float z\nend_header\n");
    expect_fail(ctx, "overflow_b.ply", o.d, o.n, ":3: bad element count");
    bb o2 = {{0}, 0};
    b_str(&o2, "ply\nformat binary_little_endian 1.0\nelement vertex 1000000000000000000\nproperty float x\n"
               "property float y\nproperty float z\nelement face 1000000000000000000\nproperty list uchar int vertex_indices\nend_header\n");
    expect_fail(ctx, "overflow_b2.ply", o2.d, o2.n, "declares 1000000000000000000 items");
}

/* reads the PLY at path user: a success must be the whole pyramid */
static strata_status read_op(strata_context *ctx, void *user) {
    strata_geo *r = NULL;
    strata_status s = strata_ply_read(ctx, user, &r);
    if (s == STRATA_OK) CHECK(r && r->nfaces == 5);
    strata_geo_release(r);
    return s;
}

static void test_oom(strata_context *ctx) {
    strata_geo *g = mesh(ctx);
    const char *path = test_path("oom.ply");
    CHECK_OK(ctx, strata_ply_write(ctx, g, path, 0));
    CHECK(test_survives_oom(ctx, 399, read_op, (void *)path));
    strata_geo_release(g);
}

/* An element with no properties has items of zero bytes, so no file size
 * bounds its count: a huge count used to loop (the size check skipped such
 * elements). It is refused at its header line, naming the file and element;
 * a count of zero is harmless and still read. */
static void test_propertyless(strata_context *ctx) {
    const char *a = "ply\nformat ascii 1.0\nelement vertex 3\nproperty float x\nproperty float y\nproperty float z\n"
                    "element nothing 1000000000000000000\nend_header\n0 0 0\n1 0 0\n0 1 0\n";
    double t0 = strata_now();
    expect_fail(ctx, "empty_elem_a.ply", a, strlen(a), ":7: element 'nothing' declares 1000000000000000000 items but has no properties");
    bb b = {{0}, 0};
    b_str(&b, "ply\nformat binary_little_endian 1.0\nelement vertex 3\nproperty float x\nproperty float y\nproperty float z\n"
              "element nothing 4000000000\nend_header\n");
    for (int i = 0; i < 9; i++) b_f32(&b, (float)i);
    expect_fail(ctx, "empty_elem_b.ply", b.d, b.n, ":7: element 'nothing' declares 4000000000 items but has no properties");
    CHECK(strata_now() - t0 < 5.0);
    const char *z = "ply\nformat ascii 1.0\nelement vertex 3\nproperty float x\nproperty float y\nproperty float z\n"
                    "element nothing 0\nend_header\n0 0 0\n1 0 0\n0 1 0\n";
    strata_geo *g = NULL;
    CHECK_OK(ctx, strata_ply_read(ctx, test_write("empty_elem_zero.ply", z, strlen(z)), &g));
    CHECK(g && g->npoints == 3);
    strata_geo_release(g);
}

typedef struct warnings { int n; char last[512]; } warnings;
static void count_warning(void *user, const char *msg) {
    warnings *w = user;
    w->n++;
    snprintf(w->last, sizeof w->last, "%s", msg);
}

/* Saving a mesh with per-corner uv as PLY said so twice: once in
 * strata_save's list of dropped attributes and once from the PLY writer. */
static void test_one_warning(strata_context *ctx) {
    strata_geo *g = mesh(ctx);
    if (!g) return;
    strata_geo_remove(g, STRATA_POINT, "uv");
    float *vuv = strata_geo_add(ctx, g, STRATA_VERTEX, "uv", STRATA_FLOAT, 2);
    CHECK(vuv != NULL);
    warnings w = {0, ""};
    strata_context_set_warn(ctx, count_warning, &w);
    for (int ascii = 0; ascii < 2; ascii++) {
        w.n = 0;
        strata_save_opts o = {ascii};
        CHECK_OK(ctx, strata_save(ctx, g, test_path("corner_uv.ply"), &o));
        CHECK(w.n == 1);
        CHECK(strstr(w.last, "vertex uv") && strstr(w.last, "corner_uv.ply"));
        if (w.n != 1) fprintf(stderr, "%d warnings, last: %s\n", w.n, w.last);
    }
    strata_context_set_warn(ctx, NULL, NULL);
    strata_geo_release(g);
}


/* An instance cloud as strata.Points holds it (issue 12): every attribute
 * comes back with its type, components and bits, the name tables too. */
static strata_geo *instances(strata_context *ctx) {
    strata_geo *g = strata_geo_new(STRATA_POINTS, 3);
    float *P = strata_geo_P_write(g);
    float *N = strata_geo_add(ctx, g, STRATA_POINT, "N", STRATA_FLOAT, 3);
    float *orient = strata_geo_add(ctx, g, STRATA_POINT, "orient", STRATA_FLOAT, 4);
    float *scale = strata_geo_add(ctx, g, STRATA_POINT, "scale", STRATA_FLOAT, 1);
    float *up = strata_geo_add(ctx, g, STRATA_POINT, "up", STRATA_FLOAT, 3);
    float *roll = strata_geo_add(ctx, g, STRATA_POINT, "roll", STRATA_FLOAT, 1);
    int32_t *asset = strata_geo_add(ctx, g, STRATA_POINT, "asset", STRATA_INT, 1);
    int32_t *rule = strata_geo_add(ctx, g, STRATA_POINT, "rule", STRATA_INT, 1);
    int32_t *id = strata_geo_add(ctx, g, STRATA_POINT, "id", STRATA_INT, 1);
    for (int i = 0; i < 3; i++) {
        P[3 * i] = 1.5f * i; P[3 * i + 1] = -0.1f * i; P[3 * i + 2] = 1e-7f * i;
        N[3 * i] = 0; N[3 * i + 1] = 1; N[3 * i + 2] = 0;
        orient[4 * i] = 0.1f * i; orient[4 * i + 1] = 0.2f; orient[4 * i + 2] = -0.3f; orient[4 * i + 3] = 0.9f;
        scale[i] = 1.0f / 3.0f + i;
        up[3 * i] = 0; up[3 * i + 1] = 1; up[3 * i + 2] = (float)i;
        roll[i] = 3.14159274f * i;
        asset[i] = i % 2; rule[i] = -i; id[i] = 2000000000 + i;
    }
    static const char *table[] = {"asset:Trees.Pine", "asset:Rocks.Big", "rule:trees", "mask:sand"};
    for (int k = 0; k < 4; k++) {
        int32_t *d = strata_geo_add(ctx, g, STRATA_DETAIL, table[k], STRATA_INT, 1);
        d[0] = k == 3 ? 0 : k % 2 + (k == 2);
    }
    return g;
}

static void same_attr(const strata_geo *a, const strata_geo *b, strata_attr_class cls, const char *name) {
    const strata_attr *x = strata_geo_find(a, cls, name), *y = strata_geo_find(b, cls, name);
    int ok = x && y && x->type == y->type && x->components == y->components && x->data->bytes == y->data->bytes &&
             memcmp(x->data->data, y->data->data, x->data->bytes) == 0;
    if (!ok) fprintf(stderr, "attribute '%s' differs after the round trip\n", name);
    CHECK(ok);
}

static void test_instances(strata_context *ctx) {
    strata_geo *g = instances(ctx);
    static const char *names[] = {"P", "N", "orient", "scale", "up", "roll", "asset", "rule", "id"};
    for (int ascii = 0; ascii < 2; ascii++) {
        const char *path = test_path(ascii ? "instances_a.ply" : "instances_b.ply");
        CHECK_OK(ctx, strata_ply_write(ctx, g, path, ascii));
        size_t n = 0;
        unsigned char *t = test_slurp(path, &n);
        CHECK(t && strstr((char *)t, "comment strata asset:Trees.Pine 0\n") && strstr((char *)t, "comment strata rule:trees 1\n"));
        CHECK(t && strstr((char *)t, "property float orient_x\nproperty float orient_y\nproperty float orient_z\nproperty float orient_w\n"));
        CHECK(t && strstr((char *)t, "property int asset\n") && strstr((char *)t, "property float scale\n"));
        CHECK(t && !strstr((char *)t, "element face"));
        free(t);
        strata_geo *r = NULL;
        CHECK_OK(ctx, strata_ply_read(ctx, path, &r));
        if (!r) continue;
        CHECK(r->kind == STRATA_POINTS && r->npoints == 3);
        for (int k = 0; k < 9; k++) same_attr(g, r, STRATA_POINT, names[k]);
        same_attr(g, r, STRATA_DETAIL, "asset:Trees.Pine");
        same_attr(g, r, STRATA_DETAIL, "asset:Rocks.Big");
        same_attr(g, r, STRATA_DETAIL, "rule:trees");
        same_attr(g, r, STRATA_DETAIL, "mask:sand");
        strata_geo_release(r);
    }
    /* names PLY cannot hold are not written, and strata_ply_writes says so */
    float *bad = strata_geo_add(ctx, g, STRATA_POINT, "two words", STRATA_FLOAT, 1);
    float *red = strata_geo_add(ctx, g, STRATA_POINT, "red", STRATA_FLOAT, 1);
    int32_t *detail = strata_geo_add(ctx, g, STRATA_DETAIL, "plain", STRATA_INT, 1);
    CHECK(bad && red && detail);
    CHECK(!strata_ply_writes(g, strata_geo_find(g, STRATA_POINT, "two words")));
    CHECK(!strata_ply_writes(g, strata_geo_find(g, STRATA_POINT, "red")));
    CHECK(!strata_ply_writes(g, strata_geo_find(g, STRATA_DETAIL, "plain")));
    CHECK(strata_ply_writes(g, strata_geo_find(g, STRATA_POINT, "orient")));
    CHECK(strata_ply_writes(g, strata_geo_find(g, STRATA_DETAIL, "asset:Trees.Pine")));
    const char *path = test_path("instances_bad.ply");
    CHECK_OK(ctx, strata_ply_write(ctx, g, path, 1));
    strata_geo *r = NULL;
    CHECK_OK(ctx, strata_ply_read(ctx, path, &r));
    CHECK(r && !strata_geo_find(r, STRATA_POINT, "two words") && !strata_geo_find(r, STRATA_POINT, "red") &&
          strata_geo_find(r, STRATA_POINT, "orient"));
    strata_geo_release(r);
    strata_geo_release(g);

    /* the reader's grouping must not merge neighbours: a vector "q" and a
     * scalar "q_w", scalars "b_x" and "b_y" come back as they were */
    g = strata_geo_new(STRATA_POINTS, 2);
    float *q = strata_geo_add(ctx, g, STRATA_POINT, "q", STRATA_FLOAT, 3);
    float *qw = strata_geo_add(ctx, g, STRATA_POINT, "q_w", STRATA_FLOAT, 1);
    float *bx = strata_geo_add(ctx, g, STRATA_POINT, "b_x", STRATA_FLOAT, 1);
    float *by = strata_geo_add(ctx, g, STRATA_POINT, "b_y", STRATA_FLOAT, 1);
    for (int i = 0; i < 6; i++) q[i] = (float)i;
    qw[0] = 7; bx[1] = 8; by[0] = 9;
    path = test_path("grouping.ply");
    CHECK_OK(ctx, strata_ply_write(ctx, g, path, 0));
    CHECK_OK(ctx, strata_ply_read(ctx, path, &r));
    if (r) {
        static const char *gn[] = {"q", "q_w", "b_x", "b_y"};
        for (int k = 0; k < 4; k++) same_attr(g, r, STRATA_POINT, gn[k]);
        strata_geo_release(r);
    }
    strata_geo_release(g);
}

/* Other tools' extra vertex properties: read with their types; a value an
 * attribute cannot hold drops that attribute, with a warning, and the file
 * still loads (as it did before generic properties were read). */
static void test_foreign_properties(strata_context *ctx) {
    const char *a = "ply\nformat ascii 1.0\ncomment strata asset:A 5\ncomment strata not_a_table 3\ncomment strata x:y 1.5\n"
                    "element vertex 2\nproperty float x\nproperty float y\nproperty float z\n"
                    "property double quality\nproperty uchar flag\nproperty short dir_x\nproperty short dir_y\n"
                    "property float big_x\nproperty uint huge\nproperty float nanny\nproperty list uchar int extra\n"
                    "end_header\n0 0 0 0.5 7 -3 4 1 4000000000 nan 2 1 2\n1 1 1 0.25 255 1 2 2 5 1 0\n";
    warnings w = {0, ""};
    strata_context_set_warn(ctx, count_warning, &w);
    strata_geo *g = NULL;
    CHECK_OK(ctx, strata_ply_read(ctx, test_write("foreign.ply", a, strlen(a)), &g));
    strata_context_set_warn(ctx, NULL, NULL);
    CHECK(w.n == 2);
    if (!g) return;
    const strata_attr *qa = strata_geo_find(g, STRATA_POINT, "quality"), *fl = strata_geo_find(g, STRATA_POINT, "flag"),
                      *dir = strata_geo_find(g, STRATA_POINT, "dir"), *big = strata_geo_find(g, STRATA_POINT, "big_x");
    CHECK(qa && qa->type == STRATA_FLOAT && ((const float *)qa->data->data)[1] == 0.25f);
    CHECK(fl && fl->type == STRATA_INT && ((const int32_t *)fl->data->data)[1] == 255);
    CHECK(dir && dir->type == STRATA_INT && dir->components == 2 && ((const int32_t *)dir->data->data)[0] == -3);
    CHECK(big && big->components == 1);
    CHECK(!strata_geo_find(g, STRATA_POINT, "huge") && !strata_geo_find(g, STRATA_POINT, "nanny"));
    const strata_attr *t = strata_geo_find(g, STRATA_DETAIL, "asset:A");
    CHECK(t && t->type == STRATA_INT && ((const int32_t *)t->data->data)[0] == 5);
    CHECK(!strata_geo_find(g, STRATA_DETAIL, "not_a_table") && !strata_geo_find(g, STRATA_DETAIL, "x:y"));
    strata_geo_release(g);
}

int main(void) {
    strata_context *ctx = strata_context_new();
    strata_context_set_warn(ctx, NULL, NULL);
    test_round_trip(ctx);
    test_types(ctx);
    test_malformed(ctx);
    test_oom(ctx);
    test_propertyless(ctx);
    test_one_warning(ctx);
    test_instances(ctx);
    test_foreign_properties(ctx);
    strata_context_release(ctx);
    return test_finish();
}
