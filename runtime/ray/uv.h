/*
 * UVs for the game mesh (report chapter 5): per source projection, seam- and
 * boundary-aware smoothing on the dense mesh, transfer to a reduced mesh,
 * and the quality numbers (stretch, flips).
 *
 * Conventions: "uv" is a vertex (corner) attribute, float x2, v up (the glTF
 * writer stores 1 - v). A seam is a point whose corners carry different uv:
 * between two sources, and where a closed profile's u wraps. UV units are
 * metres times the source's scale, so a texture tiles at the same density on
 * every source. Each projected source leaves a detail float
 * "uv_source:<name>": its u period in uv units (a closed swept shell's
 * circumference) or 0; smoothing, transfer and quality read the names back
 * to know the sources.
 */
#ifndef STRATA_RAY_UV_H
#define STRATA_RAY_UV_H

#include "core/core.h"
#include "geo/geo.h"

#ifdef __cplusplus
extern "C" {
#endif

typedef enum strata_uv_mode {
    STRATA_UV_TOP = 0,    /* (x, -z) of the closest point on the source, times scale */
    STRATA_UV_SHELL = 1,  /* the source's "uv" at the closest point, u in metres across the
                             profile (sweeps store 0..1), v along the path, times scale */
    STRATA_UV_SOURCE = 2  /* the source's "uv" at the closest point, as it is */
} strata_uv_mode;

#define STRATA_UV_MAX_SOURCES 32

typedef struct strata_uv_source {
    const char *name;                 /* its faces: "group:<name>" == 1 (keep_sourced makes them) */
    const strata_geo *const *meshes;  /* the source surfaces */
    size_t nmeshes;
    strata_uv_mode mode;
    float scale;                      /* uv units per metre (top and shell) */
} strata_uv_source;

typedef struct strata_uv_report {
    size_t faces[STRATA_UV_MAX_SOURCES]; /* faces projected per source */
    size_t unassigned;                   /* faces in no source's group: top projection of their own points */
    size_t wrapped;                      /* faces whose corners were unwrapped across a u period */
    size_t seam_points;                  /* points whose corners carry more than one uv */
} strata_uv_report;

/* Vertex "uv" for every face of mesh from the source that owns it. With one
 * source and no "group:<name>" attribute every face is that source's. */
strata_status strata_project_uvs(strata_context *ctx, const strata_geo *mesh, const strata_uv_source *sources,
                                 size_t nsources, strata_geo **out, strata_uv_report *report);

/* Smooths vertex "uv" over the mesh: `iterations` Jacobi steps moving each
 * free point towards the mean-value-weighted (Floater 2003, from the 3D
 * angles and lengths) average of its neighbours' uv, by `strength` (0..1).
 * Points on a seam (corners with different uv), on an open edge, or between
 * faces of different sources stay where they are, so seams stay split and
 * charts keep their outline. Deterministic for any thread count. */
strata_status strata_smooth_uvs(strata_context *ctx, const strata_geo *mesh, int iterations, float strength,
                                strata_geo **out);

typedef struct strata_uv_relax_report {
    size_t charts;       /* connected charts solved */
    int iterations;      /* conjugate gradient steps taken */
    double residual;     /* relative residual at the end */
} strata_uv_relax_report;

/* Least-squares conformal relaxation per chart (Levy et al. 2002): each
 * source's connected charts become as angle-keeping as the surface allows,
 * with two vertices per chart pinned where they were (so scale, place and
 * winding stay) and seams kept split. Conjugate gradients from the current
 * uv, at most max_iterations, until the residual falls by tolerance.
 * Triangle meshes only. Deterministic for any thread count. */
strata_status strata_relax_uvs(strata_context *ctx, const strata_geo *mesh, int max_iterations, double tolerance,
                               strata_geo **out, strata_uv_relax_report *report);

typedef struct strata_uv_transfer_report {
    size_t faces, far_points;           /* far: corners farther than 1 m from the dense faces they read */
    double max_distance;                /* metres from a lo point to the hi faces it took uv from */
} strata_uv_transfer_report;

/* The report's double projection: each corner of lo takes its uv from hi's
 * faces of the same source (hi's "uv_source:*" detail attributes name them;
 * without any, all of hi is one source): from the dense triangle nearest to a
 * point just inside the corner's face, so a face reads the side of a seam
 * (or a shell's wrap) it lies on, evaluated at the corner (a dense vertex's
 * own uv when the corner is one). */
strata_status strata_transfer_uvs(strata_context *ctx, const strata_geo *lo, const strata_geo *hi, strata_geo **out,
                                  strata_uv_transfer_report *report);

typedef struct strata_uv_quality {
    size_t faces;
    double stretch_median, stretch_p95, stretch_max; /* sigma_max / sigma_min of the uv -> surface map */
    size_t flipped;      /* uv triangles wound against their source's majority, or of zero uv area */
} strata_uv_quality;

/* Stretch and flips of vertex "uv" over the faces of group "group:<name>"
 * (name NULL: every face). Faces of zero area are skipped; faces of zero uv area
 * count as flipped and have no stretch. */
strata_status strata_uv_quality_of(strata_context *ctx, const strata_geo *mesh, const char *name,
                                   strata_uv_quality *q, int32_t *flipped_faces);
/* flipped_faces (NULL, or one per face): set to 1 on the faces counted as flipped. */

#ifdef __cplusplus
}
#endif
#endif
