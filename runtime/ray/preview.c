/* Preview rendering with Embree 3: one ray-traced, shaded image of a set of
 * meshes from an automatic camera, for "what did my recipe make" checks.
 *
 * Conventions (ray.h leaves these to the implementation):
 *  - World: right-handed, +Y up (glTF 2.0, section 3.4 "Coordinate System and
 *    Units"). Image rows run top to bottom, so +Y is up in the picture.
 *  - Camera: it sits on the bounding sphere's centre plus distance * d with
 *      d = (sin(az) cos(el), sin(el), cos(az) cos(el)),
 *    looking back at the centre. Azimuth 0 puts the camera on +Z looking
 *    toward -Z, with +X to the right of the image; azimuth 90 puts it on +X
 *    looking toward -X, with -Z to the right (right = forward x up). Positive
 *    azimuth turns the camera counter-clockwise seen from above (right-hand
 *    rule about +Y); positive elevation raises it. Because ray.h makes 0
 *    mean "default 35", pass 360 for the straight front view and e.g. 0.001
 *    for a horizon-level view.
 *    Elevation is clamped to [-89, 89] degrees so "up" stays defined.
 *  - Framing: 45 degree vertical field of view; the distance makes the eight
 *    corners of the union of the bounds fit both the vertical and the
 *    horizontal field of view, with a small margin (see make_camera).
 *  - Size: width = height = 0 gives 1280 x 720; one of them 0 is derived from
 *    the other at 16:9. Each side must be 1..8192.
 *  - Meshes without faces (and point clouds, curves) are skipped. When nothing
 *    is left the result is the sky gradient alone, not an error, so a recipe
 *    that produced an empty level still gets a preview.
 *  - Shading: Lambert key light (a sun above the camera's left shoulder, so
 *    lighting reads the same from every azimuth) with one shadow ray, plus a
 *    hemispherical ambient term (sky above, ground below; the "hemisphere
 *    light" of three.js / Unity's trilight ambient). Base colour: "Cd" (point,
 *    vertex, face or detail, float x3/x4, linear) when use_colour, otherwise a
 *    clay colour tinted gently by the normal so orientations are readable.
 *    Faces are double-sided: normals are turned toward the viewer.
 *  - Output: 2x2 supersampling on fixed sub-pixel offsets, linear average,
 *    then the sRGB transfer function (IEC 61966-2-1:1999) to 8 bits.
 *
 * Determinism: every pixel depends only on its own rays; rows are rendered in
 * fixed chunks by strata_parallel_for, so the image does not depend on the
 * thread count as long as Embree's closest hit does not. Embree does not
 * promise the same BVH for every build thread count, but a closest hit can
 * only change on an exact tie in distance, where the shading is continuous
 * anyway; tests/c/test_ray.c checks 1, 2 and 7 threads give the same bytes. */
#define _POSIX_C_SOURCE 200809L
#include "ray/ray.h"
#include "io/io.h"
#include <embree3/rtcore.h>
#include <math.h>
#include <stdio.h>
#include <string.h>

#define PREVIEW_DEFAULT_WIDTH 1280
#define PREVIEW_DEFAULT_HEIGHT 720
#define PREVIEW_MAX_SIDE 8192
#define PREVIEW_DEFAULT_AZIMUTH_DEG 35.0f
#define PREVIEW_DEFAULT_ELEVATION_DEG 35.0f
#define PREVIEW_VERTICAL_FOV_DEG 45.0f
#define PREVIEW_FRAME_MARGIN 1.06f
/* Rows per parallel chunk: small enough to balance, large enough to be cheap. */
#define PREVIEW_ROWS_PER_CHUNK 4
/* Rough Embree memory per triangle (BVH nodes + leaf data, high quality with
 * spatial splits), for the memory cap estimate only. */
#define PREVIEW_EMBREE_BYTES_PER_TRIANGLE 160u

