/* GLB writer/reader and the JSON parser: round trips, vertex splitting,
 * determinism, hostile containers and JSON.
 * Set STRATA_GLTF_VALIDATOR to a node script that takes .glb paths and exits
 * non-zero on validator errors to also run Khronos' glTF-Validator. */
#define _GNU_SOURCE /* memmem */
#include "testutil.h"
#include "io/io.h"
#include "io/json.h"
#include <locale.h>
#include <stdlib.h>
#include <string.h>

/* The unit cube with point colours (some outside [0,1]) and point or vertex uvs. */
static strata_geo *cube(strata_context *ctx, int vertex_uv) {
    strata_geo *g = test_cube(ctx);
    if (!g) return NULL;
    const float *P = strata_geo_P(g);
    float *cd = strata_geo_add(ctx, g, STRATA_POINT, "Cd", STRATA_FLOAT, 3);
    for (int i = 0; i < 8; i++) { cd[3 * i] = i / 7.0f; cd[3 * i + 1] = 1.5f; cd[3 * i + 2] = -0.5f + i * 0.2f; }
    if (vertex_uv) {
        float *uv = strata_geo_add(ctx, g, STRATA_VERTEX, "uv", STRATA_FLOAT, 2);
        static const float q[4][2] = {{0, 0}, {1, 0}, {1, 1}, {0, 1}};
        for (int c = 0; c < 24; c++) { uv[2 * c] = q[c % 4][0] * 0.5f; uv[2 * c + 1] = q[c % 4][1] * 0.25f + 0.125f; }
    } else {
        float *uv = strata_geo_add(ctx, g, STRATA_POINT, "uv", STRATA_FLOAT, 2);
        for (int i = 0; i < 8; i++) { uv[2 * i] = P[3 * i] * 0.5f + P[3 * i + 2] * 0.25f; uv[2 * i + 1] = P[3 * i + 1] * 0.75f; }
    }
    return g;
}

static char *validate_paths[16];
static int nvalidate;

static void test_round_trip(strata_context *ctx) {
    strata_geo *g = cube(ctx, 0), *r = NULL;
    const char *path = test_path("cube.glb");
    CHECK_OK(ctx, strata_glb_write(ctx, g, path));
    validate_paths[nvalidate++] = strdup(path);
    CHECK_OK(ctx, strata_glb_read(ctx, path, &r));
    if (r) {
        /* point attributes only: glTF vertices are the points, in order */
        CHECK(r->npoints == 8 && r->nfaces == 12 && r->ncorners == 36);
        CHECK(memcmp(strata_geo_P(g), strata_geo_P(r), 8 * 12) == 0);
        const float *cd = strata_geo_find(r, STRATA_POINT, "Cd")->data->data;
        const float *uv0 = strata_geo_find(g, STRATA_POINT, "uv")->data->data;
        const float *uv1 = strata_geo_find(r, STRATA_POINT, "uv")->data->data;
        CHECK(cd[1] == 1.0f && cd[2] == 0.0f && cd[3] == 1.0f / 7.0f); /* clamped to [0,1] */
        for (int i = 0; i < 16; i++) CHECK_NEAR(uv0[i], uv1[i], 1e-7);
        const strata_attr *N = strata_geo_find(r, STRATA_POINT, "N");
        CHECK(N != NULL);
        if (N) {
            const float *n = N->data->data;
            CHECK_NEAR(n[0] * n[0] + n[1] * n[1] + n[2] * n[2], 1.0, 1e-5);
        }
        strata_geo_release(r);
    }
    /* determinism */
    const char *path2 = test_path("cube2.glb");
    CHECK_OK(ctx, strata_glb_write(ctx, g, path2));
    size_t n1 = 0, n2 = 0;
    unsigned char *a = test_slurp(path, &n1), *b = test_slurp(path2, &n2);
    CHECK(a && b && n1 == n2 && memcmp(a, b, n1) == 0);
    CHECK(n1 % 4 == 0);
    /* JSON chunk padded with spaces; contains what the spec requires */
    if (a) {
        uint32_t jl = (uint32_t)a[12] | (uint32_t)a[13] << 8;
        CHECK(jl % 4 == 0 && (a[20 + jl - 1] == '}' || a[20 + jl - 1] == ' '));
        char *json = malloc(jl + 1);
        memcpy(json, a + 20, jl);
        json[jl] = 0;
        CHECK(strstr(json, "\"generator\":\"strata\"") && strstr(json, "\"version\":\"2.0\"") && strstr(json, "\"min\":[0,0,0]") &&
              strstr(json, "\"max\":[1,1,1]") && strstr(json, "\"COLOR_0\"") && strstr(json, "\"TEXCOORD_0\""));
        free(json);
    }
    free(a);
    free(b);
    /* a separate Alpha attribute makes COLOR_0 a VEC4 */
    strata_geo *ga = strata_geo_clone(g);
    float *al = strata_geo_add(ctx, ga, STRATA_POINT, "Alpha", STRATA_FLOAT, 1);
    for (int i = 0; i < 8; i++) al[i] = i * 0.125f;
    const char *pa = test_path("alpha.glb");
    CHECK_OK(ctx, strata_glb_write(ctx, ga, pa));
    validate_paths[nvalidate++] = strdup(pa);
    CHECK_OK(ctx, strata_glb_read(ctx, pa, &r));
    const strata_attr *ra = r ? strata_geo_find(r, STRATA_POINT, "Alpha") : NULL;
    CHECK(ra && r->npoints == 8 && memcmp(ra->data->data, al, 32) == 0);
    strata_geo_release(r);
    strata_geo_release(ga);
    if (setlocale(LC_NUMERIC, "de_DE.UTF-8")) {
        const char *pl = test_path("locale.glb");
        CHECK_OK(ctx, strata_glb_write(ctx, g, pl));
        setlocale(LC_NUMERIC, "C");
        size_t n3;
        unsigned char *c = test_slurp(pl, &n3);
        unsigned char *d = test_slurp(path, &n2);
        CHECK(c && d && n3 == n1 && memcmp(c, d, n3) == 0);
        free(c);
        free(d);
    } else {
        printf("skip: de_DE.UTF-8 locale not installed\n");
    }
    strata_geo_release(g);
}

