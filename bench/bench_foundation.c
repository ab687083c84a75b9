/* Foundation benchmark: the three heavy stages every level goes through,
 * on a fixed scene built here (no files, no randomness):
 *   mesh_to_volume  closed terrain solid -> narrow-band level set (OpenVDB)
 *   volume_to_mesh  level set -> triangle mesh
 *   csg             smooth subtract (r = 1 m) of a 6 m x 8 m tunnel (a box
 *                   through the whole terrain along X) from that level set;
 *                   voxels/s counts the result's active voxels
 *   glb_write       that mesh -> .glb
 *   obj_write       that mesh -> .obj (text: float formatting dominates)
 *   glb_read        the .glb back into a mesh
 *   preview         a 1280 x 720 preview of the mesh (Embree)
 * Each stage runs REPEATS times; the median is reported as one JSON object:
 *   bench_foundation [--threads N] [--voxel V] [--dir DIR]
 * The scene: a 200 m x 200 m sinusoidal height field, 140 x 140 cells,
 * extruded 20 m below its lowest point into a closed solid (79,520 triangles).
 * Scratch files go to DIR (default: the current folder) and are removed. */
#include "bridge/vdb.h"
#include "geo/geo.h"
#include "io/io.h"
#include "bench_util.h"
#include "ray/ray.h"
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/stat.h>
#include <unistd.h>

#define REPEATS 3
#define CELLS 140
#define SIZE_M 200.0
#define DEPTH_M 20.0

static const double PI = 3.14159265358979323846;

static double height_m(double x, double z) {
    return 3.0 * sin(2 * PI * x / 50.0) * cos(2 * PI * z / 70.0) + 1.5 * sin(2 * PI * (x + z) / 23.0);
}

/* A grid displaced by height_m, extruded by the runtime's own extrude (so the
 * bench measures the same solids recipes make). */
static strata_geo *terrain_solid(strata_context *ctx) {
    strata_grid_opts go = {{(float)SIZE_M, (float)SIZE_M}, {CELLS, CELLS}, {0, 0, 0}};
    strata_geo *grid = NULL, *solid = NULL;
    if (strata_grid(ctx, &go, &grid) != STRATA_OK) return NULL;
    float *P = strata_geo_P_write(grid);
    for (size_t i = 0; i < grid->npoints; i++) P[3 * i + 1] = (float)height_m(P[3 * i], P[3 * i + 2]);
    strata_extrude_opts eo = {(float)DEPTH_M, 0};
    strata_status s = strata_extrude(ctx, grid, &eo, &solid);
    strata_geo_release(grid);
    if (s != STRATA_OK) { fprintf(stderr, "bench: %s\n", strata_last_error(ctx)); return NULL; }
    return solid;
}


/* The tunnel: an axis-aligned box as 6 outward quads (closed). */
static strata_geo *box_mesh(strata_context *ctx, const double lo[3], const double hi[3]) {
    strata_geo *g = strata_geo_new(STRATA_MESH, 8);
    if (!g) return NULL;
    float *P = strata_geo_P_write(g);
    for (int i = 0; i < 8; i++) {
        P[3 * i] = (float)((i & 1) ? hi[0] : lo[0]);
        P[3 * i + 1] = (float)((i & 2) ? hi[1] : lo[1]);
        P[3 * i + 2] = (float)((i & 4) ? hi[2] : lo[2]);
    }
    static const uint32_t quads[6][4] = {{0, 2, 3, 1}, {4, 5, 7, 6}, {0, 1, 5, 4},
                                         {2, 6, 7, 3}, {0, 4, 6, 2}, {1, 3, 7, 5}};
    uint32_t fs[7];
    for (int f = 0; f <= 6; f++) fs[f] = (uint32_t)(4 * f);
    if (strata_geo_set_faces(ctx, g, 6, fs, &quads[0][0], 24) != STRATA_OK) { strata_geo_release(g); return NULL; }
    return g;
}

static int fail(strata_context *ctx, const char *stage) {
    fprintf(stderr, "bench_foundation: %s: %s\n", stage, strata_last_error(ctx));
    return 1;
}

static long long file_size(const char *path) {
    struct stat st;
    return stat(path, &st) == 0 ? (long long)st.st_size : 0;
}

/* One stage's timings and the amount it processed, for the JSON line. */
typedef struct stage {
    const char *name, *unit;
    double seconds[REPEATS];
    double amount;
    int mb; /* amount is bytes: report MB/s */
} stage;

