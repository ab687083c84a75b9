/* The artist's preview (runtime/ray/preview.c), read back through
 * strata_render_preview's pixels: framing fills the image, the map view is
 * top-down and square, the sun's shadows fall where its angles say, AO and
 * exposure act as documented, false colour gives the ramp's colours at known
 * pixels, target/distance place the camera, the bytes do not depend on the
 * thread count, and bad options are errors. */
#define _POSIX_C_SOURCE 200809L
#include "testutil.h"
#include "ray/ray.h"
#include <stdlib.h>
#include <string.h>

/* A flat square of side size at height y, cells x cells quads, counter-clockwise
 * seen from +Y, point normals +Y. */
static strata_geo *make_plane(strata_context *ctx, float size, int cells, float y) {
    size_t side = (size_t)cells + 1, np = side * side, nf = (size_t)cells * (size_t)cells;
    strata_geo *g = strata_geo_new(STRATA_MESH, np);
    float *P = strata_geo_P_write(g);
    for (size_t j = 0; j < side; j++)
        for (size_t i = 0; i < side; i++) {
            float *p = P + 3 * (j * side + i);
            p[0] = size * ((float)i / (float)cells - 0.5f);
            p[1] = y;
            p[2] = size * ((float)j / (float)cells - 0.5f);
        }
    uint32_t *fs = malloc((nf + 1) * 4), *cp = malloc(nf * 16);
    size_t f = 0;
    for (size_t j = 0; j < (size_t)cells; j++)
        for (size_t i = 0; i < (size_t)cells; i++, f++) {
            uint32_t a = (uint32_t)(j * side + i);
            fs[f] = (uint32_t)(4 * f);
            cp[4 * f] = a;
            cp[4 * f + 1] = a + (uint32_t)side;
            cp[4 * f + 2] = a + (uint32_t)side + 1;
            cp[4 * f + 3] = a + 1;
        }
    fs[nf] = (uint32_t)(4 * nf);
    CHECK_OK(ctx, strata_geo_set_faces(ctx, g, nf, fs, cp, 4 * nf));
    CHECK_OK(ctx, strata_geo_compute_normals(ctx, g));
    free(fs);
    free(cp);
    return g;
}

static strata_geo *make_box(strata_context *ctx, const float lo[3], const float hi[3]) {
    float P[8 * 3];
    for (int i = 0; i < 8; i++) {
        P[3 * i + 0] = (i & 1) ? hi[0] : lo[0];
        P[3 * i + 1] = (i & 2) ? hi[1] : lo[1];
        P[3 * i + 2] = (i & 4) ? hi[2] : lo[2];
    }
    static const uint32_t tris[12 * 3] = {
        0, 2, 3, 0, 3, 1, 4, 5, 7, 4, 7, 6, 0, 4, 6, 0, 6, 2,
        1, 3, 7, 1, 7, 5, 0, 1, 5, 0, 5, 4, 2, 6, 7, 2, 7, 3,
    };
    strata_geo *g = NULL;
    CHECK_OK(ctx, strata_mesh_from_triangles(ctx, P, 8, tris, 12, &g));
    return g;
}

/* A point attribute holding f(x) of each point. */
static void set_point_attr(strata_context *ctx, strata_geo *g, const char *name, float (*f)(float x)) {
    float *a = strata_geo_add(ctx, g, STRATA_POINT, name, STRATA_FLOAT, 1);
    CHECK(a != NULL);
    const float *P = strata_geo_P(g);
    for (size_t i = 0; a && i < g->npoints; i++) a[i] = f(P[3 * i]);
}
static float identity(float x) { return x; }
static float ao_left_closed(float x) { return x < 0.0f ? 0.0f : 1.0f; }

static unsigned char *render(strata_context *ctx, const strata_geo *const *list, size_t n,
                             const strata_preview_opts *o) {
    unsigned char *img = NULL;
    int w = 0, h = 0;
    CHECK_OK(ctx, strata_render_preview(ctx, list, n, o, &img, &w, &h));
    CHECK(!img || (w == o->width && h == o->height));
    return img;
}