static void test_split(strata_context *ctx) {
    strata_geo *g = cube(ctx, 1), *r = NULL, *t = NULL;
    const char *path = test_path("split.glb");
    CHECK_OK(ctx, strata_glb_write(ctx, g, path));
    validate_paths[nvalidate++] = strdup(path);
    CHECK_OK(ctx, strata_glb_read(ctx, path, &r));
    CHECK_OK(ctx, strata_geo_triangulate(ctx, g, &t));
    if (r && t) {
        /* one glTF vertex per distinct (point, uv) */
        size_t distinct = 0;
        const float *tuv = strata_geo_find(t, STRATA_VERTEX, "uv")->data->data;
        const uint32_t *tc = strata_geo_corners(t);
        for (size_t c = 0; c < 36; c++) {
            int seen = 0;
            for (size_t d = 0; d < c && !seen; d++)
                seen = tc[d] == tc[c] && memcmp(tuv + 2 * d, tuv + 2 * c, 8) == 0;
            distinct += !seen;
        }
        CHECK(r->nfaces == 12 && r->npoints == distinct && distinct > 8);
        const float *P0 = strata_geo_P(t), *P1 = strata_geo_P(r);
        const float *uv0 = strata_geo_find(t, STRATA_VERTEX, "uv")->data->data;
        const strata_attr *uva = strata_geo_find(r, STRATA_POINT, "uv");
        CHECK(uva != NULL);
        const uint32_t *c0 = strata_geo_corners(t), *c1 = strata_geo_corners(r);
        int same = 1;
        for (size_t c = 0; uva && c < 36; c++) {
            const float *uv1 = (const float *)uva->data->data + 2 * c1[c];
            same &= memcmp(P0 + 3 * c0[c], P1 + 3 * c1[c], 12) == 0;
            same &= fabsf(uv0[2 * c] - uv1[0]) < 1e-7f && fabsf(uv0[2 * c + 1] - uv1[1]) < 1e-7f;
        }
        CHECK(same);
        /* vertices are ordered by source point */
        int sorted = 1, prev = -1;
        const float *Pg = strata_geo_P(g);
        for (size_t i = 0; i < r->npoints; i++) {
            int src = -1;
            for (int j = 0; j < 8; j++)
                if (memcmp(Pg + 3 * j, P1 + 3 * i, 12) == 0) src = j;
            sorted &= src >= prev;
            prev = src;
        }
        CHECK(sorted);
    }
    strata_geo_release(t);
    strata_geo_release(r);
    /* polygon mesh without uv or colour, with per-face colours (face class) and a vec4 colour */
    strata_geo *f = strata_geo_clone(g);
    strata_geo_remove(f, STRATA_VERTEX, "uv");
    strata_geo_remove(f, STRATA_POINT, "Cd");
    float *cd = strata_geo_add(ctx, f, STRATA_FACE, "Cd", STRATA_FLOAT, 4);
    for (int i = 0; i < 24; i++) cd[i] = (float)i / 23.0f;
    const char *pf = test_path("facecolour.glb");
    CHECK_OK(ctx, strata_glb_write(ctx, f, pf));
    validate_paths[nvalidate++] = strdup(pf);
    CHECK_OK(ctx, strata_glb_read(ctx, pf, &r));
    CHECK(r && r->npoints == 24 && strata_geo_find(r, STRATA_POINT, "Alpha"));
    strata_geo_release(r);
    strata_geo_release(f);
    /* not a mesh */
    strata_geo *pts = strata_geo_new(STRATA_POINTS, 3);
    CHECK(strata_glb_write(ctx, pts, test_path("points.glb")) == STRATA_ERR_INVALID);
    strata_geo_release(pts);
    strata_geo_release(g);
}

