/* Preview renderer: framing, background, colour, orientation of the image,
 * determinism across thread counts, argument errors, PNG output. */
#define _POSIX_C_SOURCE 200809L
#include "testutil.h"
#include "io/io.h"
#include "ray/ray.h"
#include <stdlib.h>
#include <string.h>

static strata_geo *make_box(strata_context *ctx, const float lo[3], const float hi[3]) {
    float P[8 * 3];
    for (int i = 0; i < 8; i++) {
        P[3 * i + 0] = (i & 1) ? hi[0] : lo[0];
        P[3 * i + 1] = (i & 2) ? hi[1] : lo[1];
        P[3 * i + 2] = (i & 4) ? hi[2] : lo[2];
    }
    /* Outward, counter-clockwise seen from outside. */
    static const uint32_t tris[12 * 3] = {
        0, 2, 3, 0, 3, 1,  /* -Z */
        4, 5, 7, 4, 7, 6,  /* +Z */
        0, 4, 6, 0, 6, 2,  /* -X */
        1, 3, 7, 1, 7, 5,  /* +X */
        0, 1, 5, 0, 5, 4,  /* -Y */
        2, 6, 7, 2, 7, 3,  /* +Y */
    };
    strata_geo *g = NULL;
    CHECK_OK(ctx, strata_mesh_from_triangles(ctx, P, 8, tris, 12, &g));
    return g;
}

/* Latitude/longitude sphere with point normals. */
static strata_geo *make_sphere(strata_context *ctx, float cx, float cy, float cz, float r, int slices, int stacks) {
    size_t np = (size_t)(slices + 1) * (size_t)(stacks + 1), nt = (size_t)slices * (size_t)stacks * 2;
    float *P = malloc(np * 12);
    uint32_t *T = malloc(nt * 12);
    for (int j = 0; j <= stacks; j++)
        for (int i = 0; i <= slices; i++) {
            double theta = 3.14159265358979323846 * j / stacks, phi = 2 * 3.14159265358979323846 * i / slices;
            float *p = P + 3 * (j * (slices + 1) + i);
            p[0] = cx + r * (float)(sin(theta) * cos(phi));
            p[1] = cy + r * (float)cos(theta);
            p[2] = cz - r * (float)(sin(theta) * sin(phi));
        }
    size_t t = 0;
    for (int j = 0; j < stacks; j++)
        for (int i = 0; i < slices; i++) {
            uint32_t a = (uint32_t)(j * (slices + 1) + i), b = a + 1, c = a + (uint32_t)slices + 1, d = c + 1;
            T[3 * t] = a; T[3 * t + 1] = c; T[3 * t + 2] = d; t++;
            T[3 * t] = a; T[3 * t + 1] = d; T[3 * t + 2] = b; t++;
        }
    strata_geo *g = NULL;
    CHECK_OK(ctx, strata_mesh_from_triangles(ctx, P, np, T, nt, &g));
    if (g) CHECK_OK(ctx, strata_geo_compute_normals(ctx, g));
    free(P);
    free(T);
    return g;
}

/* A rolling height field in XZ made of quads (exercises triangulation). */
static strata_geo *make_terrain(strata_context *ctx, int cells, float size, float y0) {
    size_t side = (size_t)cells + 1, np = side * side, nf = (size_t)cells * (size_t)cells;
    strata_geo *g = strata_geo_new(STRATA_MESH, np);
    float *P = strata_geo_P_write(g);
    for (size_t j = 0; j < side; j++)
        for (size_t i = 0; i < side; i++) {
            float x = size * ((float)i / cells - 0.5f), z = size * ((float)j / cells - 0.5f);
            float *p = P + 3 * (j * side + i);
            p[0] = x;
            p[1] = y0 + 0.35f * sinf(1.3f * x) * cosf(0.9f * z) + 0.15f * sinf(3.1f * x + 2.0f * z);
            p[2] = z;
        }
    uint32_t *fs = malloc((nf + 1) * 4), *cp = malloc(nf * 16);
    size_t f = 0;
    for (size_t j = 0; j < (size_t)cells; j++)
        for (size_t i = 0; i < (size_t)cells; i++, f++) {
            uint32_t a = (uint32_t)(j * side + i);
            fs[f] = (uint32_t)(4 * f);
            /* counter-clockwise seen from +Y */
            cp[4 * f] = a; cp[4 * f + 1] = a + (uint32_t)side; cp[4 * f + 2] = a + (uint32_t)side + 1;
            cp[4 * f + 3] = a + 1;
        }
    fs[nf] = (uint32_t)(4 * nf);
    CHECK_OK(ctx, strata_geo_set_faces(ctx, g, nf, fs, cp, 4 * nf));
    CHECK_OK(ctx, strata_geo_compute_normals(ctx, g));
    free(fs);
    free(cp);
    return g;
}