static const unsigned char *px(const unsigned char *rgb, int w, int x, int y) { return rgb + 3 * ((size_t)y * w + x); }
static int same(const unsigned char *a, const unsigned char *b) { return memcmp(a, b, 3) == 0; }
static double luma(const unsigned char *p) { return 0.2126 * p[0] + 0.7152 * p[1] + 0.0722 * p[2]; }
static int near_rgb(const unsigned char *p, unsigned r, unsigned g, unsigned b, int tol) {
    int ok = abs((int)p[0] - (int)r) <= tol && abs((int)p[1] - (int)g) <= tol && abs((int)p[2] - (int)b) <= tol;
    if (!ok) fprintf(stderr, "  pixel (%u, %u, %u), expected (%u, %u, %u) +- %d\n", p[0], p[1], p[2], r, g, b, tol);
    return ok;
}

/* The map view's pixel column/row of world x/z: +X right, -Z up, the square
 * level of half size `half` framed on the image height with 96 % used. */
static int map_col(float x, int w, int h, float half) {
    float half_h = half / 0.96f, half_w = half_h * (float)w / (float)h;
    return (int)((x / half_w * 0.5f + 0.5f) * (float)w);
}
static int map_row(float z, int h, float half) {
    float half_h = half / 0.96f;
    return (int)((z / half_h * 0.5f + 0.5f) * (float)h);
}

/* The default camera fills the frame: the square level's pixels cover most of
 * the image, and on the tighter axis it reaches near both edges. */
static void test_framing(strata_context *ctx) {
    strata_geo *plane = make_plane(ctx, 100.0f, 50, 0.0f);
    const strata_geo *list[1] = {plane};
    int w = 320, h = 180;
    /* Default angles (35, 35): the square projects to a near-rhombus, which
     * covers at most 1 / (cos 35 + sin 35)^2 = 52 % of its bounding rectangle
     * (a square turned by 35 degrees), and that rectangle fills the 16:9
     * frame. Seen from the front (azimuth 0) at 55 degrees the square is a
     * trapezoid as tall as the frame. */
    float views[2][2] = {{0.0f, 0.0f}, {360.0f, 55.0f}};
    double minimum[2] = {0.45, 0.60};
    for (int v = 0; v < 2; v++) {
        strata_preview_opts o = {.width = w, .height = h, .azimuth_deg = views[v][0], .elevation_deg = views[v][1], .use_colour = 0};
        unsigned char *img = render(ctx, list, 1, &o);
        unsigned char *sky = render(ctx, NULL, 0, &o);
        if (!img || !sky) continue;
        int level = 0, x0 = w, x1 = -1, y0 = h, y1 = -1;
        for (int y = 0; y < h; y++)
            for (int x = 0; x < w; x++)
                if (!same(px(img, w, x, y), px(sky, w, x, y))) {
                    level++;
                    if (x < x0) x0 = x;
                    if (x > x1) x1 = x;
                    if (y < y0) y0 = y;
                    if (y > y1) y1 = y;
                }
        double cover = (double)level / (w * h);
        printf("framing: view %d covers %.1f %% of the image, x %d..%d, y %d..%d\n", v, 100.0 * cover, x0, x1, y0, y1);
        CHECK(cover > minimum[v]);
        /* 96 % of the tighter axis: a margin of 2 % each side, a pixel either way */
        int fills_x = x1 - x0 + 1 >= (int)(0.95 * w) && x0 > 0 && x1 < w - 1;
        int fills_y = y1 - y0 + 1 >= (int)(0.95 * h) && y0 > 0 && y1 < h - 1;
        CHECK(fills_x || fills_y);
        strata_free(img);
        strata_free(sky);
    }
    /* The old framing put a cropped mesh's unused points in the bounds: only
     * the triangles count now. A far-away unused point changes nothing. */
    strata_geo *with_stray = strata_geo_new(STRATA_MESH, plane->npoints + 1);
    if (with_stray) {
        memcpy(strata_geo_P_write(with_stray), strata_geo_P(plane), plane->npoints * 12);
        float *p = strata_geo_P_write(with_stray) + 3 * plane->npoints;
        p[0] = 5000.0f;
        p[1] = 300.0f;
        p[2] = -4000.0f;
        CHECK_OK(ctx, strata_geo_set_faces(ctx, with_stray, plane->nfaces, strata_geo_face_start(plane),
                                           strata_geo_corners(plane), plane->ncorners));
        const strata_geo *a[1] = {plane}, *b[1] = {with_stray};
        strata_preview_opts o = {.width = 160, .height = 90, .azimuth_deg = 0, .elevation_deg = 0, .use_colour = 0};
        unsigned char *ia = render(ctx, a, 1, &o), *ib = render(ctx, b, 1, &o);
        /* no normals on the copy: compare coverage, not colours */
        unsigned char *sky = render(ctx, NULL, 0, &o);
        if (ia && ib && sky) {
            int na = 0, nb = 0;
            for (int i = 0; i < 160 * 90; i++) {
                na += memcmp(ia + 3 * i, sky + 3 * i, 3) != 0;
                nb += memcmp(ib + 3 * i, sky + 3 * i, 3) != 0;
            }
            CHECK(na == nb);
        }
        strata_free(ia);
        strata_free(ib);
        strata_free(sky);
        strata_geo_release(with_stray);
    }
    strata_geo_release(plane);
}