/* ---- hand-built GLB files ---- */
typedef struct bb { unsigned char d[8192]; size_t n; } bb;
static void b_u32(bb *b, uint32_t v) { for (int i = 0; i < 4; i++) b->d[b->n++] = (unsigned char)(v >> (8 * i)); }
static void b_f32(bb *b, float f) { uint32_t u; memcpy(&u, &f, 4); b_u32(b, u); }

static void make_glb(bb *out, const char *json, const bb *bin) {
    size_t jl = strlen(json), jp = (jl + 3) & ~(size_t)3;
    out->n = 0;
    b_u32(out, 0x46546C67u);
    b_u32(out, 2);
    b_u32(out, (uint32_t)(12 + 8 + jp + (bin ? 8 + bin->n : 0)));
    b_u32(out, (uint32_t)jp);
    b_u32(out, 0x4E4F534Au);
    memcpy(out->d + out->n, json, jl);
    memset(out->d + out->n + jl, ' ', jp - jl);
    out->n += jp;
    if (bin) {
        b_u32(out, (uint32_t)bin->n);
        b_u32(out, 0x004E4942u);
        memcpy(out->d + out->n, bin->d, bin->n);
        out->n += bin->n;
    }
}

/* a triangle: 3 float positions (36 bytes) + 3 uint32 indices (12 bytes) */
static void tri_bin(bb *b, uint32_t last_index, float x0) {
    b->n = 0;
    float P[9] = {x0, 0, 0, 1, 0, 0, 0, 1, 0};
    for (int i = 0; i < 9; i++) b_f32(b, P[i]);
    b_u32(b, 0); b_u32(b, 1); b_u32(b, last_index);
}

#define TRI_JSON(ACC_EXTRA, VIEW0_LEN, BUF_LEN, COUNT)                                                                 \
    "{\"asset\":{\"version\":\"2.0\"},\"meshes\":[{\"primitives\":[{\"attributes\":{\"POSITION\":0},\"indices\":1}]}],"  \
    "\"accessors\":[{\"bufferView\":0,\"componentType\":5126,\"count\":" COUNT ",\"type\":\"VEC3\"" ACC_EXTRA "},"      \
    "{\"bufferView\":1,\"componentType\":5125,\"count\":3,\"type\":\"SCALAR\"}],"                                        \
    "\"bufferViews\":[{\"buffer\":0,\"byteLength\":" VIEW0_LEN "},{\"buffer\":0,\"byteOffset\":36,\"byteLength\":12}],"  \
    "\"buffers\":[{\"byteLength\":" BUF_LEN "}]}"

static void expect_fail(strata_context *ctx, const char *name, const void *data, size_t len, const char *where) {
    strata_geo *g = (strata_geo *)1;
    const char *path = test_write(name, data, len);
    strata_status s = strata_glb_read(ctx, path, &g);
    const char *msg = strata_last_error(ctx);
    int ok = s != STRATA_OK && g == NULL && strstr(msg, path) != NULL && strstr(msg, where) != NULL &&
             strstr(msg, ": offset ") != NULL;
    if (!ok) fprintf(stderr, "%s: status %s, message '%s' (expected '%s')\n", name, strata_status_name(s), msg, where);
    CHECK(ok);
}

