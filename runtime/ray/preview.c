/* Preview rendering with Embree 3: one ray-traced image of a set of meshes
 * that an artist can judge a level by: its vertex colours and baked ambient
 * occlusion under a sun with shadows and a sky, from a camera that fills the
 * frame with the level; or a top-down map; or any attribute in false colour.
 *
 * Conventions (ray.h leaves these to the implementation):
 *  - World: right-handed, +Y up (glTF 2.0, section 3.4 "Coordinate System and
 *    Units"). Image rows run top to bottom, so +Y is up in the picture.
 *  - Directions from angles: one convention for the camera and the sun,
 *      d(az, el) = (sin(az) cos(el), sin(el), cos(az) cos(el)),
 *    azimuth measured from +Z toward +X (azimuth 90 is +X; positive azimuth
 *    turns counter-clockwise seen from above, the right-hand rule about +Y),
 *    elevation above the horizon. The camera sits at
 *    target + distance * d(azimuth, elevation) looking back at the
 *    target: azimuth 0 puts it on +Z looking toward -Z with +X to the right of
 *    the image; azimuth 90 puts it on +X looking toward -X with -Z to the
 *    right (right = forward x up). The sun shines from d(sun azimuth, sun
 *    elevation). Because ray.h makes 0 mean "default 35" for the camera, pass
 *    360 for the straight front view (the Lua layer sets angles_given).
 *    Camera elevation is clamped to [-89, 89] degrees so "up" stays defined.
 *  - Framing (perspective): the camera's orientation comes from the angles;
 *    its position is the one at which the projection of every triangle corner
 *    fits the image with PREVIEW_FILL of the frame used, exactly on the
 *    tighter of the two axes and centred on the other (see fit_camera). So
 *    the level fills the frame whatever its shape, unlike a bounding sphere.
 *    target (and distance) override: the camera looks at target from distance,
 *    or from the nearest distance that still shows every corner. fov is the
 *    vertical field of view (default 40 degrees).
 *  - Map view: orthographic, straight down (-Y), +X to the right and -Z up in
 *    the image (north up when -Z is north); it frames the XZ bounds of the
 *    triangle corners (centred on target's x and z when given). The angles,
 *    distance and fov do not apply.
 *  - Size: width = height = 0 gives 1280 x 720; one of them 0 is derived from
 *    the other at 16:9. Each side must be 1..8192.
 *  - Meshes without faces (and point clouds, curves) are skipped. When nothing
 *    is left the result is the sky gradient alone, not an error, so a recipe
 *    that produced an empty level still gets a preview.
 *  - Shading, in linear light: albedo * (sun + sky).
 *      albedo: "Cd" (point, vertex, face or detail, float x3/x4, linear) when
 *        use_colour, otherwise a neutral clay.
 *      sun: sun_colour * max(0, N.L), times 0 or 1 from one shadow ray.
 *      sky: a hemisphere light (sky colour from above, ground bounce from
 *        below, blended by N.y: the "hemisphere light" of three.js, Unity's
 *        trilight ambient) times ambient occlusion: the AO attribute (first
 *        component, clamped to 0..1) when the mesh has one, otherwise the
 *        fraction of sky_rays short cosine-distributed rays per sample that
 *        escape (PREVIEW_SKY_RAY_REACH of the bounds' diagonal), otherwise 1.
 *    Then times 2^exposure and the ACES filmic curve fitted by Narkowicz
 *    (2016, "ACES Filmic Tone Mapping Curve"), per channel; no blur, bloom or
 *    denoising of any kind. Faces are double-sided: normals are turned toward
 *    the viewer.
 *  - Default sun: perspective, 70 degrees to the left of the camera's azimuth
 *    and 35 degrees up (a key light from the viewer's left side: side light
 *    models relief, where light from behind the camera flattens it; tied to
 *    the camera so relief reads the same from every azimuth); map view, from
 *    the upper left of the image (azimuth 225, elevation 45: the cartographic
 *    hillshade convention, light from the north-west at 45 degrees).
 *  - False colour: the value t = (v - lo) / (hi - lo), clamped to 0..1, through
 *    the viridis ramp (van der Walt and Smith, matplotlib 1.5, 2015; the nine
 *    sRGB stops of viridisLite's viridis(9), interpolated linearly in sRGB):
 *    dark purple (lo) - blue - teal - green - yellow (hi). Unlit except for a
 *    relief factor 0.7 + 0.3 max(0, N.L) without shadows, so a face turned to
 *    the sun shows the ramp's colour exactly; no exposure or tone mapping.
 *    Meshes without the attribute are a neutral grey with the same relief;
 *    NaN or infinite values are magenta. "slope" is the angle between the
 *    mesh's normal ("N", or the winding's) and +Y in degrees, 0 flat, 90 a
 *    wall, more an overhang (range 0..90 unless given).
 *  - Packets: a pixel's 4 samples are one Embree ray packet (rtcIntersect4),
 *    and their shadow and sky rays packets of 4 too (rtcOccluded4).
 *  - Output: 4 samples per pixel on a fixed rotated grid, averaged in linear
 *    light, then the sRGB transfer function (IEC 61966-2-1:1999) to 8 bits.
 *
 * Determinism: every pixel depends only on its own rays (the sky rays'
 * directions are Philox of the pixel and sample index); rows are rendered in
 * fixed chunks by strata_parallel_for, so the image does not depend on the
 * thread count as long as Embree's closest hit does not. Embree does not
 * promise the same BVH for every build thread count, but a closest hit can
 * only change on an exact tie in distance, where the shading is continuous
 * anyway; tests/c/test_ray.c and test_preview.c check 1, 2 and 7 threads give
 * the same bytes. */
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
#define PREVIEW_DEFAULT_FOV_DEG 40.0f
/* The share of the frame's width or height the level spans on the tighter axis. */
#define PREVIEW_FILL 0.96f
#define PREVIEW_SUN_LEFT_DEG 70.0f
#define PREVIEW_SUN_ELEVATION_DEG 35.0f
#define PREVIEW_MAP_SUN_AZIMUTH_DEG 225.0f
#define PREVIEW_MAP_SUN_ELEVATION_DEG 45.0f
/* Sky rays reach this share of the bounds' diagonal: contact shadows of
 * crevices and feet, not the occlusion of the whole valley. */