/* Map view: a square level fills the square centre of a 16:9 image, sky left
 * and right of it; +X is to the right and -Z up. */
static void test_map(strata_context *ctx) {
    strata_geo *plane = make_plane(ctx, 20.0f, 10, 0.0f);
    float rlo[3] = {6, 0, -1}, rhi[3] = {8, 1, 1};   /* marker on +X */
    float blo[3] = {-1, 0, -8}, bhi[3] = {1, 1, -6}; /* marker on -Z */
    strata_geo *red = make_box(ctx, rlo, rhi), *blue = make_box(ctx, blo, bhi);
    float *cr = strata_geo_add(ctx, red, STRATA_POINT, "Cd", STRATA_FLOAT, 3);
    float *cb = strata_geo_add(ctx, blue, STRATA_POINT, "Cd", STRATA_FLOAT, 3);
    for (int i = 0; cr && cb && i < 8; i++) {
        cr[3 * i] = 0.9f; cr[3 * i + 1] = 0.02f; cr[3 * i + 2] = 0.02f;
        cb[3 * i] = 0.02f; cb[3 * i + 1] = 0.02f; cb[3 * i + 2] = 0.9f;
    }
    const strata_geo *list[3] = {plane, red, blue};
    int w = 320, h = 180;
    strata_preview_opts o = {.width = w, .height = h, .azimuth_deg = 0, .elevation_deg = 0, .use_colour = 1};
    o.view = STRATA_PREVIEW_MAP;
    unsigned char *img = render(ctx, list, 3, &o);
    unsigned char *sky = render(ctx, NULL, 0, &o);
    if (img && sky) {
        int inside = 0, total = 0, outside_sky = 1;
        int half = (int)(0.45 * h); /* a little inside the level's 0.48 h */
        for (int y = h / 2 - half; y < h / 2 + half; y++)
            for (int x = w / 2 - half; x < w / 2 + half; x++) {
                total++;
                inside += !same(px(img, w, x, y), px(sky, w, x, y));
            }
        for (int y = 0; y < h; y++)
            for (int x = 0; x < w; x++)
                if (abs(x - w / 2) > (int)(0.5 * h) + 2) outside_sky &= same(px(img, w, x, y), px(sky, w, x, y));
        CHECK(inside == total);
        CHECK(outside_sky);
        /* the red box (x = 7) right of centre, the blue one (z = -7) above it */
        const unsigned char *r = px(img, w, map_col(7.0f, w, h, 10.0f), h / 2);
        const unsigned char *b = px(img, w, w / 2, map_row(-7.0f, h, 10.0f));
        CHECK(r[0] > 2 * r[1] && r[0] > 2 * r[2]);
        CHECK(b[2] > 2 * b[0] && b[2] > 2 * b[1]);
    }
    strata_free(img);
    strata_free(sky);
    strata_geo_release(plane);
    strata_geo_release(red);
    strata_geo_release(blue);
}

/* A 2 m cube on a plane under a sun 45 degrees up casts a 2 m shadow away
 * from the sun; seen from above, the ground there is darker than the ground
 * on the sun's side. Both azimuth conventions: 90 = light from +X, 0 = from +Z. */