static void test_hand_built(strata_context *ctx) {
    bb bin, glb;
    tri_bin(&bin, 2, 0);
    make_glb(&glb, TRI_JSON("", "36", "48", "3"), &bin);
    strata_geo *g = NULL;
    CHECK_OK(ctx, strata_glb_read(ctx, test_write("tri.glb", glb.d, glb.n), &g));
    CHECK(g && g->npoints == 3 && g->nfaces == 1 && strata_geo_find(g, STRATA_POINT, "N") == NULL);
    strata_geo_release(g);

    /* byteStride and byteOffset: positions interleaved with a 4-byte pad, two primitives merged */
    bb s = {{0}, 0};
    for (int i = 0; i < 3; i++) { b_f32(&s, (float)i); b_f32(&s, 2.0f * i); b_f32(&s, 3.0f); b_u32(&s, 0xFFFFFFFFu); }
    s.d[s.n++] = 0; s.d[s.n++] = 2; s.d[s.n++] = 1; s.d[s.n++] = 0; /* ubyte indices + pad */
    for (int i = 0; i < 3; i++) { s.d[s.n++] = 255; s.d[s.n++] = (unsigned char)(i * 100); s.d[s.n++] = 0; s.d[s.n++] = 51; }
    const char *js =
        "{\"asset\":{\"version\":\"2.0\"},\"meshes\":[{\"primitives\":["
        "{\"attributes\":{\"POSITION\":0,\"COLOR_0\":2},\"indices\":1},"
        "{\"attributes\":{\"POSITION\":0},\"indices\":1,\"mode\":4},"
        "{\"attributes\":{\"POSITION\":0},\"mode\":1}]}],"
        "\"accessors\":[{\"bufferView\":0,\"byteOffset\":0,\"componentType\":5126,\"count\":3,\"type\":\"VEC3\"},"
        "{\"bufferView\":1,\"componentType\":5121,\"count\":3,\"type\":\"SCALAR\"},"
        "{\"bufferView\":2,\"componentType\":5121,\"normalized\":true,\"count\":3,\"type\":\"VEC4\"}],"
        "\"bufferViews\":[{\"buffer\":0,\"byteLength\":48,\"byteStride\":16},{\"buffer\":0,\"byteOffset\":48,\"byteLength\":3},"
        "{\"buffer\":0,\"byteOffset\":52,\"byteLength\":12}],\"buffers\":[{\"byteLength\":64}]}";
    make_glb(&glb, js, &s);
    CHECK_OK(ctx, strata_glb_read(ctx, test_write("stride.glb", glb.d, glb.n), &g));
    if (g) {
        CHECK(g->npoints == 6 && g->nfaces == 2);
        const float *P = strata_geo_P(g);
        CHECK(P[6] == 2.0f && P[7] == 4.0f && P[8] == 3.0f && P[15] == 2.0f);
        const uint32_t *cp = strata_geo_corners(g);
        CHECK(cp[1] == 2 && cp[3] == 3 && cp[4] == 5);
        const strata_attr *cd = strata_geo_find(g, STRATA_POINT, "Cd"), *al = strata_geo_find(g, STRATA_POINT, "Alpha");
        CHECK(cd && al);
        if (cd && al) {
            const float *c = cd->data->data, *a = al->data->data;
            CHECK(c[0] == 1.0f && c[4] == 100 / 255.0f && c[9] == 1.0f && a[0] == 0.2f && a[3] == 1.0f);
        }
        strata_geo_release(g);
    }

    /* ---- damaged containers ---- */
    tri_bin(&bin, 2, 0);
    make_glb(&glb, TRI_JSON("", "36", "48", "3"), &bin);
    bb c = glb;
    c.d[0] = 'x';
    expect_fail(ctx, "magic.glb", c.d, c.n, "offset 0: bad magic");
    c = glb;
    c.d[8] += 4;
    expect_fail(ctx, "length.glb", c.d, c.n, "offset 8: header length");
    c = glb;
    c.n -= 8;
    c.d[8] -= 8;
    expect_fail(ctx, "binlen.glb", c.d, c.n, "chunk length 48 runs past the end of the file");
    c = glb;
    c.d[12] = 0xF0; c.d[13] = 0xFF;
    expect_fail(ctx, "jsonlen.glb", c.d, c.n, "offset 12: JSON chunk length");
    expect_fail(ctx, "short.glb", glb.d, 10, "offset 0: file too short");
    c = glb;
    c.d[4] = 1;
    expect_fail(ctx, "version.glb", c.d, c.n, "offset 4: unsupported GLB version");

    /* ---- hostile JSON content ---- */
    struct { const char *name, *json, *where; } cases[] = {
        {"garbage.glb", "{\"asset\": {\"version\": \"2.0\"}, garbage}", "offset 50: object key"},
        {"trailing.glb", "{\"asset\":{\"version\":\"2.0\"}} x", "unexpected text after"},
        {"notobj.glb", "[1,2,3]", "JSON root is not an object"},
        {"noversion.glb", "{\"asset\":{}}", "asset.version"},
        {"nomesh.glb", "{\"asset\":{\"version\":\"2.0\"}}", "no mesh with primitives"},
        {"acc_oob.glb", TRI_JSON("", "36", "48", "4"), "accessors[0] (POSITION): 4 elements from byteOffset 0 need 48 bytes"},
        {"acc_off.glb", TRI_JSON(",\"byteOffset\":4", "36", "48", "3"), "need 40 bytes, bufferView has 36"},
        {"view_oob.glb", TRI_JSON("", "60", "48", "3"), "bufferViews[0]: bytes 0..60 lie outside the 48 byte buffer"},
        {"buf_oob.glb", TRI_JSON("", "36", "4800", "3"), "buffers[0]: byteLength 4800 exceeds"},
        {"acc_neg.glb", TRI_JSON(",\"byteOffset\":-4", "36", "48", "3"), "'byteOffset' must be an integer"},
        {"acc_frac.glb", TRI_JSON("", "36", "48", "2.5"), "'count' must be a positive integer"},
        {"extreq.glb", "{\"asset\":{\"version\":\"2.0\"},\"extensionsRequired\":[\"KHR_draco_mesh_compression\"]}",
         "requires extension 'KHR_draco_mesh_compression'"},
        {"badnum.glb", "{\"asset\":{\"version\":\"2.0\"},\"x\":01}", "',' or '}' expected"},
        {"hugenum.glb", "{\"asset\":{\"version\":\"2.0\"},\"x\":1e400}", "number out of range"},
        {"ctrl.glb", "{\"asset\":{\"version\":\"2.0\x01\"}}", "control character"},
        {"utf8.glb", "{\"asset\":{\"version\":\"2.0\xff\"}}", "invalid UTF-8"},
        {"surrogate.glb", "{\"asset\":{\"version\":\"\\ud800\"}}", "unpaired surrogate"},
        {"comma.glb", "{\"asset\":{\"version\":\"2.0\"},}", "object key"},
        {"unterminated.glb", "{\"asset\":{\"version\":\"2.0", "unterminated string"},
    };
    for (size_t i = 0; i < sizeof cases / sizeof cases[0]; i++) {
        make_glb(&glb, cases[i].json, &bin);
        expect_fail(ctx, cases[i].name, glb.d, glb.n, cases[i].where);
    }
    char deep[512];
    size_t dn = (size_t)snprintf(deep, sizeof deep, "{\"asset\":");
    for (int i = 0; i < 200; i++) deep[dn++] = '[';
    for (int i = 0; i < 200; i++) deep[dn++] = ']';
    deep[dn++] = '}';
    deep[dn] = 0;
    make_glb(&glb, deep, &bin);
    expect_fail(ctx, "deep.glb", glb.d, glb.n, "nesting too deep");
    /* index out of range: reported at the index's byte offset */
    tri_bin(&bin, 3, 0);
    make_glb(&glb, TRI_JSON("", "36", "48", "3"), &bin);
    char where[80];
    snprintf(where, sizeof where, "offset %zu: index 3 out of range", glb.n - 4);
    expect_fail(ctx, "index.glb", glb.d, glb.n, where);
    /* NaN position */
    tri_bin(&bin, 2, NAN);
    make_glb(&glb, TRI_JSON("", "36", "48", "3"), &bin);
    snprintf(where, sizeof where, "offset %zu: POSITION 0 is not finite", glb.n - 48);
    expect_fail(ctx, "nan.glb", glb.d, glb.n, where);
    /* no BIN chunk, external buffer, no triangles */
    tri_bin(&bin, 2, 0);
    make_glb(&glb, TRI_JSON("", "36", "48", "3"), NULL);
    expect_fail(ctx, "nobin.glb", glb.d, glb.n, "no BIN chunk");
    const char *ext = "{\"asset\":{\"version\":\"2.0\"},\"meshes\":[{\"primitives\":[{\"attributes\":{\"POSITION\":0}}]}],"
                      "\"accessors\":[{\"bufferView\":0,\"componentType\":5126,\"count\":3,\"type\":\"VEC3\"}],"
                      "\"bufferViews\":[{\"buffer\":0,\"byteLength\":36}],\"buffers\":[{\"byteLength\":36,\"uri\":\"x.bin\"}]}";
    make_glb(&glb, ext, &bin);
    expect_fail(ctx, "uri.glb", glb.d, glb.n, "only the GLB's own BIN chunk");
    const char *lines = "{\"asset\":{\"version\":\"2.0\"},\"meshes\":[{\"primitives\":[{\"attributes\":{\"POSITION\":0},\"mode\":1}]}]}";
    make_glb(&glb, lines, &bin);
    expect_fail(ctx, "lines.glb", glb.d, glb.n, "no TRIANGLES primitive");
    const char *badidx = "{\"asset\":{\"version\":\"2.0\"},\"meshes\":[{\"primitives\":[{\"attributes\":{\"POSITION\":7}}]}]}";
    make_glb(&glb, badidx, &bin);
    expect_fail(ctx, "accidx.glb", glb.d, glb.n, "POSITION: accessor index out of range");
}