#define PREVIEW_SKY_RAY_REACH 0.03f
#define PREVIEW_MAX_SKY_RAYS 64
#define PREVIEW_SAMPLES 4 /* one Embree packet of 4 a pixel (trace4) */
_Static_assert(PREVIEW_SAMPLES == 4, "trace4 traces a pixel's samples as one packet of 4");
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
static vec3 v3_sub(vec3 a, vec3 b) { return v3(a.x - b.x, a.y - b.y, a.z - b.z); }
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
static float radians(float deg) { return deg * pi_f / 180.0f; }
/* The one direction convention of camera and sun (see the top of the file). */
static vec3 direction_from_angles(float azimuth_deg, float elevation_deg) {
    float az = radians(azimuth_deg), el = radians(elevation_deg);
    return v3(sinf(az) * cosf(el), sinf(el), cosf(az) * cosf(el));
}

/* A float attribute as the shader reads it: first component only. */
typedef struct attr_ref {
    const float *data;        /* NULL: absent */
    strata_attr_class cls;
    int components;
} attr_ref;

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
    attr_ref ao;              /* the AO attribute */
    attr_ref value;           /* the false colour attribute */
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
    int ortho;
    vec3 origin, forward, right, up;
    float tan_half_vertical, tan_half_horizontal; /* perspective */
    float half_width, half_height;                /* orthographic, world units */
} camera;

enum { FC_NONE, FC_ATTRIBUTE, FC_SLOPE };

typedef struct render_job {
    RTCScene scene;                 /* NULL: sky only */
    const preview_mesh *meshes;
    camera cam;
    vec3 sun_direction;             /* toward the sun */
    float shadow_offset;            /* world units, scaled to the scene */
    float sky_reach;                /* sky rays' length */
    float exposure_scale;           /* 2^exposure */
    int sky_rays;
    int false_colour;               /* FC_* */
    float lo, hi;                   /* false colour range */
    int width, height, use_colour;
    unsigned char *rgb;
} render_job;

/* Linear-light colours of the lighting rig, hand-tuned for a readable image at
 * exposure 0: sun to sky about 3:1 on open flat ground (outdoors on a clear
 * day it is 3:1 to 5:1), so that lit ground of albedo 0.3 lands a little above
 * the middle of the tone curve (sRGB about 150), ground in shadow well below
 * it, and crevices (ambient occlusion) darker again. */
static const vec3 sun_colour = {0.80f, 0.75f, 0.66f};
static const vec3 sky_light = {0.20f, 0.24f, 0.32f};
static const vec3 ground_light = {0.07f, 0.065f, 0.05f};
static const vec3 clay = {0.30f, 0.285f, 0.26f};
/* Background (display values, not lit or tone mapped). */
static const vec3 sky_top = {0.23f, 0.40f, 0.68f};
static const vec3 sky_horizon = {0.66f, 0.74f, 0.84f};
static const vec3 no_value_grey = {0.22f, 0.22f, 0.22f};
static const vec3 bad_value_magenta = {1.0f, 0.0f, 1.0f};

/* Background: a vertical gradient in screen space, t = 0 top .. 1 bottom. */
static vec3 sky_colour(float t) { return v3_mix(sky_top, sky_horizon, sqrtf(clamp01(t))); }

/* sRGB transfer function, IEC 61966-2-1:1999 section 5.2, then 8 bits. */
static unsigned char encode_srgb(float linear) {
    float c = clamp01(linear);
    float s = c <= 0.0031308f ? 12.92f * c : 1.055f * powf(c, 1.0f / 2.4f) - 0.055f;
    return (unsigned char)(s * 255.0f + 0.5f);
}
/* Its inverse, same section. */
static float decode_srgb(float s) { return s <= 0.04045f ? s / 12.92f : powf((s + 0.055f) / 1.055f, 2.4f); }

/* Narkowicz's fit of the ACES filmic curve (2016): a toe, a shoulder that
 * rolls highlights off instead of clipping them, 1 only at infinity. */
static float tone_map(float x) {
    if (!(x > 0.0f)) return 0.0f;
    return clamp01((x * (2.51f * x + 0.03f)) / (x * (2.43f * x + 0.59f) + 0.14f));
}

/* viridis(9) of the viridisLite R package (matplotlib's viridis sampled at
 * 0, 1/8, ..., 1), sRGB bytes: #440154 #472D7B #3B528B #2C728E #21908C #27AD81
 * #5DC863 #AADC32 #FDE725. */
static const unsigned char viridis[9][3] = {
    {0x44, 0x01, 0x54}, {0x47, 0x2D, 0x7B}, {0x3B, 0x52, 0x8B}, {0x2C, 0x72, 0x8E}, {0x21, 0x90, 0x8C},
    {0x27, 0xAD, 0x81}, {0x5D, 0xC8, 0x63}, {0xAA, 0xDC, 0x32}, {0xFD, 0xE7, 0x25}};