/* Embree build progress monitor: keeps building unless a stop was requested. */
static bool keep_building(void *user, double fraction) {
    (void)user;
    (void)fraction;
    return !strata_stop_requested();
}

static const float pi_f = 3.14159265358979f;

typedef struct vec3 { float x, y, z; } vec3;

static vec3 v3(float x, float y, float z) { vec3 r = {x, y, z}; return r; }
static vec3 v3_add(vec3 a, vec3 b) { return v3(a.x + b.x, a.y + b.y, a.z + b.z); }
static vec3 v3_scale(vec3 a, float s) { return v3(a.x * s, a.y * s, a.z * s); }
static vec3 v3_mul(vec3 a, vec3 b) { return v3(a.x * b.x, a.y * b.y, a.z * b.z); }
static float v3_dot(vec3 a, vec3 b) { return a.x * b.x + a.y * b.y + a.z * b.z; }
static vec3 v3_cross(vec3 a, vec3 b) {
    return v3(a.y * b.z - a.z * b.y, a.z * b.x - a.x * b.z, a.x * b.y - a.y * b.x);
}
static vec3 v3_mix(vec3 a, vec3 b, float t) { return v3_add(v3_scale(a, 1.0f - t), v3_scale(b, t)); }
/* Normalised a, or fallback when a has no usable length. */
static vec3 v3_normalize_or(vec3 a, vec3 fallback) {
    float len = sqrtf(v3_dot(a, a));
    if (!(len > 1e-30f) || !isfinite(len)) return fallback;
    return v3_scale(a, 1.0f / len);
}
static float clamp01(float v) { return v < 0.0f ? 0.0f : v > 1.0f ? 1.0f : v; }

/* One mesh as the renderer sees it. */
typedef struct preview_mesh {
    strata_geo *triangles;    /* triangulated copy, owned: keeps the shared index buffer alive */
    float *vertices;          /* P copied with padding (Embree reads the last vertex with a 16-byte load) */
    const uint32_t *corners;  /* 3 point indices per triangle */
    const float *normals;     /* "N" or NULL */
    int normals_per_corner;   /* vertex (1) or point (0) attribute */
    const float *colours;     /* "Cd" or NULL */
    strata_attr_class colour_class;
    int colour_components;
} preview_mesh;

/* Embree reports errors through a callback; keep the first message. */
typedef struct embree_errors {
    int recorded;
    char message[512];
} embree_errors;

static void on_embree_error(void *user, enum RTCError code, const char *str) {
    embree_errors *e = user;
    if (__atomic_exchange_n(&e->recorded, 1, __ATOMIC_ACQ_REL)) return;
    snprintf(e->message, sizeof e->message, "%s (Embree error %d)", str ? str : "no message", (int)code);
}

typedef struct camera {
    vec3 origin, forward, right, up;
    float tan_half_vertical, tan_half_horizontal;
} camera;

typedef struct render_job {
    RTCScene scene;                 /* NULL: sky only */
    const preview_mesh *meshes;
    camera cam;
    vec3 sun_direction;             /* toward the sun */
    float shadow_offset;            /* world units, scaled to the scene */
    int width, height, use_colour;
    unsigned char *rgb;
} render_job;

/* Linear-light colours of the lighting rig (hand-tuned for readability). */
static const vec3 sun_colour = {1.00f, 0.96f, 0.88f};
static const vec3 ambient_sky = {0.24f, 0.28f, 0.36f};
static const vec3 ambient_ground = {0.07f, 0.06f, 0.05f};
static const vec3 clay = {0.45f, 0.42f, 0.38f};
static const vec3 sky_top = {0.26f, 0.42f, 0.70f};
static const vec3 sky_horizon = {0.74f, 0.80f, 0.88f};

/* Background: a vertical gradient in screen space, t = 0 top .. 1 bottom. */
static vec3 sky_colour(float t) { return v3_mix(sky_top, sky_horizon, sqrtf(clamp01(t))); }