int main(int argc, char **argv) {
    int threads = 0;
    double voxel = 0.5;
    const char *dir = ".";
    for (int i = 1; i < argc; i++) {
        if (!strcmp(argv[i], "--threads") && i + 1 < argc) threads = atoi(argv[++i]);
        else if (!strcmp(argv[i], "--voxel") && i + 1 < argc) voxel = atof(argv[++i]);
        else if (!strcmp(argv[i], "--dir") && i + 1 < argc) dir = argv[++i];
        else {
            fprintf(stderr, "usage: %s [--threads N] [--voxel metres] [--dir DIR]\n", argv[0]);
            return 2;
        }
    }
    strata_context *ctx = strata_context_new();
    if (!ctx) return 1;
    strata_context_set_threads(ctx, threads);
    threads = strata_context_threads(ctx);

    strata_geo *solid = terrain_solid(ctx);
    if (!solid) return 1;
    strata_edge_report er;
    if (strata_geo_edge_report(ctx, solid, &er) != STRATA_OK) return fail(ctx, "scene");
    if (er.open_edges || er.misoriented_edges || strata_geo_signed_volume(solid) <= 0) {
        fprintf(stderr, "bench_foundation: scene is not a closed, outward solid (%zu open, %zu misoriented)\n",
                er.open_edges, er.misoriented_edges);
        return 1;
    }

    /* the tunnel volume, built once at the bench's voxel size */
    const double tlo[3] = {-SIZE_M / 2 - 10, -14, -4}, thi[3] = {SIZE_M / 2 + 10, -8, 4};
    strata_geo *tunnel_mesh = box_mesh(ctx, tlo, thi);
    if (!tunnel_mesh) return fail(ctx, "tunnel");
    strata_volume *tunnel = NULL;
    strata_volume_opts tvo = {voxel, 0, 0, STRATA_FILL_CLOSED, 0};
    if (strata_volume_from_mesh(ctx, tunnel_mesh, &tvo, &tunnel) != STRATA_OK) return fail(ctx, "tunnel");
    strata_geo_release(tunnel_mesh);

    enum { VOL, MESH, CSG, GLB, OBJ, GLBREAD, PREVIEW, NSTAGES };
    stage st[NSTAGES] = {{.name = "mesh_to_volume", .unit = "voxels"}, {.name = "volume_to_mesh", .unit = "triangles"},
                         {.name = "csg", .unit = "voxels"},
                         {.name = "glb_write", .unit = "bytes", .mb = 1}, {.name = "obj_write", .unit = "bytes", .mb = 1},
                         {.name = "glb_read", .unit = "bytes", .mb = 1}, {.name = "preview", .unit = "pixels"}};
    char glb_path[1024], obj_path[1024], png_path[1024];
    snprintf(glb_path, sizeof glb_path, "%s/.bench_foundation.%ld.glb", dir, (long)getpid());
    snprintf(obj_path, sizeof obj_path, "%s/.bench_foundation.%ld.obj", dir, (long)getpid());
    snprintf(png_path, sizeof png_path, "%s/.bench_foundation.%ld.png", dir, (long)getpid());

    for (int r = 0; r < REPEATS; r++) {
        strata_volume_opts vo = {voxel, 0, 0, STRATA_FILL_CLOSED, 0};
        strata_volume *v = NULL;
        double t0 = strata_now();
        if (strata_volume_from_mesh(ctx, solid, &vo, &v) != STRATA_OK) return fail(ctx, "mesh_to_volume");
        st[VOL].seconds[r] = strata_now() - t0;
        st[VOL].amount = (double)strata_volume_voxel_count(v);

        strata_geo *m = NULL, *back = NULL;
        strata_to_mesh_opts mo = {0, 0, 1, NULL, 0, 0};
        t0 = strata_now();
        if (strata_volume_to_mesh(ctx, v, &mo, &m) != STRATA_OK) return fail(ctx, "volume_to_mesh");
        st[MESH].seconds[r] = strata_now() - t0;
        st[MESH].amount = (double)m->nfaces;

        strata_volume *carved = NULL;
        t0 = strata_now();
        if (strata_volume_csg(ctx, v, tunnel, STRATA_CSG_SUBTRACT, 1.0, &carved) != STRATA_OK) return fail(ctx, "csg");
        st[CSG].seconds[r] = strata_now() - t0;
        st[CSG].amount = (double)strata_volume_voxel_count(carved);
        strata_volume_release(carved);
        strata_volume_release(v);

        t0 = strata_now();
        if (strata_glb_write(ctx, m, glb_path) != STRATA_OK) return fail(ctx, "glb_write");
        st[GLB].seconds[r] = strata_now() - t0;
        st[GLB].amount = st[GLBREAD].amount = (double)file_size(glb_path);

        t0 = strata_now();
        if (strata_obj_write(ctx, m, obj_path) != STRATA_OK) return fail(ctx, "obj_write");
        st[OBJ].seconds[r] = strata_now() - t0;
        st[OBJ].amount = (double)file_size(obj_path);

        t0 = strata_now();
        if (strata_glb_read(ctx, glb_path, &back) != STRATA_OK) return fail(ctx, "glb_read");
        st[GLBREAD].seconds[r] = strata_now() - t0;

        strata_preview_opts po = {.width = 1280, .height = 720, .azimuth_deg = 35, .elevation_deg = 35, .use_colour = 1, .angles_given = 1};
        const strata_geo *list[1] = {m};
        t0 = strata_now();
        if (strata_preview_png(ctx, list, 1, &po, png_path) != STRATA_OK) return fail(ctx, "preview");
        st[PREVIEW].seconds[r] = strata_now() - t0;
        st[PREVIEW].amount = 1280.0 * 720.0;

        remove(glb_path);
        remove(obj_path);
        remove(png_path);
        strata_geo_release(back);
        strata_geo_release(m);
    }
    printf("{\"bench\":\"foundation\",\"threads\":%d,\"voxel\":%g,\"input_triangles\":%zu,\"repeats\":%d,\"stages\":[",
           threads, voxel, solid->nfaces, REPEATS);
    for (int k = 0; k < NSTAGES; k++) {
        double sec = bench_median(st[k].seconds, REPEATS), rate = sec > 0 ? st[k].amount / sec : 0;
        printf("%s{\"stage\":\"%s\",\"seconds\":%.4f,\"%s\":%.0f,", k ? "," : "", st[k].name, sec, st[k].unit, st[k].amount);
        if (st[k].mb) printf("\"mb_per_s\":%.1f}", rate / 1e6);
        else printf("\"%s_per_s\":%.0f}", st[k].unit, rate);
    }
    printf("]}\n");
    strata_volume_release(tunnel);
    strata_geo_release(solid);
    strata_context_release(ctx);
    return 0;
}