/* The ramp at t in 0..1, in linear light (interpolated in sRGB, as matplotlib does). */
static vec3 ramp_colour(float t) {
    float x = clamp01(t) * 8.0f;
    int i = (int)x;
    if (i > 7) i = 7;
    float f = x - (float)i;
    float c[3];
    for (int k = 0; k < 3; k++)
        c[k] = decode_srgb(((1.0f - f) * viridis[i][k] + f * viridis[i + 1][k]) / 255.0f);
    return v3(c[0], c[1], c[2]);
}

/* Embree's barycentrics: hit = (1-u-v) p0 + u p1 + v p2 (Embree 3 API docs,
 * RTC_GEOMETRY_TYPE_TRIANGLE). Blend of a per-point or per-corner float
 * attribute (first 3 components). */
static vec3 interpolate3(const float *data, int components, int per_corner, const uint32_t *corners,
                         unsigned triangle, float u, float v) {
    float w[3] = {1.0f - u - v, u, v};
    vec3 r = v3(0, 0, 0);
    for (int k = 0; k < 3; k++) {
        size_t element = per_corner ? (size_t)triangle * 3 + (size_t)k : corners[(size_t)triangle * 3 + (size_t)k];
        const float *p = data + element * (size_t)components;
        r = v3_add(r, v3_scale(v3(p[0], p[1], p[2]), w[k]));
    }
    return r;
}

/* The first component of an attribute at a hit. */
static float sample_attr(const attr_ref *a, const uint32_t *corners, unsigned triangle, float u, float v) {
    size_t nc = (size_t)a->components;
    switch (a->cls) {
    case STRATA_POINT:
    case STRATA_VERTEX: {
        float w[3] = {1.0f - u - v, u, v}, r = 0.0f;
        for (int k = 0; k < 3; k++) {
            size_t e = a->cls == STRATA_VERTEX ? (size_t)triangle * 3 + (size_t)k : corners[(size_t)triangle * 3 + (size_t)k];
            r += w[k] * a->data[e * nc];
        }
        return r;
    }
    case STRATA_FACE:
        return a->data[(size_t)triangle * nc];
    default:
        return a->data[0];
    }
}

static vec3 base_colour(const render_job *job, const preview_mesh *m, unsigned triangle, float u, float v) {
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
    return clay;
}

/* Angle between the mesh's own normal (as stored, or from the winding:
 * counter-clockwise is the front) and +Y, in degrees: 0 flat ground, 90 a
 * vertical wall, more an overhang. Not the normal turned toward the viewer. */
static float slope_degrees(const preview_mesh *m, unsigned triangle, float u, float v) {
    vec3 n;
    if (m->normals) {
        n = interpolate3(m->normals, 3, m->normals_per_corner, m->corners, triangle, u, v);
    } else {
        const uint32_t *c = m->corners + (size_t)triangle * 3;
        const float *p0 = m->vertices + 3 * (size_t)c[0], *p1 = m->vertices + 3 * (size_t)c[1],
                    *p2 = m->vertices + 3 * (size_t)c[2];
        n = v3_cross(v3(p1[0] - p0[0], p1[1] - p0[1], p1[2] - p0[2]), v3(p2[0] - p0[0], p2[1] - p0[1], p2[2] - p0[2]));
    }
    n = v3_normalize_or(n, v3(0, 1, 0));
    return acosf(fmaxf(-1.0f, fminf(1.0f, n.y))) * (180.0f / pi_f);
}

/* Occlusion test of up to 4 rays at once (lanes with active[i] set): open[i]
 * becomes 1 for a ray that reaches tfar unblocked. */
static void occluded4(RTCScene scene, const int active[4], const vec3 org[4], const vec3 dir[4], float tfar,
                      int open[4]) {
    _Alignas(16) int valid[4];
    struct RTCRay4 ray;
    memset(&ray, 0, sizeof ray);
    int any = 0;
    for (int i = 0; i < 4; i++) {
        valid[i] = active[i] ? -1 : 0;
        any |= active[i];
        ray.org_x[i] = org[i].x;
        ray.org_y[i] = org[i].y;
        ray.org_z[i] = org[i].z;
        ray.dir_x[i] = dir[i].x;
        ray.dir_y[i] = dir[i].y;
        ray.dir_z[i] = dir[i].z;
        ray.tnear[i] = 0.0f;
        ray.tfar[i] = tfar;
        ray.mask[i] = 0xFFFFFFFFu;
    }
    if (!any) return;
    struct RTCIntersectContext context;
    rtcInitIntersectContext(&context);
    rtcOccluded4(valid, scene, &context, &ray);
    /* Embree sets tfar to -inf when the ray is blocked. */
    for (int i = 0; i < 4; i++)
        if (active[i]) open[i] = ray.tfar[i] >= 0.0f;
}

/* A cosine-distributed direction around n for sky ray r of a sample: Philox
 * keyed by (pixel, sample, ray), mapped to the hemisphere by Malley's method
 * (uniform disc, projected up), in the basis of Duff et al. 2017, "Building
 * an Orthonormal Basis, Revisited" (JCGT 6(1)). */
static vec3 sky_direction(vec3 n, uint64_t sample_key, int r) {
    float sign = copysignf(1.0f, n.z);
    float a = -1.0f / (sign + n.z), b = n.x * n.y * a;
    vec3 t1 = v3(1.0f + sign * n.x * n.x * a, sign * b, -sign * n.x);
    vec3 t2 = v3(b, sign + n.y * n.y * a, -n.y);
    strata_rng_out q = strata_philox(sample_key, 0x736b79u /* "sky" */, (uint64_t)r);
    float u1 = (float)(q.v[0] >> 8) * (1.0f / 16777216.0f), u2 = (float)(q.v[1] >> 8) * (1.0f / 16777216.0f);
    float radius = sqrtf(u1), phi = 2.0f * pi_f * u2;
    float x = radius * cosf(phi), y = radius * sinf(phi), z = sqrtf(fmaxf(0.0f, 1.0f - u1));
    return v3_add(v3_add(v3_scale(t1, x), v3_scale(t2, y)), v3_scale(n, z));
}