static void paint(strata_context *ctx, strata_geo *g, float r, float gr, float b) {
    float *cd = strata_geo_add(ctx, g, STRATA_POINT, "Cd", STRATA_FLOAT, 3);
    CHECK(cd != NULL);
    if (!cd) return;
    for (size_t i = 0; i < g->npoints; i++) { cd[3 * i] = r; cd[3 * i + 1] = gr; cd[3 * i + 2] = b; }
}

static const unsigned char *pixel(const unsigned char *rgb, int w, int x, int y) { return rgb + 3 * ((size_t)y * w + x); }
static int same_pixel(const unsigned char *a, const unsigned char *b) { return memcmp(a, b, 3) == 0; }

static void test_box(strata_context *ctx) {
    float lo[3] = {-1, -0.5f, -0.8f}, hi[3] = {1, 0.7f, 0.6f};
    strata_geo *box = make_box(ctx, lo, hi);
    const strata_geo *list[1] = {box};
    strata_preview_opts o = {.width = 160, .height = 90, .azimuth_deg = 0, .elevation_deg = 0, .use_colour = 0};
    unsigned char *img = NULL, *sky = NULL;
    int w = 0, h = 0, sw = 0, sh = 0;
    CHECK_OK(ctx, strata_render_preview(ctx, list, 1, &o, &img, &w, &h));
    CHECK_OK(ctx, strata_render_preview(ctx, NULL, 0, &o, &sky, &sw, &sh)); /* documented: sky only */
    CHECK(w == 160 && h == 90 && sw == 160 && sh == 90);
    if (img && sky) {
        CHECK(!same_pixel(pixel(img, w, w / 2, h / 2), pixel(sky, w, w / 2, h / 2)));
        CHECK(same_pixel(pixel(img, w, 0, 0), pixel(sky, w, 0, 0)));
        CHECK(same_pixel(pixel(img, w, w - 1, h - 1), pixel(sky, w, w - 1, h - 1)));
        /* The sky is a vertical gradient: lighter toward the bottom, bluish on top. */
        const unsigned char *top = pixel(sky, w, 0, 0), *bottom = pixel(sky, w, 0, h - 1);
        CHECK(top[2] > top[0]);
        CHECK(bottom[0] > top[0]);
        /* Framed: something of the box in every quarter around the centre,
         * nothing on the image border. */
        int border_hits = 0;
        for (int x = 0; x < w; x++)
            border_hits += !same_pixel(pixel(img, w, x, 0), pixel(sky, w, x, 0)) +
                           !same_pixel(pixel(img, w, x, h - 1), pixel(sky, w, x, h - 1));
        CHECK(border_hits == 0);
        CHECK(!same_pixel(pixel(img, w, w / 2 - 10, h / 2 - 10), pixel(sky, w, w / 2 - 10, h / 2 - 10)));
        CHECK(!same_pixel(pixel(img, w, w / 2 + 10, h / 2 + 10), pixel(sky, w, w / 2 + 10, h / 2 + 10)));
    }
    strata_free(img);
    strata_free(sky);

    /* Defaults: 1280 x 720. Point clouds and face-less meshes are skipped. */
    strata_geo *cloud = strata_geo_new(STRATA_POINTS, 10);
    const strata_geo *only_cloud[1] = {cloud};
    img = NULL;
    CHECK_OK(ctx, strata_render_preview(ctx, only_cloud, 1, NULL, &img, &w, &h));
    CHECK(w == 1280 && h == 720);
    strata_free(img);
    strata_geo_release(cloud);
    strata_geo_release(box);
}