static void test_shadows(strata_context *ctx) {
    strata_geo *plane = make_plane(ctx, 20.0f, 20, 0.0f);
    float lo[3] = {-1, 0, -1}, hi[3] = {1, 2, 1};
    strata_geo *box = make_box(ctx, lo, hi);
    const strata_geo *list[2] = {plane, box};
    int w = 200, h = 200;
    strata_preview_opts o = {.width = w, .height = h, .azimuth_deg = 0, .elevation_deg = 0, .use_colour = 0};
    o.view = STRATA_PREVIEW_MAP;
    o.sun_given = 1;
    o.sun_elevation_deg = 45.0f;
    float half = 10.0f;
    /* sun from +X: the shadow lies on -X (x from -3 to -1) */
    o.sun_azimuth_deg = 90.0f;
    unsigned char *img = render(ctx, list, 2, &o);
    if (img) {
        double shadow = luma(px(img, w, map_col(-2.0f, w, h, half), map_row(0.0f, h, half)));
        double lit = luma(px(img, w, map_col(2.0f, w, h, half), map_row(0.0f, h, half)));
        double beyond = luma(px(img, w, map_col(-4.5f, w, h, half), map_row(0.0f, h, half)));
        printf("shadows: sun from +X: shadow %.0f, lit %.0f, beyond the shadow %.0f\n", shadow, lit, beyond);
        CHECK(shadow < 0.7 * lit);
        CHECK(fabs(beyond - lit) < 3.0); /* the same flat ground, lit */
    }
    strata_free(img);
    /* sun from +Z: the shadow lies on -Z, which is up in the map */
    o.sun_azimuth_deg = 0.0f;
    img = render(ctx, list, 2, &o);
    if (img) {
        double shadow = luma(px(img, w, map_col(0.0f, w, h, half), map_row(-2.0f, h, half)));
        double lit = luma(px(img, w, map_col(0.0f, w, h, half), map_row(2.0f, h, half)));
        CHECK(shadow < 0.7 * lit);
    }
    strata_free(img);
    /* the same from the perspective camera: the shadow's pixels darker than
     * where the sun reaches the ground, whatever the camera does */
    strata_preview_opts p = {.width = w, .height = h, .azimuth_deg = 200.0f, .elevation_deg = 60.0f, .use_colour = 0, .angles_given = 1};
    p.sun_given = 1;
    p.sun_azimuth_deg = 90.0f;
    p.sun_elevation_deg = 45.0f;
    p.target_given = 1;
    p.distance = 30.0f; /* target (0, 0, 0): the box's foot in the image centre */
    unsigned char *a = render(ctx, list, 2, &p);
    p.sun_azimuth_deg = 270.0f; /* now the lit side is in shadow and the other way round */
    unsigned char *b = render(ctx, list, 2, &p);
    if (a && b) {
        /* the shadow moved to the other side of the box: many ground pixels
         * changed by a lot between the two suns */
        int n = 0;
        for (int y = 0; y < h; y++)
            for (int x = 0; x < w; x++) n += fabs(luma(px(a, w, x, y)) - luma(px(b, w, x, y))) > 20;
        CHECK(n > 100); /* the shadows moved */
    }
    strata_free(a);
    strata_free(b);
    strata_geo_release(plane);
    strata_geo_release(box);
}

/* AO darkens the sky light only where it is low; ao = "" ignores it; exposure
 * +1 brightens. Map view with the sun straight above. */
static void test_ao_exposure(strata_context *ctx) {
    strata_geo *plane = make_plane(ctx, 20.0f, 20, 0.0f);
    set_point_attr(ctx, plane, "ao", ao_left_closed);
    const strata_geo *list[1] = {plane};
    int w = 200, h = 200;
    strata_preview_opts o = {.width = w, .height = h, .azimuth_deg = 0, .elevation_deg = 0, .use_colour = 0};
    o.view = STRATA_PREVIEW_MAP;
    o.sun_given = 1;
    o.sun_elevation_deg = 90.0f;
    int xl = map_col(-5.0f, w, h, 10.0f), xr = map_col(5.0f, w, h, 10.0f), y = h / 2;
    unsigned char *img = render(ctx, list, 1, &o);
    if (img) CHECK(luma(px(img, w, xl, y)) < luma(px(img, w, xr, y)) - 5);
    o.ao = "";
    unsigned char *none = render(ctx, list, 1, &o);
    if (none) CHECK(same(px(none, w, xl, y), px(none, w, xr, y)));
    o.ao = NULL;
    o.exposure = 1.0f;
    unsigned char *bright = render(ctx, list, 1, &o);
    if (img && bright) CHECK(luma(px(bright, w, xr, y)) > luma(px(img, w, xr, y)) + 10);
    strata_free(img);
    strata_free(none);
    strata_free(bright);
    strata_geo_release(plane);
}