/* Colours of the 4 camera rays of one pixel (linear light, already tone
 * mapped), traced as one Embree packet: the rays are coherent, and each
 * lane's result depends only on its own ray, as with single rays. */
static void trace4(const render_job *job, const vec3 org[4], const vec3 dir[4], const float sky_t[4],
                   uint64_t pixel_key, vec3 out[4]) {
    if (!job->scene) {
        for (int i = 0; i < 4; i++) out[i] = sky_colour(sky_t[i]);
        return;
    }
    _Alignas(16) int valid[4] = {-1, -1, -1, -1};
    struct RTCRayHit4 rh;
    memset(&rh, 0, sizeof rh);
    for (int i = 0; i < 4; i++) {
        rh.ray.org_x[i] = org[i].x;
        rh.ray.org_y[i] = org[i].y;
        rh.ray.org_z[i] = org[i].z;
        rh.ray.dir_x[i] = dir[i].x;
        rh.ray.dir_y[i] = dir[i].y;
        rh.ray.dir_z[i] = dir[i].z;
        rh.ray.tnear[i] = 0.0f;
        rh.ray.tfar[i] = INFINITY;
        rh.ray.mask[i] = 0xFFFFFFFFu;
        rh.hit.geomID[i] = RTC_INVALID_GEOMETRY_ID;
        rh.hit.instID[0][i] = RTC_INVALID_GEOMETRY_ID;
    }
    struct RTCIntersectContext context;
    rtcInitIntersectContext(&context);
    context.flags = RTC_INTERSECT_CONTEXT_FLAG_COHERENT;
    rtcIntersect4(valid, job->scene, &context, &rh);

    /* per lane: what the sun and the sky need */
    int lit[4] = {0}, wants_sky[4] = {0}, open_sun[4] = {0};
    float lambert[4] = {0}, occlusion[4] = {1, 1, 1, 1};
    vec3 normal[4], albedo[4], origin[4];
    for (int i = 0; i < 4; i++) {
        if (rh.hit.geomID[i] == RTC_INVALID_GEOMETRY_ID) {
            out[i] = sky_colour(sky_t[i]);
            continue;
        }
        const preview_mesh *m = &job->meshes[rh.hit.geomID[i]];
        unsigned triangle = rh.hit.primID[i];
        float u = rh.hit.u[i], v = rh.hit.v[i];
        vec3 to_eye = v3_scale(dir[i], -1.0f);
        /* Geometric normal turned toward the viewer: faces are double-sided. */
        vec3 geometric = v3_normalize_or(v3(rh.hit.Ng_x[i], rh.hit.Ng_y[i], rh.hit.Ng_z[i]), to_eye);
        if (v3_dot(geometric, to_eye) < 0.0f) geometric = v3_scale(geometric, -1.0f);
        vec3 n = geometric;
        if (m->normals) {
            n = v3_normalize_or(interpolate3(m->normals, 3, m->normals_per_corner, m->corners, triangle, u, v),
                                geometric);
            /* Flip with the face, not with the view: near silhouettes a smooth
             * normal may face slightly away from the eye and must stay as it is. */
            if (v3_dot(n, geometric) < 0.0f) n = v3_scale(n, -1.0f);
        }
        normal[i] = n;
        lambert[i] = v3_dot(n, job->sun_direction);

        if (job->false_colour != FC_NONE) {
            float relief = 0.7f + 0.3f * fmaxf(0.0f, lambert[i]);
            vec3 c;
            if (job->false_colour == FC_SLOPE || m->value.data) {
                float value = job->false_colour == FC_SLOPE ? slope_degrees(m, triangle, u, v)
                                                            : sample_attr(&m->value, m->corners, triangle, u, v);
                c = !isfinite(value) ? bad_value_magenta
                    : ramp_colour(job->hi > job->lo ? (value - job->lo) / (job->hi - job->lo) : 0.5f);
                if (!isfinite(value)) relief = 1.0f;
            } else {
                c = no_value_grey;
            }
            out[i] = v3_scale(c, relief);
            continue;
        }

        albedo[i] = base_colour(job, m, triangle, u, v);
        vec3 hit = v3_add(org[i], v3_scale(dir[i], rh.ray.tfar[i]));
        /* Rays leave the surface pushed off along the geometric normal, so the
         * triangle does not shadow itself. */
        origin[i] = v3_add(hit, v3_scale(geometric, job->shadow_offset));
        lit[i] = lambert[i] > 0.0f && v3_dot(geometric, job->sun_direction) > 0.0f;
        if (m->ao.data) {
            float a = sample_attr(&m->ao, m->corners, triangle, u, v);
            occlusion[i] = isfinite(a) ? clamp01(a) : 1.0f;
        } else if (job->sky_rays > 0) {
            wants_sky[i] = 1;
        }
        out[i] = v3(-1.0f, 0.0f, 0.0f); /* shaded below */
    }

    vec3 sun_dirs[4] = {job->sun_direction, job->sun_direction, job->sun_direction, job->sun_direction};
    occluded4(job->scene, lit, origin, sun_dirs, INFINITY, open_sun);
    if (wants_sky[0] | wants_sky[1] | wants_sky[2] | wants_sky[3]) {
        int open_count[4] = {0};
        for (int r = 0; r < job->sky_rays; r++) {
            vec3 dirs[4];
            int open[4] = {0};
            for (int i = 0; i < 4; i++)
                dirs[i] = wants_sky[i] ? sky_direction(normal[i], pixel_key * 4 + (uint64_t)i, r) : v3(0, 1, 0);
            occluded4(job->scene, wants_sky, origin, dirs, job->sky_reach, open);
            for (int i = 0; i < 4; i++) open_count[i] += open[i];
        }
        for (int i = 0; i < 4; i++)
            if (wants_sky[i]) occlusion[i] = (float)open_count[i] / (float)job->sky_rays;
    }
    for (int i = 0; i < 4; i++) {
        if (!(out[i].x < 0.0f)) continue; /* sky or false colour */
        float sun = lit[i] && open_sun[i] ? lambert[i] : 0.0f;
        vec3 sky = v3_scale(v3_mix(ground_light, sky_light, 0.5f + 0.5f * normal[i].y), occlusion[i]);
        vec3 light = v3_add(v3_scale(sun_colour, sun), sky);
        vec3 c = v3_scale(v3_mul(albedo[i], light), job->exposure_scale);
        out[i] = v3(tone_map(c.x), tone_map(c.y), tone_map(c.z));
    }
}