/* parses the JSON text in user and frees the result; each failure is checked */
static strata_status json_parse_op(strata_context *ctx, void *user) {
    const char *text = user;
    strata_json *v = NULL;
    strata_status s = strata_json_parse(ctx, "t", text, strlen(text), 0, &v);
    if (s == STRATA_OK) strata_json_free(v);
    else CHECK(s == STRATA_ERR_NOMEM);
    return s;
}

static void test_json(strata_context *ctx) {
    strata_json *v = NULL;
    const char *t = " {\"a\": [1, -2.5e1, true, false, null, \"x\\u00e9\\ud83d\\ude00\\n\"], \"b\": {}} ";
    CHECK_OK(ctx, strata_json_parse(ctx, "t", t, strlen(t), 0, &v));
    if (v) {
        const strata_json *a = strata_json_get(v, "a");
        uint64_t u;
        CHECK(a && a->length == 6 && strata_json_uint(strata_json_at(a, 0), 10, &u) && u == 1);
        CHECK(strata_json_at(a, 1)->number == -25.0 && !strata_json_uint(strata_json_at(a, 1), 100, &u));
        CHECK(strata_json_at(a, 2)->boolean == 1 && strata_json_at(a, 4)->type == STRATA_JSON_NULL);
        CHECK(strcmp(strata_json_str(strata_json_at(a, 5)), "x\xc3\xa9\xf0\x9f\x98\x80\n") == 0);
        CHECK(strata_json_at(a, 1)->offset == 11);
        CHECK(strata_json_get(v, "b")->type == STRATA_JSON_OBJECT && strata_json_get(v, "zz") == NULL);
        strata_json_free(v);
    }
    const char *bad[] = {"", "[1,]", "[01]", "[1.]", "[.5]", "{\"a\" 1}", "[\"\\x\"]", "tru", "[1e]", "\"abc", "[-]", "[1 2]", "{1:2}"};
    for (size_t i = 0; i < sizeof bad / sizeof bad[0]; i++) {
        v = (strata_json *)1;
        strata_status s = strata_json_parse(ctx, "bad", bad[i], strlen(bad[i]), 100, &v);
        CHECK(s == STRATA_ERR_PARSE && v == NULL && strstr(strata_last_error(ctx), "bad: offset 1"));
    }
    /* out of memory anywhere while parsing: an error, never a crash or a leak */
    CHECK(test_survives_oom(ctx, 199, json_parse_op, (void *)t));
    strata_strbuf b;
    strata_strbuf_init(&b);
    strata_strbuf_json_string(&b, "a\"b\\c\n");
    strata_strbuf_puts(&b, " ");
    strata_strbuf_float(&b, 0.1f);
    strata_strbuf_puts(&b, " ");
    strata_strbuf_double(&b, 1e300);
    CHECK(b.data && strcmp(b.data, "\"a\\\"b\\\\c\\u000a\" 0.1 1e+300") == 0);
    strata_strbuf_free(&b);
}