static void test_threads_identical(strata_context *ctx) {
    strata_geo *sphere = make_sphere(ctx, 0, 0.3f, 0, 1.0f, 96, 48);
    strata_geo *ground = make_terrain(ctx, 120, 6.0f, -0.9f);
    const strata_geo *list[2] = {sphere, ground};
    strata_preview_opts o = {.width = 320, .height = 200, .azimuth_deg = 0, .elevation_deg = 0, .use_colour = 0};
    unsigned char *a = NULL, *b = NULL, *c = NULL;
    int w, h;
    strata_context_set_threads(ctx, 1);
    CHECK_OK(ctx, strata_render_preview(ctx, list, 2, &o, &a, &w, &h));
    strata_context_set_threads(ctx, 2);
    CHECK_OK(ctx, strata_render_preview(ctx, list, 2, &o, &b, &w, &h));
    strata_context_set_threads(ctx, 7);
    CHECK_OK(ctx, strata_render_preview(ctx, list, 2, &o, &c, &w, &h));
    CHECK(a && b && memcmp(a, b, (size_t)w * h * 3) == 0);
    CHECK(a && c && memcmp(a, c, (size_t)w * h * 3) == 0);
    strata_free(a);
    strata_free(b);
    strata_free(c);
    strata_context_set_threads(ctx, 0);
    strata_geo_release(sphere);
    strata_geo_release(ground);
}

static void test_colour(strata_context *ctx) {
    strata_geo *sphere = make_sphere(ctx, 0, 0, 0, 1.0f, 48, 24);
    paint(ctx, sphere, 0.9f, 0.05f, 0.05f);
    const strata_geo *list[1] = {sphere};
    strata_preview_opts o = {.width = 128, .height = 96, .azimuth_deg = 0, .elevation_deg = 0, .use_colour = 1};
    unsigned char *img = NULL;
    int w, h;
    CHECK_OK(ctx, strata_render_preview(ctx, list, 1, &o, &img, &w, &h));
    if (img) {
        const unsigned char *p = pixel(img, w, w / 2, h / 2);
        CHECK(p[0] > 80 && p[0] > 2 * p[1] && p[0] > 2 * p[2]);
    }
    strata_free(img);
    /* use_colour = 0 ignores "Cd": a neutral clay. */
    o.use_colour = 0;
    img = NULL;
    CHECK_OK(ctx, strata_render_preview(ctx, list, 1, &o, &img, &w, &h));
    if (img) {
        const unsigned char *p = pixel(img, w, w / 2, h / 2);
        CHECK(p[0] < 2 * p[1] && p[0] < 2 * p[2]);
    }
    strata_free(img);

    /* Face colours (constant per face) are used too. */
    float lo[3] = {-1, -1, -1}, hi[3] = {1, 1, 1};
    strata_geo *box = make_box(ctx, lo, hi);
    float *cd = strata_geo_add(ctx, box, STRATA_FACE, "Cd", STRATA_FLOAT, 3);
    CHECK(cd != NULL);
    for (size_t f = 0; cd && f < box->nfaces; f++) { cd[3 * f] = 0.05f; cd[3 * f + 1] = 0.1f; cd[3 * f + 2] = 0.9f; }
    const strata_geo *boxes[1] = {box};
    o.use_colour = 1;
    img = NULL;
    CHECK_OK(ctx, strata_render_preview(ctx, boxes, 1, &o, &img, &w, &h));
    if (img) {
        const unsigned char *p = pixel(img, w, w / 2, h / 2);
        CHECK(p[2] > 80 && p[2] > 2 * p[0] && p[2] > p[1]);
    }
    strata_free(img);
    strata_geo_release(box);

    /* Per-corner "N" holding the same normals shades exactly like point "N". */
    strata_geo *corner = strata_geo_clone(sphere);
    float *vn = strata_geo_add(ctx, corner, STRATA_VERTEX, "N", STRATA_FLOAT, 3);
    const strata_attr *pn = strata_geo_find(sphere, STRATA_POINT, "N");
    CHECK(vn && pn);
    if (vn && pn) {
        const uint32_t *cp = strata_geo_corners(sphere);
        const float *src = pn->data->data;
        for (size_t c = 0; c < sphere->ncorners; c++) memcpy(vn + 3 * c, src + 3 * cp[c], 12);
    }
    strata_geo_remove(corner, STRATA_POINT, "N");
    const strata_geo *with_point[1] = {sphere}, *with_corner[1] = {corner};
    unsigned char *a = NULL, *b = NULL;
    CHECK_OK(ctx, strata_render_preview(ctx, with_point, 1, &o, &a, &w, &h));
    CHECK_OK(ctx, strata_render_preview(ctx, with_corner, 1, &o, &b, &w, &h));
    CHECK(a && b && memcmp(a, b, (size_t)w * h * 3) == 0);
    strata_free(a);
    strata_free(b);
    strata_geo_release(corner);
    strata_geo_release(sphere);
}