static strata_status render_rows(void *user, size_t begin, size_t end) {
    const render_job *job = user;
    /* Fixed sub-pixel positions: the 4-sample rotated grid (RGSS), which
     * resolves near-horizontal and near-vertical edges in 4 steps each where
     * a 2x2 ordered grid gives 2. */
    static const float offsets[PREVIEW_SAMPLES][2] = {
        {0.375f, 0.125f}, {0.875f, 0.375f}, {0.125f, 0.625f}, {0.625f, 0.875f}};
    float inv_w = 1.0f / (float)job->width, inv_h = 1.0f / (float)job->height;
    const camera *cam = &job->cam;
    for (size_t y = begin; y < end; y++) {
        if (strata_stop_requested()) return STRATA_ERR_INTERRUPTED;
        unsigned char *row = job->rgb + y * (size_t)job->width * 3;
        for (int x = 0; x < job->width; x++) {
            vec3 org[PREVIEW_SAMPLES], dir[PREVIEW_SAMPLES], colour[PREVIEW_SAMPLES];
            float sky_t[PREVIEW_SAMPLES];
            for (int s = 0; s < PREVIEW_SAMPLES; s++) {
                float px = ((float)x + offsets[s][0]) * inv_w, py = ((float)y + offsets[s][1]) * inv_h;
                /* NDC: x -1 left .. 1 right; y 1 top .. -1 bottom (rows run down). */
                float ndc_x = 2.0f * px - 1.0f, ndc_y = 1.0f - 2.0f * py;
                org[s] = cam->origin;
                dir[s] = cam->forward;
                if (cam->ortho) {
                    org[s] = v3_add(org[s], v3_add(v3_scale(cam->right, ndc_x * cam->half_width),
                                                   v3_scale(cam->up, ndc_y * cam->half_height)));
                } else {
                    vec3 d = v3_add(cam->forward, v3_add(v3_scale(cam->right, ndc_x * cam->tan_half_horizontal),
                                                         v3_scale(cam->up, ndc_y * cam->tan_half_vertical)));
                    dir[s] = v3_normalize_or(d, cam->forward);
                }
                sky_t[s] = py;
            }
            trace4(job, org, dir, sky_t, (uint64_t)y * (uint64_t)job->width + (uint64_t)x, colour);
            vec3 sum = v3_add(v3_add(colour[0], colour[1]), v3_add(colour[2], colour[3]));
            float k = 1.0f / (float)PREVIEW_SAMPLES;
            row[3 * x + 0] = encode_srgb(sum.x * k);
            row[3 * x + 1] = encode_srgb(sum.y * k);
            row[3 * x + 2] = encode_srgb(sum.z * k);
        }
    }
    return STRATA_OK;
}

/* Extremes of the triangle corners' projections for fitting a camera of a
 * given orientation. With a = p.right, c = p.up, b = p.forward: */
typedef struct fit_extent {
    float r_max, l_min;   /* max(a - th b), min(a + th b) */
    float u_max, d_min;   /* max(c - tv b), min(c + tv b) */
    float a_lo, a_hi, c_lo, c_hi, b_lo, b_hi;
    float lo[3], hi[3];   /* world bounds of the corners */
    float need;           /* with a target: max(max(|a - ta| / th, |c - tc| / tv) - (b - tb)) */
    size_t count;
} fit_extent;