/* sRGB transfer function, IEC 61966-2-1:1999 section 5.2, then 8 bits. */
static unsigned char encode_srgb(float linear) {
    float c = clamp01(linear);
    float s = c <= 0.0031308f ? 12.92f * c : 1.055f * powf(c, 1.0f / 2.4f) - 0.055f;
    return (unsigned char)(s * 255.0f + 0.5f);
}

/* Barycentric blend of a per-point or per-corner float attribute (first 3 components). */
static vec3 interpolate3(const float *data, int components, int per_corner, const uint32_t *corners,
                         unsigned triangle, float u, float v) {
    /* Embree's barycentrics: hit = (1-u-v) p0 + u p1 + v p2 (Embree 3 API
     * docs, RTC_GEOMETRY_TYPE_TRIANGLE). */
    float w[3] = {1.0f - u - v, u, v};
    vec3 r = v3(0, 0, 0);
    for (int k = 0; k < 3; k++) {
        size_t element = per_corner ? (size_t)triangle * 3 + (size_t)k : corners[(size_t)triangle * 3 + (size_t)k];
        const float *p = data + element * (size_t)components;
        r = v3_add(r, v3_scale(v3(p[0], p[1], p[2]), w[k]));
    }
    return r;
}

static vec3 base_colour(const render_job *job, const preview_mesh *m, unsigned triangle, float u, float v,
                        vec3 normal) {
    if (job->use_colour && m->colours) {
        const float *c;
        vec3 r;
        switch (m->colour_class) {
        case STRATA_POINT:
        case STRATA_VERTEX:
            r = interpolate3(m->colours, m->colour_components, m->colour_class == STRATA_VERTEX, m->corners,
                             triangle, u, v);
            break;
        case STRATA_FACE:
            c = m->colours + (size_t)triangle * (size_t)m->colour_components;
            r = v3(c[0], c[1], c[2]);
            break;
        default:
            r = v3(m->colours[0], m->colours[1], m->colours[2]);
            break;
        }
        /* NaN fails every comparison in clamp01's tests and would survive; zero it. */
        return v3(isfinite(r.x) ? clamp01(r.x) : 0.0f, isfinite(r.y) ? clamp01(r.y) : 0.0f,
                  isfinite(r.z) ? clamp01(r.z) : 0.0f);
    }
    /* Clay tinted by the world normal: the usual normal colour 0.5 + 0.5 N,
     * applied as a gentle factor in [0.8, 1.2] so faces of different
     * orientation separate even in shadow while the clay stays neutral. */
    vec3 tint = v3(0.8f + 0.2f * (1.0f + normal.x), 0.8f + 0.2f * (1.0f + normal.y), 0.8f + 0.2f * (1.0f + normal.z));
    return v3_mul(clay, tint);
}