/* False colour: a plane whose attribute v = x runs from -10 to 10, seen from
 * above with the sun overhead (relief factor 1): the pixels at x = -10 + 20 t
 * show viridis(t) exactly, within rounding. */
static void test_false_colour(strata_context *ctx) {
    strata_geo *plane = make_plane(ctx, 20.0f, 40, 0.0f);
    set_point_attr(ctx, plane, "v", identity);
    float lo[3] = {-1, 0, 8}, hi[3] = {1, 1, 9.5f};
    strata_geo *other = make_box(ctx, lo, hi); /* has no "v": dark grey */
    const strata_geo *list[2] = {plane, other};
    int w = 400, h = 225;
    strata_preview_opts o = {.width = w, .height = h, .azimuth_deg = 0, .elevation_deg = 0, .use_colour = 1};
    o.view = STRATA_PREVIEW_MAP;
    o.sun_given = 1;
    o.sun_elevation_deg = 90.0f;
    o.false_colour = "v";
    strata_preview_info info;
    o.info = &info;
    int y = map_row(-3.0f, h, 10.0f);
    unsigned char *img = render(ctx, list, 2, &o);
    if (img) {
        CHECK_NEAR(info.range[0], -10.0, 1e-6);
        CHECK_NEAR(info.range[1], 10.0, 1e-6);
        /* t = 0.25, 0.5, 0.75: viridis(9)'s stops 2, 4 and 6 (from 0) */
        CHECK(near_rgb(px(img, w, map_col(-5.0f, w, h, 10.0f), y), 0x3B, 0x52, 0x8B, 3));
        CHECK(near_rgb(px(img, w, map_col(0.0f, w, h, 10.0f), y), 0x21, 0x90, 0x8C, 3));
        CHECK(near_rgb(px(img, w, map_col(5.0f, w, h, 10.0f), y), 0x5D, 0xC8, 0x63, 3));
        /* near the ends (t = 0.005 and 0.995): 4 % of the way from the end
         * stops to their neighbours, #472D7B and #AADC32 */
        CHECK(near_rgb(px(img, w, map_col(-9.9f, w, h, 10.0f), y), 68, 3, 86, 3));
        CHECK(near_rgb(px(img, w, map_col(9.9f, w, h, 10.0f), y), 250, 231, 38, 3));
        /* the box without the attribute: grey, its top lit by the overhead sun */
        const unsigned char *g = px(img, w, map_col(0.0f, w, h, 10.0f), map_row(8.75f, h, 10.0f));
        CHECK(g[0] == g[1] && g[1] == g[2] && g[0] > 60 && g[0] < 160);
    }
    strata_free(img);
    /* a given range: 0..10, so x <= 0 is the low end, x = 5 the middle */
    o.range_given = 1;
    o.range[0] = 0.0f;
    o.range[1] = 10.0f;
    img = render(ctx, list, 2, &o);
    if (img) {
        CHECK(near_rgb(px(img, w, map_col(-5.0f, w, h, 10.0f), y), 0x44, 0x01, 0x54, 1));
        CHECK(near_rgb(px(img, w, map_col(5.0f, w, h, 10.0f), y), 0x21, 0x90, 0x8C, 3));
        CHECK(info.range[0] == 0.0f && info.range[1] == 10.0f);
    }
    strata_free(img);
    /* NaN values are magenta */
    strata_geo *bad = strata_geo_clone(plane);
    float *v = strata_geo_add(ctx, bad, STRATA_POINT, "v", STRATA_FLOAT, 1);
    for (size_t i = 0; v && i < bad->npoints; i++) v[i] = NAN;
    const strata_geo *badlist[1] = {bad};
    o.range_given = 0;
    img = render(ctx, badlist, 1, &o);
    if (img) CHECK(near_rgb(px(img, w, w / 2, h / 2), 255, 0, 255, 0));
    strata_free(img);
    strata_geo_release(bad);
    /* an attribute no mesh has is an error naming it */
    o.false_colour = "missing";
    unsigned char *none = (unsigned char *)1;
    int ww, hh;
    CHECK(strata_render_preview(ctx, list, 2, &o, &none, &ww, &hh) == STRATA_ERR_INVALID);
    CHECK(none == NULL && strstr(strata_last_error(ctx), "'missing'") != NULL);
    strata_geo_release(plane);
    strata_geo_release(other);
}