/* Red box on +X, green box on +Y, seen from the front (azimuth 360 = 0):
 * red must be right of centre and green above it (image not mirrored or flipped). */
static void test_orientation(strata_context *ctx) {
    float rlo[3] = {1.5f, -0.5f, -0.5f}, rhi[3] = {2.5f, 0.5f, 0.5f};
    float glo[3] = {-0.5f, 1.5f, -0.5f}, ghi[3] = {0.5f, 2.5f, 0.5f};
    float clo[3] = {-0.5f, -0.5f, -0.5f}, chi[3] = {0.5f, 0.5f, 0.5f};
    strata_geo *red = make_box(ctx, rlo, rhi), *green = make_box(ctx, glo, ghi), *grey = make_box(ctx, clo, chi);
    paint(ctx, red, 1, 0, 0);
    paint(ctx, green, 0, 1, 0);
    const strata_geo *list[3] = {red, green, grey};
    float views[2][2] = {{360.0f, 10.0f}, {0.0f, 0.0f}}; /* front, and the default 35/35 */
    for (int v = 0; v < 2; v++) {
        strata_preview_opts o = {.width = 200, .height = 150, .azimuth_deg = views[v][0], .elevation_deg = views[v][1], .use_colour = 1};
        unsigned char *img = NULL;
        int w, h;
        CHECK_OK(ctx, strata_render_preview(ctx, list, 3, &o, &img, &w, &h));
        if (!img) continue;
        double rx = 0, rn = 0, gy = 0, gn = 0;
        for (int y = 0; y < h; y++)
            for (int x = 0; x < w; x++) {
                const unsigned char *p = pixel(img, w, x, y);
                if (p[0] > 60 && p[0] > 3 * p[1] && p[0] > 3 * p[2]) { rx += x; rn++; }
                if (p[1] > 60 && p[1] > 3 * p[0] && p[1] > 3 * p[2]) { gy += y; gn++; }
            }
        CHECK(rn > 100 && gn > 100);
        if (rn > 0) CHECK(rx / rn > w * 0.6);
        if (gn > 0) CHECK(gy / gn < h * 0.4);
        strata_free(img);
    }
    strata_geo_release(red);
    strata_geo_release(green);
    strata_geo_release(grey);
}

typedef struct preview_job {
    const strata_geo *const *list; /* one geometry */
    const strata_preview_opts *opts;
    int failures;
} preview_job;

/* renders the preview and frees the image */
static strata_status preview_op(strata_context *ctx, void *user) {
    preview_job *job = user;
    unsigned char *img = NULL;
    int w, h;
    strata_status s = strata_render_preview(ctx, job->list, 1, job->opts, &img, &w, &h);
    strata_free(img);
    if (s != STRATA_OK) job->failures++;
    return s;
}