/* Radiance along one camera ray (linear light). */
static vec3 trace(const render_job *job, vec3 dir, float sky_t) {
    if (!job->scene) return sky_colour(sky_t);
    struct RTCIntersectContext context;
    rtcInitIntersectContext(&context);
    struct RTCRayHit rh;
    memset(&rh, 0, sizeof rh);
    rh.ray.org_x = job->cam.origin.x;
    rh.ray.org_y = job->cam.origin.y;
    rh.ray.org_z = job->cam.origin.z;
    rh.ray.dir_x = dir.x;
    rh.ray.dir_y = dir.y;
    rh.ray.dir_z = dir.z;
    rh.ray.tnear = 0.0f;
    rh.ray.tfar = INFINITY;
    rh.ray.mask = 0xFFFFFFFFu;
    rh.hit.geomID = RTC_INVALID_GEOMETRY_ID;
    rh.hit.instID[0] = RTC_INVALID_GEOMETRY_ID;
    rtcIntersect1(job->scene, &context, &rh);
    if (rh.hit.geomID == RTC_INVALID_GEOMETRY_ID) return sky_colour(sky_t);

    const preview_mesh *m = &job->meshes[rh.hit.geomID];
    unsigned triangle = rh.hit.primID;
    float u = rh.hit.u, v = rh.hit.v;
    vec3 to_eye = v3_scale(dir, -1.0f);
    /* Geometric normal turned toward the viewer: faces are double-sided. */
    vec3 geometric = v3_normalize_or(v3(rh.hit.Ng_x, rh.hit.Ng_y, rh.hit.Ng_z), to_eye);
    if (v3_dot(geometric, to_eye) < 0.0f) geometric = v3_scale(geometric, -1.0f);
    vec3 normal = geometric;
    if (m->normals) {
        normal = v3_normalize_or(interpolate3(m->normals, 3, m->normals_per_corner, m->corners, triangle, u, v),
                                 geometric);
        /* Flip with the face, not with the view: near silhouettes a smooth
         * normal may face slightly away from the eye and must stay as it is. */
        if (v3_dot(normal, geometric) < 0.0f) normal = v3_scale(normal, -1.0f);
    }
    vec3 albedo = base_colour(job, m, triangle, u, v, normal);

    vec3 hit = v3_add(job->cam.origin, v3_scale(dir, rh.ray.tfar));
    float lambert = v3_dot(normal, job->sun_direction);
    float sun = 0.0f;
    if (lambert > 0.0f && v3_dot(geometric, job->sun_direction) > 0.0f) {
        /* One shadow ray; the origin is pushed off the surface along the
         * geometric normal so the triangle does not shadow itself. */
        vec3 origin = v3_add(hit, v3_scale(geometric, job->shadow_offset));
        struct RTCRay shadow;
        memset(&shadow, 0, sizeof shadow);
        shadow.org_x = origin.x;
        shadow.org_y = origin.y;
        shadow.org_z = origin.z;
        shadow.dir_x = job->sun_direction.x;
        shadow.dir_y = job->sun_direction.y;
        shadow.dir_z = job->sun_direction.z;
        shadow.tnear = 0.0f;
        shadow.tfar = INFINITY;
        shadow.mask = 0xFFFFFFFFu;
        rtcInitIntersectContext(&context);
        rtcOccluded1(job->scene, &context, &shadow);
        /* Embree sets tfar to -inf when the ray is blocked. */
        if (shadow.tfar >= 0.0f) sun = lambert;
    }
    vec3 ambient = v3_mix(ambient_ground, ambient_sky, 0.5f + 0.5f * normal.y);
    vec3 light = v3_add(v3_scale(sun_colour, sun), ambient);
    return v3_mul(albedo, light);
}

static strata_status render_rows(void *user, size_t begin, size_t end) {
    const render_job *job = user;
    /* Fixed 2x2 sub-pixel positions (ordered grid, no randomness). */
    static const float offsets[2] = {0.25f, 0.75f};
    float inv_w = 1.0f / (float)job->width, inv_h = 1.0f / (float)job->height;
    for (size_t y = begin; y < end; y++) {
        unsigned char *row = job->rgb + y * (size_t)job->width * 3;
        for (int x = 0; x < job->width; x++) {
            vec3 sum = v3(0, 0, 0);
            for (int sy = 0; sy < 2; sy++)
                for (int sx = 0; sx < 2; sx++) {
                    float px = ((float)x + offsets[sx]) * inv_w, py = ((float)y + offsets[sy]) * inv_h;
                    /* NDC: x -1 left .. 1 right; y 1 top .. -1 bottom (rows run down). */
                    float ndc_x = 2.0f * px - 1.0f, ndc_y = 1.0f - 2.0f * py;
                    vec3 dir = v3_add(job->cam.forward,
                                      v3_add(v3_scale(job->cam.right, ndc_x * job->cam.tan_half_horizontal),
                                             v3_scale(job->cam.up, ndc_y * job->cam.tan_half_vertical)));
                    dir = v3_normalize_or(dir, job->cam.forward);
                    sum = v3_add(sum, trace(job, dir, py));
                }
            row[3 * x + 0] = encode_srgb(sum.x * 0.25f);
            row[3 * x + 1] = encode_srgb(sum.y * 0.25f);
            row[3 * x + 2] = encode_srgb(sum.z * 0.25f);
        }
    }
    return STRATA_OK;
}

