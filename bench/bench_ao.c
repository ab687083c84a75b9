/* Ambient occlusion throughput (issue 12): strata_ambient_occlusion against a
 * bare Embree loop shooting the same rays (the same directions, origins and
 * ranges; one rtcOccluded1 per ray, one thread) on the same mesh, in one
 * process. Prints JSON: rays per second, wall and CPU seconds, and the ratio
 * strata / bare at one thread (the aim: >= 0.8).
 *   ./build/strata run recipes/canyon.lua            # writes out/canyon/terrain.glb
 *   ./build/bench/bench_ao [mesh.glb] [rays per point]  */
#define _POSIX_C_SOURCE 200809L
#include "ray/ao.h"
#include "io/io.h"
#include "bench_util.h"
#include <embree3/rtcore.h>
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <time.h>


/* the same frame and directions as runtime/ray/ao.c */
static void basis(const float n[3], float t[3], float b[3]) {
    float sign = copysignf(1.0f, n[2]);
    float a = -1.0f / (sign + n[2]), c = n[0] * n[1] * a;
    t[0] = 1.0f + sign * n[0] * n[0] * a; t[1] = sign * c; t[2] = -sign * n[0];
    b[0] = c; b[1] = sign + n[1] * n[1] * a; b[2] = -n[1];
}

int main(int argc, char **argv) {
    const char *path = argc > 1 ? argv[1] : "out/canyon/terrain.glb";
    int rays = argc > 2 ? atoi(argv[2]) : 64;
    strata_context *ctx = strata_context_new();
    strata_geo *m = NULL, *tri = NULL;
    if (strata_load(ctx, path, &m) || strata_geo_triangulate(ctx, m, &tri) || strata_geo_compute_normals(ctx, tri)) {
        fprintf(stderr, "bench_ao: %s\n", strata_last_error(ctx));
        return 1;
    }
    const size_t np = tri->npoints;
    float *ao = malloc(np * sizeof *ao);
    strata_ao_opts o = {rays, 10.0f, 0.01f, 0};
    double strata_wall[2] = {0, 0}, strata_cpu[2] = {0, 0};
    uint64_t cast = 0;
    for (int th = 1; th <= 2; th++) {
        strata_context_set_threads(ctx, th);
        double w0 = bench_wall_now(), c0 = bench_cpu_now();
        if (strata_ambient_occlusion(ctx, tri, NULL, 0, &o, ao, &cast)) { fprintf(stderr, "%s\n", strata_last_error(ctx)); return 1; }
        strata_wall[th - 1] = bench_wall_now() - w0;
        strata_cpu[th - 1] = bench_cpu_now() - c0;
    }
    double mean = 0;
    for (size_t i = 0; i < np; i++) mean += ao[i];
    mean /= (double)np;
    /* the bare loop: one device and scene, one thread */
    RTCDevice dev = rtcNewDevice("threads=1");
    RTCScene scene = rtcNewScene(dev);
    rtcSetSceneFlags(scene, RTC_SCENE_FLAG_ROBUST);
    RTCGeometry geom = rtcNewGeometry(dev, RTC_GEOMETRY_TYPE_TRIANGLE);
    float *vb = rtcSetNewGeometryBuffer(geom, RTC_BUFFER_TYPE_VERTEX, 0, RTC_FORMAT_FLOAT3, 3 * sizeof(float), np);
    memcpy(vb, strata_geo_P(tri), np * 3 * sizeof(float));
    unsigned *ib = rtcSetNewGeometryBuffer(geom, RTC_BUFFER_TYPE_INDEX, 0, RTC_FORMAT_UINT3, 3 * sizeof(unsigned), tri->nfaces);
    memcpy(ib, strata_geo_corners(tri), tri->nfaces * 3 * sizeof(unsigned));
    rtcCommitGeometry(geom);
    rtcAttachGeometry(scene, geom);
    rtcReleaseGeometry(geom);
    rtcCommitScene(scene);
    const float *P = strata_geo_P(tri), *N = strata_geo_find(tri, STRATA_POINT, "N")->data->data;
    uint64_t stream = strata_rng_stream("ambient_occlusion");
    size_t open = 0;
    double w0 = bench_wall_now(), c0 = bench_cpu_now();
    for (size_t p = 0; p < np; p++) {
        const float *n = N + 3 * p, *x = P + 3 * p;
        float len = sqrtf(n[0] * n[0] + n[1] * n[1] + n[2] * n[2]);
        if (!(len > 0)) continue;
        float nn[3] = {n[0] / len, n[1] / len, n[2] / len}, t[3], b[3];
        basis(nn, t, b);
        for (int r = 0; r < rays; r++) {
            strata_rng_out u = strata_philox(0, stream, (uint64_t)p * (uint64_t)rays + (uint64_t)r);
            float u1 = (float)(u.v[0] >> 8) * (1.0f / 16777216.0f), u2 = (float)(u.v[1] >> 8) * (1.0f / 16777216.0f);
            float rad = sqrtf(u1), phi = 6.28318530717958647692f * u2;
            float dx = rad * cosf(phi), dy = rad * sinf(phi), dz = sqrtf(fmaxf(0.0f, 1.0f - u1));
            struct RTCIntersectContext ic;
            rtcInitIntersectContext(&ic);
            struct RTCRay ray;
            ray.org_x = x[0] + 0.01f * nn[0]; ray.org_y = x[1] + 0.01f * nn[1]; ray.org_z = x[2] + 0.01f * nn[2];
            ray.dir_x = dx * t[0] + dy * b[0] + dz * nn[0];
            ray.dir_y = dx * t[1] + dy * b[1] + dz * nn[1];
            ray.dir_z = dx * t[2] + dy * b[2] + dz * nn[2];
            ray.tnear = 0; ray.tfar = 10.0f; ray.time = 0; ray.mask = 0xffffffffu; ray.id = 0; ray.flags = 0;
            rtcOccluded1(scene, &ic, &ray);
            open += ray.tfar >= 0;
        }
    }
    double bare_wall = bench_wall_now() - w0, bare_cpu = bench_cpu_now() - c0;
    double nr = (double)np * rays;
    printf("{\"bench\": \"ao\", \"mesh\": \"%s\", \"points\": %zu, \"triangles\": %zu, \"rays_per_point\": %d, \"mean_ao\": %.4f}\n",
           path, np, tri->nfaces, rays, mean);
    for (int th = 1; th <= 2; th++)
        printf("{\"method\": \"strata_ambient_occlusion\", \"threads\": %d, \"wall_s\": %.4f, \"cpu_s\": %.4f, \"rays_per_s\": %.0f}\n",
               th, strata_wall[th - 1], strata_cpu[th - 1], nr / strata_wall[th - 1]);
    printf("{\"method\": \"bare_embree_loop\", \"threads\": 1, \"wall_s\": %.4f, \"cpu_s\": %.4f, \"rays_per_s\": %.0f, \"bare_mean_ao\": %.4f}\n",
           bare_wall, bare_cpu, nr / bare_wall, (double)open / nr);
    printf("{\"ratio_strata_over_bare_1_thread\": %.3f}\n", bare_wall / strata_wall[0]);
    rtcReleaseScene(scene);
    rtcReleaseDevice(dev);
    free(ao);
    strata_geo_release(tri);
    strata_geo_release(m);
    strata_context_release(ctx);
    return 0;
}