static strata_status measure(strata_context *ctx, const preview_mesh *meshes, size_t n, const camera *cam,
                             float th, float tv, const vec3 *target, fit_extent *e) {
    float ta = 0.0f, tc = 0.0f, tb = 0.0f;
    if (target) {
        ta = v3_dot(*target, cam->right);
        tc = v3_dot(*target, cam->up);
        tb = v3_dot(*target, cam->forward);
    }
    e->need = -INFINITY;
    e->r_max = e->u_max = -INFINITY;
    e->l_min = e->d_min = INFINITY;
    e->a_lo = e->c_lo = e->b_lo = INFINITY;
    e->a_hi = e->c_hi = e->b_hi = -INFINITY;
    for (int k = 0; k < 3; k++) {
        e->lo[k] = INFINITY;
        e->hi[k] = -INFINITY;
    }
    e->count = 0;
    for (size_t i = 0; i < n; i++) {
        const strata_geo *t = meshes[i].triangles;
        const float *P = meshes[i].vertices;
        size_t nc = t->nfaces * 3;
        for (size_t c = 0; c < nc; c++) {
            if ((c & 0xFFFF) == 0xFFFF) {
                strata_status s = strata_check_stop(ctx, "preview");
                if (s) return s;
            }
            const float *p = P + 3 * (size_t)meshes[i].corners[c];
            vec3 q = v3(p[0], p[1], p[2]);
            for (int k = 0; k < 3; k++) {
                e->lo[k] = fminf(e->lo[k], p[k]);
                e->hi[k] = fmaxf(e->hi[k], p[k]);
            }
            float a = v3_dot(q, cam->right), cc = v3_dot(q, cam->up), b = v3_dot(q, cam->forward);
            e->r_max = fmaxf(e->r_max, a - th * b);
            e->l_min = fminf(e->l_min, a + th * b);
            e->u_max = fmaxf(e->u_max, cc - tv * b);
            e->d_min = fminf(e->d_min, cc + tv * b);
            e->a_lo = fminf(e->a_lo, a);
            e->a_hi = fmaxf(e->a_hi, a);
            e->c_lo = fminf(e->c_lo, cc);
            e->c_hi = fmaxf(e->c_hi, cc);
            e->b_lo = fminf(e->b_lo, b);
            e->b_hi = fmaxf(e->b_hi, b);
            if (target) e->need = fmaxf(e->need, fmaxf(fabsf(a - ta) / th, fabsf(cc - tc) / tv) - (b - tb));
        }
        e->count += nc;
    }
    return STRATA_OK;
}

/* Orientation of a perspective camera from (azimuth, elevation). */
static camera orient(float azimuth_deg, float elevation_deg, float fov_deg, float aspect) {
    camera cam;
    memset(&cam, 0, sizeof cam);
    if (elevation_deg > 89.0f) elevation_deg = 89.0f;
    if (elevation_deg < -89.0f) elevation_deg = -89.0f;
    vec3 from_target = direction_from_angles(azimuth_deg, elevation_deg);
    cam.tan_half_vertical = tanf(0.5f * radians(fov_deg));
    cam.tan_half_horizontal = cam.tan_half_vertical * aspect;
    cam.forward = v3_scale(from_target, -1.0f);
    cam.right = v3_normalize_or(v3_cross(cam.forward, v3(0, 1, 0)), v3(1, 0, 0));
    cam.up = v3_cross(cam.right, cam.forward);
    return cam;
}

/* Places a perspective camera of fixed orientation so the corners fill the
 * frame. In camera coordinates a corner is x = a - cx across and z = b - cz
 * along the view; it is inside the horizontal field when |x| <= th z, that is
 * a - th b <= cx - th cz and a + th b >= cx + th cz. The largest cz (nearest
 * camera) meeting both for every corner has both tight:
 *   cx = (R + L) / 2, cz = (L - R) / (2 th), with R = max(a - th b), L = min(a + th b);
 * likewise vertically. The camera takes the smaller cz (farther back) of the
 * two, and on the axis with room to spare the same midpoint formula centres
 * the level. th and tv are the half-field tangents shrunk by PREVIEW_FILL. */