/* Slope: a ramp at 45 degrees is the middle of 0..90; flat ground the low end. */
static void test_slope(strata_context *ctx) {
    strata_geo *ramp = make_plane(ctx, 20.0f, 10, 0.0f);
    float *P = strata_geo_P_write(ramp);
    for (size_t i = 0; i < ramp->npoints; i++) P[3 * i + 1] = P[3 * i] > 0.0f ? P[3 * i] : 0.0f; /* y = max(x, 0) */
    strata_geo_remove(ramp, STRATA_POINT, "N"); /* normals from the winding, per face */
    const strata_geo *list[1] = {ramp};
    int w = 400, h = 225;
    strata_preview_opts o = {.width = w, .height = h, .azimuth_deg = 0, .elevation_deg = 0, .use_colour = 0};
    o.view = STRATA_PREVIEW_MAP;
    o.sun_given = 1;
    o.sun_elevation_deg = 90.0f;
    o.false_colour = "slope";
    unsigned char *img = render(ctx, list, 1, &o);
    if (img) {
        int y = h / 2;
        CHECK(near_rgb(px(img, w, map_col(-5.0f, w, h, 10.0f), y), 0x44, 0x01, 0x54, 1));
        /* the 45 degree face: ramp colour times the relief factor 0.7 + 0.3 cos 45 */
        const unsigned char *p = px(img, w, map_col(5.0f, w, h, 10.0f), y);
        double k = 0.7 + 0.3 * sqrt(0.5);
        /* linear light times k, back to sRGB bytes */
        unsigned ex[3];
        const unsigned mid[3] = {0x21, 0x90, 0x8C};
        for (int c = 0; c < 3; c++) {
            double s = mid[c] / 255.0, l = s <= 0.04045 ? s / 12.92 : pow((s + 0.055) / 1.055, 2.4);
            l *= k;
            s = l <= 0.0031308 ? 12.92 * l : 1.055 * pow(l, 1 / 2.4) - 0.055;
            ex[c] = (unsigned)(s * 255 + 0.5);
        }
        CHECK(near_rgb(p, ex[0], ex[1], ex[2], 3));
    }
    strata_free(img);
    strata_geo_release(ramp);
}

/* target and distance: the target lands in the image centre; farther away,
 * the same object covers fewer pixels. */
static void test_target_distance(strata_context *ctx) {
    strata_geo *plane = make_plane(ctx, 40.0f, 20, 0.0f);
    float lo[3] = {9, 0, 4}, hi[3] = {11, 2, 6};
    strata_geo *box = make_box(ctx, lo, hi);
    float *cd = strata_geo_add(ctx, box, STRATA_POINT, "Cd", STRATA_FLOAT, 3);
    for (int i = 0; cd && i < 8; i++) { cd[3 * i] = 0.9f; cd[3 * i + 1] = 0.02f; cd[3 * i + 2] = 0.02f; }
    const strata_geo *list[2] = {plane, box};
    int w = 240, h = 135;
    strata_preview_opts o = {.width = w, .height = h, .azimuth_deg = 30.0f, .elevation_deg = 30.0f, .use_colour = 1, .angles_given = 1};
    o.target_given = 1;
    o.target[0] = 10.0f;
    o.target[1] = 1.0f;
    o.target[2] = 5.0f;
    int counts[2] = {0, 0};
    float distances[2] = {15.0f, 30.0f};
    for (int k = 0; k < 2; k++) {
        o.distance = distances[k];
        strata_preview_info info;
        o.info = &info;
        unsigned char *img = render(ctx, list, 2, &o);
        if (!img) continue;
        CHECK_NEAR(info.distance, distances[k], 1e-3);
        const unsigned char *c = px(img, w, w / 2, h / 2);
        CHECK(c[0] > 2 * c[1] && c[0] > 2 * c[2]);
        for (int i = 0; i < w * h; i++)
            counts[k] += img[3 * i] > 2 * img[3 * i + 1] && img[3 * i] > 2 * img[3 * i + 2] && img[3 * i] > 30;
        strata_free(img);
    }
    /* twice as far: about a quarter of the pixels */
    CHECK(counts[1] > 0 && counts[0] > 3 * counts[1] && counts[0] < 5 * counts[1]);
    /* target alone: the camera backs off until every triangle fits */
    o.distance = 0.0f;
    strata_preview_info info;
    o.info = &info;
    unsigned char *img = render(ctx, list, 2, &o);
    o.info = NULL;
    unsigned char *sky = render(ctx, NULL, 0, &o);
    if (img && sky) {
        int border = 0;
        for (int x = 0; x < w; x++) border += !same(px(img, w, x, 0), px(sky, w, x, 0)) + !same(px(img, w, x, h - 1), px(sky, w, x, h - 1));
        for (int y = 0; y < h; y++) border += !same(px(img, w, 0, y), px(sky, w, 0, y)) + !same(px(img, w, w - 1, y), px(sky, w, w - 1, y));
        CHECK(border == 0);
        CHECK(info.distance > 20.0f);
        const unsigned char *c = px(img, w, w / 2, h / 2);
        CHECK(c[0] > 2 * c[1]);
    }
    strata_free(img);
    strata_free(sky);
    strata_geo_release(plane);
    strata_geo_release(box);
}