/* Camera looking at the centre of the bounds from (azimuth, elevation). The
 * distance is the smallest at which all eight corners of the bounding box
 * project inside the field of view (with a small margin), so flat terrains fill
 * the frame instead of floating in a sphere's worth of sky. For a corner at
 * (x, y) across and z along the view from the centre, at camera distance D:
 * |x| / (D + z) <= tan(half horizontal fov), likewise y, so
 * D >= |x| / tan_h - z and D >= |y| / tan_v - z. */
static camera make_camera(vec3 centre, vec3 half, float radius, float azimuth_deg, float elevation_deg,
                          float aspect) {
    camera cam;
    float az = azimuth_deg * pi_f / 180.0f;
    if (elevation_deg > 89.0f) elevation_deg = 89.0f;
    if (elevation_deg < -89.0f) elevation_deg = -89.0f;
    float el = elevation_deg * pi_f / 180.0f;
    vec3 from_centre = v3(sinf(az) * cosf(el), sinf(el), cosf(az) * cosf(el));
    cam.tan_half_vertical = tanf(0.5f * PREVIEW_VERTICAL_FOV_DEG * pi_f / 180.0f);
    cam.tan_half_horizontal = cam.tan_half_vertical * aspect;
    cam.forward = v3_scale(from_centre, -1.0f);
    cam.right = v3_normalize_or(v3_cross(cam.forward, v3(0, 1, 0)), v3(1, 0, 0));
    cam.up = v3_cross(cam.right, cam.forward);
    float distance = 0.0f;
    for (int c = 0; c < 8; c++) {
        vec3 p = v3(c & 1 ? half.x : -half.x, c & 2 ? half.y : -half.y, c & 4 ? half.z : -half.z);
        float x = fabsf(v3_dot(p, cam.right)), y = fabsf(v3_dot(p, cam.up)), z = v3_dot(p, cam.forward);
        float need = fmaxf(x / cam.tan_half_horizontal, y / cam.tan_half_vertical) - z;
        if (need > distance) distance = need;
    }
    /* never inside the bounds, whatever the view */
    distance = fmaxf(PREVIEW_FRAME_MARGIN * distance, 1.05f * radius);
    cam.origin = v3_add(centre, v3_scale(from_centre, distance));
    return cam;
}

/* Finds a float attribute named name with at least min_components, in the
 * given class order; NULL when absent or unusable. */
static const strata_attr *find_float_attr(const strata_geo *g, const char *name, int min_components,
                                          const strata_attr_class *classes, int nclasses) {
    for (int i = 0; i < nclasses; i++) {
        const strata_attr *a = strata_geo_find(g, classes[i], name);
        if (a && a->type == STRATA_FLOAT && a->components >= min_components) return a;
    }
    return NULL;
}