static void test_errors(strata_context *ctx) {
    float lo[3] = {0, 0, 0}, hi[3] = {1, 1, 1};
    strata_geo *box = make_box(ctx, lo, hi);
    const strata_geo *list[1] = {box};
    unsigned char *img = (unsigned char *)1;
    int w = 5, h = 5;
    strata_preview_opts big = {.width = 9000, .height = 100, .azimuth_deg = 0, .elevation_deg = 0, .use_colour = 0};
    CHECK(strata_render_preview(ctx, list, 1, &big, &img, &w, &h) == STRATA_ERR_INVALID);
    CHECK(img == NULL && w == 0 && h == 0);
    strata_preview_opts negative = {.width = -1, .height = 100, .azimuth_deg = 0, .elevation_deg = 0, .use_colour = 0};
    CHECK(strata_render_preview(ctx, list, 1, &negative, &img, &w, &h) == STRATA_ERR_INVALID);
    const strata_geo *nulls[1] = {NULL};
    CHECK(strata_render_preview(ctx, nulls, 1, NULL, &img, &w, &h) == STRATA_ERR_INVALID);

    strata_geo *bad = strata_geo_clone(box);
    strata_geo_P_write(bad)[4] = NAN;
    const strata_geo *badlist[1] = {bad};
    CHECK(strata_render_preview(ctx, badlist, 1, NULL, &img, &w, &h) == STRATA_ERR_INVALID);
    strata_geo_release(bad);

    uint64_t cap = strata_context_memory_cap(ctx);
    strata_context_set_memory_cap(ctx, 10000);
    CHECK(strata_render_preview(ctx, list, 1, NULL, &img, &w, &h) == STRATA_ERR_LIMIT);
    strata_context_set_memory_cap(ctx, cap);

    /* Out of memory at each allocation in turn: an error, never a crash. */
    strata_preview_opts small = {.width = 32, .height = 18, .azimuth_deg = 0, .elevation_deg = 0, .use_colour = 0};
    preview_job job = {list, &small, 0};
    strata_context_set_threads(ctx, 1); /* the failure switch is per thread */
    int ok = test_survives_oom(ctx, 99, preview_op, &job);
    strata_context_set_threads(ctx, 0);
    CHECK(ok && job.failures > 0);
    strata_geo_release(box);
}

/* A whole scene written as PNG: read back for size; kept in the scratch dir to look at. */
static void test_png_output(strata_context *ctx) {
    strata_geo *sphere = make_sphere(ctx, -0.6f, 0.4f, 0.2f, 0.8f, 64, 32);
    strata_geo *ground = make_terrain(ctx, 80, 6.0f, -0.8f);
    float lo[3] = {1.0f, -0.7f, -1.2f}, hi[3] = {1.8f, 1.4f, -0.4f};
    strata_geo *tower = make_box(ctx, lo, hi);
    paint(ctx, tower, 0.85f, 0.3f, 0.1f);
    const strata_geo *list[3] = {sphere, ground, tower};
    strata_preview_opts o = {.width = 640, .height = 360, .azimuth_deg = 0, .elevation_deg = 0, .use_colour = 1};
    const char *path = test_path("scene.png");
    CHECK_OK(ctx, strata_preview_png(ctx, list, 3, &o, path));
    int w = 0, h = 0;
    float *grey = NULL;
    CHECK_OK(ctx, strata_png_read_grey(ctx, path, &w, &h, &grey));
    CHECK(w == 640 && h == 360);
    strata_free(grey);
    strata_preview_opts front = {.width = 640, .height = 360, .azimuth_deg = 360.0f, .elevation_deg = 10.0f, .use_colour = 1};
    CHECK_OK(ctx, strata_preview_png(ctx, list, 3, &front, test_path("scene-front.png")));
    printf("preview images: %s (and scene-front.png)\n", path);
    CHECK(strata_preview_png(ctx, list, 3, &o, test_path("missing/dir/x.png")) == STRATA_ERR_IO);
    strata_geo_release(sphere);
    strata_geo_release(ground);
    strata_geo_release(tower);
}

int main(void) {
    strata_context *ctx = strata_context_new();
    test_box(ctx);
    test_threads_identical(ctx);
    test_colour(ctx);
    test_orientation(ctx);
    test_errors(ctx);
    test_png_output(ctx);
    strata_context_release(ctx);
    return test_finish();
}