/* The same bytes for 1, 2 and 7 threads, with everything that draws rays:
 * shadows, sky rays (no AO attribute), an AO attribute, false colour, map. */
static void test_threads(strata_context *ctx) {
    strata_geo *plane = make_plane(ctx, 30.0f, 60, 0.0f);
    float lo[3] = {-3, 0, -2}, hi[3] = {2, 4, 3};
    strata_geo *box = make_box(ctx, lo, hi);
    strata_geo *aoplane = make_plane(ctx, 10.0f, 10, 0.5f);
    set_point_attr(ctx, aoplane, "ao", ao_left_closed);
    set_point_attr(ctx, plane, "v", identity);
    const strata_geo *list[3] = {plane, box, aoplane};
    for (int mode = 0; mode < 3; mode++) {
        strata_preview_opts o = {.width = 256, .height = 144, .azimuth_deg = 0, .elevation_deg = 0, .use_colour = 1};
        o.sky_rays = 3;
        if (mode == 1) o.false_colour = "v";
        if (mode == 2) o.view = STRATA_PREVIEW_MAP;
        unsigned char *img[3] = {NULL, NULL, NULL};
        int threads[3] = {1, 2, 7};
        for (int t = 0; t < 3; t++) {
            strata_context_set_threads(ctx, threads[t]);
            img[t] = render(ctx, list, 3, &o);
        }
        size_t bytes = 256 * 144 * 3;
        CHECK(img[0] && img[1] && memcmp(img[0], img[1], bytes) == 0);
        CHECK(img[0] && img[2] && memcmp(img[0], img[2], bytes) == 0);
        for (int t = 0; t < 3; t++) strata_free(img[t]);
    }
    strata_context_set_threads(ctx, 0);
    strata_geo_release(plane);
    strata_geo_release(box);
    strata_geo_release(aoplane);
}

static void test_errors(strata_context *ctx) {
    strata_geo *plane = make_plane(ctx, 10.0f, 2, 0.0f);
    const strata_geo *list[1] = {plane};
    unsigned char *img = NULL;
    int w, h;
    strata_preview_opts bad[8];
    memset(bad, 0, sizeof bad);
    const char *words[8] = {"fov", "fov", "distance", "sun", "range", "exposure", "sky_rays", "view"};
    bad[0].fov_deg = 0.5f;
    bad[1].fov_deg = 175.0f;
    bad[2].distance = -5.0f;
    bad[3].sun_given = 1;
    bad[3].sun_elevation_deg = 95.0f;
    bad[4].range_given = 1;
    bad[4].range[0] = 2.0f;
    bad[4].range[1] = 1.0f;
    bad[5].exposure = NAN;
    bad[6].sky_rays = 1000;
    bad[7].view = 5;
    for (int i = 0; i < 8; i++) {
        bad[i].width = 32;
        bad[i].height = 18;
        CHECK(strata_render_preview(ctx, list, 1, &bad[i], &img, &w, &h) == STRATA_ERR_INVALID);
        CHECK(img == NULL);
        CHECK(strstr(strata_last_error(ctx), words[i]) != NULL);
    }
    strata_geo_release(plane);
}

int main(void) {
    strata_context *ctx = strata_context_new();
    test_framing(ctx);
    test_map(ctx);
    test_shadows(ctx);
    test_ao_exposure(ctx);
    test_false_colour(ctx);
    test_slope(ctx);
    test_target_distance(ctx);
    test_threads(ctx);
    test_errors(ctx);
    strata_context_release(ctx);
    return test_finish();
}