static strata_status prepare_mesh(strata_context *ctx, const strata_geo *g, size_t index, preview_mesh *m) {
    if (strata_geo_has_nonfinite(g, 0))
        return strata_fail(ctx, STRATA_ERR_INVALID, "preview: mesh %zu has NaN or infinite positions", index);
    strata_status s = strata_geo_triangulate(ctx, g, &m->triangles);
    if (s) return s;
    const strata_geo *t = m->triangles;
    if (t->nfaces > 0xFFFFFFFFu || t->npoints > 0xFFFFFFFFu)
        return strata_fail(ctx, STRATA_ERR_LIMIT, "preview: mesh %zu has too many triangles for Embree", index);
    size_t bytes;
    if (strata_mul_overflow(t->npoints, 12, &bytes) || bytes > (size_t)-1 - 16)
        return strata_fail(ctx, STRATA_ERR_LIMIT, "preview: mesh %zu is too large", index);
    m->vertices = strata_malloc(bytes + 16);
    if (!m->vertices)
        return strata_fail(ctx, STRATA_ERR_NOMEM, "preview: out of memory for %zu points", t->npoints);
    memcpy(m->vertices, strata_geo_P(t), bytes);
    memset((unsigned char *)m->vertices + bytes, 0, 16);
    m->corners = strata_geo_corners(t);

    static const strata_attr_class normal_classes[] = {STRATA_VERTEX, STRATA_POINT};
    const strata_attr *n = find_float_attr(t, "N", 3, normal_classes, 2);
    if (n && n->components == 3) {
        m->normals = n->data->data;
        m->normals_per_corner = n->cls == STRATA_VERTEX;
    }
    static const strata_attr_class colour_classes[] = {STRATA_VERTEX, STRATA_POINT, STRATA_FACE, STRATA_DETAIL};
    const strata_attr *cd = find_float_attr(t, "Cd", 3, colour_classes, 4);
    if (cd) {
        m->colours = cd->data->data;
        m->colour_class = cd->cls;
        m->colour_components = cd->components;
    }
    return STRATA_OK;
}

static strata_status embree_status(strata_context *ctx, RTCDevice device, const embree_errors *errors,
                                   const char *what) {
    enum RTCError code = rtcGetDeviceError(device);
    if (code == RTC_ERROR_NONE && !__atomic_load_n(&errors->recorded, __ATOMIC_ACQUIRE)) return STRATA_OK;
    strata_status s = code == RTC_ERROR_OUT_OF_MEMORY ? STRATA_ERR_NOMEM : STRATA_ERR_INTERNAL;
    return strata_fail(ctx, s, "preview: %s failed: %s", what,
                       errors->recorded ? errors->message : "Embree reported an error without a message");
}