static void fit_camera(camera *cam, const fit_extent *e, float th, float tv) {
    float cx = 0.5f * (e->r_max + e->l_min), cy = 0.5f * (e->u_max + e->d_min);
    float cz = fminf((e->l_min - e->r_max) / (2.0f * th), (e->d_min - e->u_max) / (2.0f * tv));
    /* A degenerate level (a single point): stand back one unit so the view
     * is defined. */
    float size = fmaxf(fmaxf(e->a_hi - e->a_lo, e->c_hi - e->c_lo), e->b_hi - e->b_lo);
    float magnitude = fmaxf(fabsf(e->b_lo), fabsf(e->b_hi));
    if (!(size > 1e-6f * (1.0f + magnitude))) cz = e->b_lo - 1.0f;
    cam->origin = v3_add(v3_add(v3_scale(cam->right, cx), v3_scale(cam->up, cy)), v3_scale(cam->forward, cz));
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

static attr_ref find_scalar(const strata_geo *t, const char *name) {
    static const strata_attr_class classes[] = {STRATA_VERTEX, STRATA_POINT, STRATA_FACE};
    attr_ref r = {NULL, STRATA_POINT, 0};
    if (!name || !*name) return r;
    const strata_attr *a = find_float_attr(t, name, 1, classes, 3);
    if (a) {
        r.data = a->data->data;
        r.cls = a->cls;
        r.components = a->components;
    }
    return r;
}

static strata_status prepare_mesh(strata_context *ctx, const strata_geo *g, size_t index, const char *ao_name,
                                  const char *value_name, preview_mesh *m) {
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
    m->ao = find_scalar(t, ao_name);
    m->value = find_scalar(t, value_name);
    return STRATA_OK;
}

/* min..max of the finite values of the false colour attribute over the
 * elements the triangles use (a cropped mesh's unused points do not count). */
static void value_range(const preview_mesh *meshes, size_t n, float *lo, float *hi) {
    *lo = INFINITY;
    *hi = -INFINITY;
    for (size_t i = 0; i < n; i++) {
        const attr_ref *a = &meshes[i].value;
        if (!a->data) continue;
        size_t ntri = meshes[i].triangles->nfaces;
        size_t count = a->cls == STRATA_FACE ? ntri : ntri * 3;
        for (size_t e = 0; e < count; e++) {
            size_t element = a->cls == STRATA_POINT ? meshes[i].corners[e] : e;
            float v = a->data[element * (size_t)a->components];
            if (!isfinite(v)) continue;
            *lo = fminf(*lo, v);
            *hi = fmaxf(*hi, v);
        }
    }
    if (!(*lo <= *hi)) {
        *lo = 0.0f;
        *hi = 1.0f;
    }
}

static strata_status embree_status(strata_context *ctx, RTCDevice device, const embree_errors *errors,
                                   const char *what) {
    enum RTCError code = rtcGetDeviceError(device);
    if (code == RTC_ERROR_NONE && !__atomic_load_n(&errors->recorded, __ATOMIC_ACQUIRE)) return STRATA_OK;
    strata_status s = code == RTC_ERROR_OUT_OF_MEMORY ? STRATA_ERR_NOMEM : STRATA_ERR_INTERNAL;
    return strata_fail(ctx, s, "preview: %s failed: %s", what,
                       errors->recorded ? errors->message : "Embree reported an error without a message");
}

static strata_status check_options(strata_context *ctx, const strata_preview_opts *o) {
    if (o->view != STRATA_PREVIEW_PERSPECTIVE && o->view != STRATA_PREVIEW_MAP)
        return strata_fail(ctx, STRATA_ERR_INVALID, "preview: view %d is neither perspective (0) nor map (1)", o->view);
    if (o->fov_deg != 0.0f && !(o->fov_deg > 1.0f && o->fov_deg < 170.0f))
        return strata_fail(ctx, STRATA_ERR_INVALID, "preview: fov must be more than 1 and less than 170 degrees, got %g",
                           (double)o->fov_deg);
    if (!(o->distance >= 0.0f) || !isfinite(o->distance))
        return strata_fail(ctx, STRATA_ERR_INVALID, "preview: distance must be more than 0 (or 0 to frame the level), got %g",
                           (double)o->distance);
    if (o->target_given && !(isfinite(o->target[0]) && isfinite(o->target[1]) && isfinite(o->target[2])))
        return strata_fail(ctx, STRATA_ERR_INVALID, "preview: target must be finite");
    if (o->sun_given && !(isfinite(o->sun_azimuth_deg) && o->sun_elevation_deg >= -90.0f && o->sun_elevation_deg <= 90.0f))
        return strata_fail(ctx, STRATA_ERR_INVALID,
                           "preview: sun needs a finite azimuth and an elevation from -90 to 90 degrees, got %g, %g",
                           (double)o->sun_azimuth_deg, (double)o->sun_elevation_deg);
    if (!(o->exposure >= -20.0f && o->exposure <= 20.0f))
        return strata_fail(ctx, STRATA_ERR_INVALID, "preview: exposure must be from -20 to 20 stops, got %g", (double)o->exposure);
    if (o->sky_rays < 0 || o->sky_rays > PREVIEW_MAX_SKY_RAYS)
        return strata_fail(ctx, STRATA_ERR_INVALID, "preview: sky_rays must be from 0 to %d, got %d", PREVIEW_MAX_SKY_RAYS,
                           o->sky_rays);
    if (o->range_given && !(isfinite(o->range[0]) && isfinite(o->range[1]) && o->range[0] < o->range[1]))
        return strata_fail(ctx, STRATA_ERR_INVALID, "preview: range must be two finite numbers, low < high, got %g, %g",
                           (double)o->range[0], (double)o->range[1]);
    if (o->false_colour && !*o->false_colour)
        return strata_fail(ctx, STRATA_ERR_INVALID, "preview: false_colour names no attribute (empty string)");
    return STRATA_OK;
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
    strata_status s = check_options(ctx, &o);
    if (s) return s;
    float fov = o.fov_deg != 0.0f ? o.fov_deg : PREVIEW_DEFAULT_FOV_DEG;
    int slope = o.false_colour && strcmp(o.false_colour, "slope") == 0;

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

    s = strata_progress(ctx, "preview", 0.0);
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
    const char *ao_name = o.ao ? o.ao : "ao";
    const char *value_name = o.false_colour && !slope ? o.false_colour : NULL;
    int any_value = 0;
    for (size_t i = 0; i < n; i++) {
        const strata_geo *g = meshes[i];
        if (g->kind != STRATA_MESH || g->nfaces == 0) continue;
        s = prepare_mesh(ctx, g, i, ao_name, value_name, &prepared[nprepared]);
        nprepared++; /* counted even on failure, so cleanup releases what it holds */
        if (s) goto done;
        any_value |= prepared[nprepared - 1].value.data != NULL;
    }
    if (value_name && nprepared > 0 && !any_value) {
        s = strata_fail(ctx, STRATA_ERR_INVALID,
                        "preview: false_colour: no mesh has a float point, vertex or face attribute '%s'", value_name);
        goto done;
    }

    render_job job;
    memset(&job, 0, sizeof job);
    job.meshes = prepared;
    job.width = o.width;
    job.height = o.height;
    job.use_colour = o.use_colour;
    job.rgb = image;
    job.sky_rays = o.sky_rays;
    job.exposure_scale = exp2f(o.exposure);
    job.false_colour = slope ? FC_SLOPE : value_name ? FC_ATTRIBUTE : FC_NONE;
    if (o.range_given) {
        job.lo = o.range[0];
        job.hi = o.range[1];
    } else if (slope) {
        job.lo = 0.0f;
        job.hi = 90.0f;
    } else if (value_name) {
        value_range(prepared, nprepared, &job.lo, &job.hi);
    }

    float aspect = (float)o.width / (float)o.height;
    strata_preview_info info;
    memset(&info, 0, sizeof info);
    vec3 centre = v3(0, 0, 0);
    float diagonal = 1.0f;
    if (nprepared > 0) {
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

    /* The camera. */
    if (o.view == STRATA_PREVIEW_MAP) {
        camera cam;
        memset(&cam, 0, sizeof cam);
        cam.ortho = 1;
        cam.forward = v3(0, -1, 0);
        cam.right = v3(1, 0, 0);
        cam.up = v3(0, 0, -1); /* right = forward x up: +X right, -Z up */
        fit_extent e;
        if ((s = measure(ctx, prepared, nprepared, &cam, 0.0f, 0.0f, NULL, &e))) goto done;
        float cx = 0.0f, cz = 0.0f, hx = 1.0f, hz = 1.0f, top = 0.0f;
        if (e.count > 0) {
            cx = 0.5f * (e.lo[0] + e.hi[0]);
            cz = 0.5f * (e.lo[2] + e.hi[2]);
            if (o.target_given) {
                cx = o.target[0];
                cz = o.target[2];
            }
            hx = fmaxf(fabsf(e.hi[0] - cx), fabsf(e.lo[0] - cx));
            hz = fmaxf(fabsf(e.hi[2] - cz), fabsf(e.lo[2] - cz));
            top = e.hi[1];
            centre = v3(0.5f * (e.lo[0] + e.hi[0]), 0.5f * (e.lo[1] + e.hi[1]), 0.5f * (e.lo[2] + e.hi[2]));
            diagonal = sqrtf(v3_dot(v3_sub(v3(e.hi[0], e.hi[1], e.hi[2]), v3(e.lo[0], e.lo[1], e.lo[2])),
                                    v3_sub(v3(e.hi[0], e.hi[1], e.hi[2]), v3(e.lo[0], e.lo[1], e.lo[2]))));
        }
        float half_h = fmaxf(hz, hx / aspect) / PREVIEW_FILL;
        if (!(half_h > 0.0f)) half_h = 1.0f;
        cam.half_height = half_h;
        cam.half_width = half_h * aspect;
        float lift = 0.01f * (diagonal + 1.0f);
        cam.origin = v3(cx, top + lift, cz);
        job.cam = cam;
        info.target[0] = cx;
        info.target[1] = top;
        info.target[2] = cz;
        info.distance = 0.0f;
        float sun_az = o.sun_given ? o.sun_azimuth_deg : PREVIEW_MAP_SUN_AZIMUTH_DEG;
        float sun_el = o.sun_given ? o.sun_elevation_deg : PREVIEW_MAP_SUN_ELEVATION_DEG;
        job.sun_direction = direction_from_angles(sun_az, sun_el);
    } else {
        camera cam = orient(azimuth, elevation, fov, aspect);
        float th = cam.tan_half_horizontal * PREVIEW_FILL, tv = cam.tan_half_vertical * PREVIEW_FILL;
        vec3 target = o.target_given ? v3(o.target[0], o.target[1], o.target[2]) : v3(0, 0, 0);
        fit_extent e;
        if ((s = measure(ctx, prepared, nprepared, &cam, th, tv, o.target_given ? &target : NULL, &e))) goto done;
        float distance = o.distance;
        if (e.count > 0) {
            centre = v3(0.5f * (e.lo[0] + e.hi[0]), 0.5f * (e.lo[1] + e.hi[1]), 0.5f * (e.lo[2] + e.hi[2]));
            vec3 span = v3(e.hi[0] - e.lo[0], e.hi[1] - e.lo[1], e.hi[2] - e.lo[2]);
            diagonal = sqrtf(v3_dot(span, span));
            if (!o.target_given) {
                fit_camera(&cam, &e, th, tv);
                /* the target: where the centre ray meets the depth of the bounds' centre */
                target = v3_add(cam.origin, v3_scale(cam.forward, v3_dot(v3_sub(centre, cam.origin), cam.forward)));
            } else if (distance == 0.0f) {
                /* the nearest distance from which every corner is inside the
                 * field around target: |a - ta| <= th (b - tb + D), likewise c */
                distance = e.need;
                if (!(distance > 1e-3f * (diagonal + 1.0f))) distance = 1e-3f * (diagonal + 1.0f);
            }
        } else if (!o.target_given) {
            target = v3(0, 0, 0);
            if (distance == 0.0f) distance = 5.0f;
        }
        if (distance > 0.0f || o.target_given)
            cam.origin = v3_sub(target, v3_scale(cam.forward, distance));
        info.target[0] = target.x;
        info.target[1] = target.y;
        info.target[2] = target.z;
        info.distance = v3_dot(v3_sub(target, cam.origin), cam.forward);
        job.cam = cam;
        float sun_az = o.sun_given ? o.sun_azimuth_deg : azimuth - PREVIEW_SUN_LEFT_DEG;
        float sun_el = o.sun_given ? o.sun_elevation_deg : PREVIEW_SUN_ELEVATION_DEG;
        job.sun_direction = direction_from_angles(sun_az, sun_el);
    }
    info.range[0] = job.lo;
    info.range[1] = job.hi;
    /* Offset relative to the coordinates' magnitude: float spacing grows
     * with distance from the origin. */
    float magnitude = 0.5f * diagonal + fabsf(centre.x) + fabsf(centre.y) + fabsf(centre.z);
    job.shadow_offset = 1e-4f * magnitude;
    job.sky_reach = PREVIEW_SKY_RAY_REACH * diagonal;

    s = strata_parallel_for(ctx, (size_t)o.height, PREVIEW_ROWS_PER_CHUNK, render_rows, &job);
    if (s == STRATA_ERR_INTERRUPTED && strata_stop_requested()) s = strata_check_stop(ctx, "preview");
    if (s) goto done;
    s = strata_progress(ctx, "preview", 1.0);
    if (!s && o.info) *o.info = info;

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