/* reads the GLB at path user: a success must be the whole cube */
static strata_status read_op(strata_context *ctx, void *user) {
    strata_geo *r = NULL;
    strata_status s = strata_glb_read(ctx, user, &r);
    if (s == STRATA_OK) CHECK(r && r->nfaces == 12);
    strata_geo_release(r);
    return s;
}

typedef struct write_job { const strata_geo *g; const char *path; } write_job;

static strata_status write_op(strata_context *ctx, void *user) {
    const write_job *job = user;
    return strata_glb_write(ctx, job->g, job->path);
}


/* Material masks (issue 12): "mask" as COLOR_1 with its channel names in the
 * primitive's extras, "_x" float point attributes as application-specific
 * attributes, all read back; and a foreign file's "_X" attribute. */
static void test_masks(strata_context *ctx) {
    for (int vertex_uv = 0; vertex_uv < 2; vertex_uv++) {
        strata_geo *g = cube(ctx, vertex_uv), *r = NULL;
        float *mask = strata_geo_add(ctx, g, STRATA_POINT, "mask", STRATA_FLOAT, 4);
        float *wet = strata_geo_add(ctx, g, STRATA_POINT, "_wetness", STRATA_FLOAT, 1);
        float *flow = strata_geo_add(ctx, g, STRATA_POINT, "_FLOW", STRATA_FLOAT, 2);
        float *clash = strata_geo_add(ctx, g, STRATA_POINT, "_flow", STRATA_FLOAT, 3);
        int32_t *iattr = strata_geo_add(ctx, g, STRATA_POINT, "_count", STRATA_INT, 1);
        for (int i = 0; i < 8; i++) {
            for (int k = 0; k < 4; k++) mask[4 * i + k] = (float)(i + k) / 5.0f - 0.2f; /* some outside [0, 1] */
            wet[i] = 3.5f * i - 2;
            flow[2 * i] = (float)i;
            flow[2 * i + 1] = -1;
            clash[3 * i] = 9;
            iattr[i] = i;
        }
        static const char *labels[] = {"mask:sand", "mask:moss", "mask:rock", "mask:wet", "_wetness:damp"};
        for (int k = 0; k < 5; k++) ((int32_t *)strata_geo_add(ctx, g, STRATA_DETAIL, labels[k], STRATA_INT, 1))[0] = k % 4;
        CHECK(strata_glb_writes(g, strata_geo_find(g, STRATA_POINT, "mask")));
        CHECK(strata_glb_writes(g, strata_geo_find(g, STRATA_POINT, "_wetness")));
        CHECK(strata_glb_writes(g, strata_geo_find(g, STRATA_POINT, "_FLOW")));
        CHECK(!strata_glb_writes(g, strata_geo_find(g, STRATA_POINT, "_flow")));  /* the same semantic, second */
        CHECK(!strata_glb_writes(g, strata_geo_find(g, STRATA_POINT, "_count"))); /* glTF has no int32 attributes */
        CHECK(strata_glb_writes(g, strata_geo_find(g, STRATA_DETAIL, "mask:wet")));
        const char *path = test_path(vertex_uv ? "masks_split.glb" : "masks.glb");
        CHECK_OK(ctx, strata_glb_write(ctx, g, path));
        validate_paths[nvalidate++] = strdup(path);
        size_t n = 0;
        unsigned char *t = test_slurp(path, &n);
        CHECK(t && memmem(t, n, "\"COLOR_1\":", 10) && memmem(t, n, "\"_WETNESS\":", 11) && memmem(t, n, "\"_FLOW\":", 8));
        const char *ex = "\"extras\":{\"strata_masks\":{\"COLOR_1\":[\"sand\",\"moss\",\"rock\",\"wet\"],\"_WETNESS\":[\"damp\"]},"
                         "\"strata_names\":{\"_WETNESS\":\"_wetness\"}}";
        CHECK(t && memmem(t, n, ex, strlen(ex)));
        free(t);
        CHECK_OK(ctx, strata_glb_read(ctx, path, &r));
        if (r) {
            const strata_attr *m = strata_geo_find(r, STRATA_POINT, "mask"), *w = strata_geo_find(r, STRATA_POINT, "_wetness"),
                              *f = strata_geo_find(r, STRATA_POINT, "_FLOW");
            CHECK(m && m->components == 4 && w && w->components == 1 && f && f->components == 2);
            CHECK(!strata_geo_find(r, STRATA_POINT, "_WETNESS"));
            const float *P0 = strata_geo_P(g), *P1 = strata_geo_P(r);
            for (size_t v = 0; m && w && f && v < r->npoints; v++) {
                int i = 0; /* the source point at this position */
                while (i < 7 && memcmp(P0 + 3 * i, P1 + 3 * v, 12) != 0) i++;
                for (int k = 0; k < 4; k++) {
                    float want = mask[4 * i + k] < 0 ? 0 : mask[4 * i + k] > 1 ? 1 : mask[4 * i + k];
                    CHECK(((const float *)m->data->data)[4 * v + (size_t)k] == want);
                }
                CHECK(((const float *)w->data->data)[v] == wet[i]);
                CHECK(((const float *)f->data->data)[2 * v] == flow[2 * i]);
            }
            for (int k = 0; k < 5; k++) {
                const strata_attr *d = strata_geo_find(r, STRATA_DETAIL, labels[k]);
                CHECK(d && d->type == STRATA_INT && ((const int32_t *)d->data->data)[0] == k % 4);
            }
            strata_geo_release(r);
        }
        strata_geo_release(g);
    }

    /* a mask without "Cd": COLOR_1 needs a COLOR_0 (spec 3.7.2.1), a white
     * filler that reads back as no "Cd" */
    strata_geo *nc = test_cube(ctx), *rn = NULL;
    float *nm = strata_geo_add(ctx, nc, STRATA_POINT, "mask", STRATA_FLOAT, 4);
    for (int i = 0; i < 32; i++) nm[i] = 0.25f;
    const char *pn = test_path("mask_no_cd.glb");
    CHECK_OK(ctx, strata_glb_write(ctx, nc, pn));
    validate_paths[nvalidate++] = strdup(pn);
    CHECK_OK(ctx, strata_glb_read(ctx, pn, &rn));
    CHECK(rn && !strata_geo_find(rn, STRATA_POINT, "Cd") && strata_geo_find(rn, STRATA_POINT, "mask"));
    strata_geo_release(rn);
    strata_geo_release(nc);

    /* a foreign file: a ubyte _TEMPERATURE, a MAT2 _M (skipped), COLOR_1 VEC3 */
    bb bin = {{0}, 0}, glb;
    tri_bin(&bin, 2, 0);
    for (int i = 0; i < 3; i++) bin.d[bin.n++] = (unsigned char)(10 * i);
    bin.d[bin.n++] = 0;
    for (int i = 0; i < 9; i++) b_f32(&bin, 0.5f);
    const char *js =
        "{\"asset\":{\"version\":\"2.0\"},\"meshes\":[{\"primitives\":[{\"attributes\":{\"POSITION\":0,\"_TEMPERATURE\":2,"
        "\"_M\":3,\"COLOR_1\":4},\"indices\":1,\"extras\":{\"strata_masks\":{\"COLOR_1\":[\"a\",\"\",7]},"
        "\"strata_names\":{\"_M\":\"P\"}}}]}],"
        "\"accessors\":[{\"bufferView\":0,\"componentType\":5126,\"count\":3,\"type\":\"VEC3\"},"
        "{\"bufferView\":1,\"componentType\":5125,\"count\":3,\"type\":\"SCALAR\"},"
        "{\"bufferView\":2,\"componentType\":5121,\"count\":3,\"type\":\"SCALAR\"},"
        "{\"bufferView\":3,\"componentType\":5126,\"count\":3,\"type\":\"MAT2\"},"
        "{\"bufferView\":3,\"componentType\":5126,\"count\":3,\"type\":\"VEC3\"}],"
        "\"bufferViews\":[{\"buffer\":0,\"byteLength\":36},{\"buffer\":0,\"byteOffset\":36,\"byteLength\":12},"
        "{\"buffer\":0,\"byteOffset\":48,\"byteLength\":3},{\"buffer\":0,\"byteOffset\":52,\"byteLength\":36}],"
        "\"buffers\":[{\"byteLength\":88}]}";
    make_glb(&glb, js, &bin);
    strata_geo *g = NULL;
    CHECK_OK(ctx, strata_glb_read(ctx, test_write("foreign.glb", glb.d, glb.n), &g));
    if (g) {
        const strata_attr *t = strata_geo_find(g, STRATA_POINT, "_TEMPERATURE"), *m = strata_geo_find(g, STRATA_POINT, "mask");
        CHECK(t && t->components == 1 && ((const float *)t->data->data)[2] == 20.0f);
        CHECK(!strata_geo_find(g, STRATA_POINT, "_M"));
        CHECK(m && m->components == 3 && ((const float *)m->data->data)[4] == 0.5f);
        size_t details = 0; /* "" and 7 are no labels */
        for (size_t i = 0; i < g->nattrs; i++) details += g->attrs[i].cls == STRATA_DETAIL;
        CHECK(strata_geo_find(g, STRATA_DETAIL, "mask:a") && details == 1);
        strata_geo_release(g);
    }
}

static void test_oom(strata_context *ctx) {
    strata_geo *g = cube(ctx, 1);
    const char *path = test_path("oom.glb");
    CHECK_OK(ctx, strata_glb_write(ctx, g, path));
    CHECK(test_survives_oom(ctx, 599, read_op, (void *)path));
    write_job job = {g, path};
    CHECK(test_survives_oom(ctx, 599, write_op, &job));
    strata_geo_release(g);
}

int main(void) {
    strata_context *ctx = strata_context_new();
    strata_context_set_warn(ctx, NULL, NULL);
    test_round_trip(ctx);
    test_split(ctx);
    test_hand_built(ctx);
    test_json(ctx);
    test_masks(ctx);
    test_oom(ctx);
    const char *validator = getenv("STRATA_GLTF_VALIDATOR");
    if (validator && *validator) {
        char cmd[8192];
        size_t k = (size_t)snprintf(cmd, sizeof cmd, "node '%s'", validator);
        for (int i = 0; i < nvalidate; i++) k += (size_t)snprintf(cmd + k, sizeof cmd - k, " '%s'", validate_paths[i]);
        CHECK(system(cmd) == 0);
    }
    strata_context_release(ctx);
    return test_finish();
}