strata_status strata_render_preview(strata_context *ctx, const strata_geo *const *meshes, size_t n,
                                    const strata_preview_opts *opts, unsigned char **rgb, int *width,
                                    int *height) {
    if (!rgb || !width || !height) return strata_fail(ctx, STRATA_ERR_INVALID, "preview: missing output");
    *rgb = NULL;
    *width = *height = 0;
    if (n > 0 && !meshes) return strata_fail(ctx, STRATA_ERR_INVALID, "preview: no mesh array");
    strata_preview_opts o;
    memset(&o, 0, sizeof o);
    if (opts) o = *opts;
    if (o.width < 0 || o.height < 0 || o.width > PREVIEW_MAX_SIDE || o.height > PREVIEW_MAX_SIDE)
        return strata_fail(ctx, STRATA_ERR_INVALID, "preview: size %dx%d is outside 1..%d per side", o.width,
                           o.height, PREVIEW_MAX_SIDE);
    if (o.width == 0 && o.height == 0) {
        o.width = PREVIEW_DEFAULT_WIDTH;
        o.height = PREVIEW_DEFAULT_HEIGHT;
    } else if (o.width == 0) {
        o.width = (int)(((long)o.height * 16 + 8) / 9);
    } else if (o.height == 0) {
        o.height = (int)(((long)o.width * 9 + 8) / 16);
    }
    if (o.width < 1) o.width = 1;
    if (o.height < 1) o.height = 1;
    if (o.width > PREVIEW_MAX_SIDE || o.height > PREVIEW_MAX_SIDE)
        return strata_fail(ctx, STRATA_ERR_INVALID, "preview: size %dx%d is outside 1..%d per side", o.width,
                           o.height, PREVIEW_MAX_SIDE);
    float azimuth = o.azimuth_deg != 0.0f || o.angles_given ? o.azimuth_deg : PREVIEW_DEFAULT_AZIMUTH_DEG;
    float elevation = o.elevation_deg != 0.0f || o.angles_given ? o.elevation_deg : PREVIEW_DEFAULT_ELEVATION_DEG;
    if (!isfinite(azimuth) || !isfinite(elevation))
        return strata_fail(ctx, STRATA_ERR_INVALID, "preview: camera angles must be finite");

    for (size_t i = 0; i < n; i++)
        if (!meshes[i]) return strata_fail(ctx, STRATA_ERR_INVALID, "preview: mesh %zu is NULL", i);

    size_t image_bytes = (size_t)o.width * (size_t)o.height * 3;
    uint64_t estimate = image_bytes;
    for (size_t i = 0; i < n; i++)
        if (meshes[i]->kind == STRATA_MESH && meshes[i]->nfaces > 0)
            estimate += (uint64_t)(meshes[i]->ncorners - 2 * meshes[i]->nfaces) * PREVIEW_EMBREE_BYTES_PER_TRIANGLE +
                        (uint64_t)meshes[i]->npoints * 16;
    strata_status cs = strata_check_memory(ctx, "preview", (double)estimate, "use a smaller image or fewer triangles");
    if (cs) return cs;

    strata_status s = strata_progress(ctx, "preview", 0.0);
    if (s) return s;

    preview_mesh *prepared = NULL;
    size_t nprepared = 0;
    RTCDevice device = NULL;
    RTCScene scene = NULL;
    embree_errors errors;
    memset(&errors, 0, sizeof errors);
    unsigned char *image = strata_malloc(image_bytes);
    if (!image) {
        s = strata_fail(ctx, STRATA_ERR_NOMEM, "preview: out of memory for a %dx%d image", o.width, o.height);
        goto done;
    }
    prepared = strata_calloc(n ? n : 1, sizeof *prepared);
    if (!prepared) {
        s = strata_fail(ctx, STRATA_ERR_NOMEM, "preview: out of memory");
        goto done;
    }
    float lo[3] = {INFINITY, INFINITY, INFINITY}, hi[3] = {-INFINITY, -INFINITY, -INFINITY};
    for (size_t i = 0; i < n; i++) {
        const strata_geo *g = meshes[i];
        if (g->kind != STRATA_MESH || g->nfaces == 0) continue;
        s = prepare_mesh(ctx, g, i, &prepared[nprepared]);
        nprepared++; /* counted even on failure, so cleanup releases what it holds */
        if (s) goto done;
        float mn[3], mx[3];
        strata_geo_bounds(g, mn, mx);
        for (int k = 0; k < 3; k++) {
            if (mn[k] < lo[k]) lo[k] = mn[k];
            if (mx[k] > hi[k]) hi[k] = mx[k];
        }
    }

    render_job job;
    memset(&job, 0, sizeof job);
    job.meshes = prepared;
    job.width = o.width;
    job.height = o.height;
    job.use_colour = o.use_colour;
    job.rgb = image;

    vec3 centre = v3(0, 0, 0), half = v3(1, 1, 1);
    float radius = 1.0f;
    if (nprepared > 0) {
        centre = v3(0.5f * (lo[0] + hi[0]), 0.5f * (lo[1] + hi[1]), 0.5f * (lo[2] + hi[2]));
        half = v3(0.5f * (hi[0] - lo[0]), 0.5f * (hi[1] - lo[1]), 0.5f * (hi[2] - lo[2]));
        radius = sqrtf(v3_dot(half, half));
        if (!(radius > 0.0f)) radius = 1.0f; /* a single point or a degenerate mesh */

        char config[64];
        snprintf(config, sizeof config, "threads=%d", strata_context_threads(ctx));
        device = rtcNewDevice(config);
        if (!device) {
            s = strata_fail(ctx, STRATA_ERR_INTERNAL, "preview: cannot create the Embree device (error %d)",
                            (int)rtcGetDeviceError(NULL));
            goto done;
        }
        rtcSetDeviceErrorFunction(device, on_embree_error, &errors);
        scene = rtcNewScene(device);
        if ((s = embree_status(ctx, device, &errors, "creating the scene"))) goto done;
        /* Robust mode: watertight edge tests, so no rays slip between
         * neighbouring triangles (no speckles along edges). */
        rtcSetSceneFlags(scene, RTC_SCENE_FLAG_ROBUST);
        rtcSetSceneBuildQuality(scene, RTC_BUILD_QUALITY_HIGH);
        for (size_t k = 0; k < nprepared; k++) {
            const strata_geo *t = prepared[k].triangles;
            RTCGeometry geom = rtcNewGeometry(device, RTC_GEOMETRY_TYPE_TRIANGLE);
            if ((s = embree_status(ctx, device, &errors, "creating a triangle geometry"))) {
                if (geom) rtcReleaseGeometry(geom);
                goto done;
            }
            rtcSetSharedGeometryBuffer(geom, RTC_BUFFER_TYPE_VERTEX, 0, RTC_FORMAT_FLOAT3, prepared[k].vertices, 0,
                                       3 * sizeof(float), t->npoints);
            rtcSetSharedGeometryBuffer(geom, RTC_BUFFER_TYPE_INDEX, 0, RTC_FORMAT_UINT3, prepared[k].corners, 0,
                                       3 * sizeof(uint32_t), t->nfaces);
            rtcCommitGeometry(geom);
            /* geomID = index into prepared[], which the shader relies on. */
            rtcAttachGeometryByID(scene, geom, (unsigned)k);
            rtcReleaseGeometry(geom);
            if ((s = embree_status(ctx, device, &errors, "setting up a triangle geometry"))) goto done;
        }
        /* Embree's builder calls the monitor as it goes; false cancels the build */
        rtcSetSceneProgressMonitorFunction(scene, keep_building, NULL);
        rtcCommitScene(scene);
        if ((s = strata_check_stop(ctx, "preview"))) goto done;
        if ((s = embree_status(ctx, device, &errors, "building the scene"))) goto done;
        job.scene = scene;
    } else {
        strata_warn(ctx, "preview: no mesh with faces to render; the image shows only the sky");
    }
    job.cam = make_camera(centre, half, radius, azimuth, elevation, (float)o.width / (float)o.height);
    /* Sun above the camera's left shoulder (up, toward the viewer, to the left). */
    job.sun_direction = v3_normalize_or(
        v3_add(v3_add(v3_scale(v3(0, 1, 0), 1.0f), v3_scale(job.cam.forward, -0.55f)),
               v3_scale(job.cam.right, -0.5f)),
        v3(0, 1, 0));
    /* Offset relative to the coordinates' magnitude: float spacing grows
     * with distance from the origin. */
    float magnitude = radius + fabsf(centre.x) + fabsf(centre.y) + fabsf(centre.z);
    job.shadow_offset = 1e-4f * magnitude;

    s = strata_parallel_for(ctx, (size_t)o.height, PREVIEW_ROWS_PER_CHUNK, render_rows, &job);
    if (s == STRATA_ERR_INTERRUPTED && strata_stop_requested()) s = strata_check_stop(ctx, "preview");
    if (s) goto done;
    s = strata_progress(ctx, "preview", 1.0);

done:
    if (scene) rtcReleaseScene(scene);
    if (device) rtcReleaseDevice(device);
    for (size_t k = 0; k < nprepared; k++) {
        strata_geo_release(prepared[k].triangles);
        strata_free(prepared[k].vertices);
    }
    strata_free(prepared);
    if (s) {
        strata_free(image);
        return s;
    }
    *rgb = image;
    *width = o.width;
    *height = o.height;
    return STRATA_OK;
}

strata_status strata_preview_png(strata_context *ctx, const strata_geo *const *meshes, size_t n,
                                 const strata_preview_opts *opts, const char *path) {
    if (!path) return strata_fail(ctx, STRATA_ERR_INVALID, "preview: no output path");
    unsigned char *rgb = NULL;
    int width = 0, height = 0;
    strata_status s = strata_render_preview(ctx, meshes, n, opts, &rgb, &width, &height);
    if (s) return s;
    s = strata_png_write_rgb8(ctx, path, width, height, rgb);
    strata_free(rgb);
    return s;
}
