/*
 * Keeping the faces that came from a source surface (report 3.4: "colour is
 * transferred from the Input Mesh and the input subtraction and adding inputs
 * and all sections with no colour are deleted"). After the volume round trip
 * the mesh also has the extrusion's walls and bottom; they lie far from every
 * source surface, while tunnel ceilings and overhangs lie on their tunnel or
 * arch source. So the test is distance only, never the face normal (the
 * report: "one cannot simply remove all down facing polygons").
 */
#ifndef STRATA_RAY_KEEP_SOURCED_H
#define STRATA_RAY_KEEP_SOURCED_H

#include "core/core.h"
#include "geo/geo.h"

#ifdef __cplusplus
extern "C" {
#endif

typedef struct strata_source {
    const char *name;                 /* face group "group:<name>"; unique, 1..57 characters */
    const strata_geo *const *meshes;  /* the source's surfaces (meshes; others are ignored) */
    size_t nmeshes;
} strata_source;

typedef struct strata_keep_sourced_report {
    size_t kept_faces, deleted_faces;
    size_t removed_points;  /* points no kept face uses */
    float tolerance_m;      /* the tolerance used (the default when 0 was asked for) */
} strata_keep_sourced_report;

/* For each face of mesh: the distance from its centroid (mean of its corners)
 * to the nearest triangle of each source (Embree closest-point queries, one
 * scene per source). The face's source is the nearest one within
 * tolerance_m; an exact tie goes to the lower source index. Faces without a
 * source are deleted, then unused points (attributes of the rest kept and
 * re-indexed). The output has int face attributes "source" (1-based index
 * into sources) and "group:<name>" (1 on that source's faces, 0 elsewhere),
 * replacing earlier ones of those names.
 * tolerance_m == 0 means the default: twice the mean edge length of mesh.
 * per_source, when not NULL, receives nsources face counts.
 * Deterministic for any thread count: only distances decide, never which
 * triangle Embree reports. */
strata_status strata_keep_sourced(strata_context *ctx, const strata_geo *mesh, const strata_source *sources,
                                  size_t nsources, float tolerance_m, strata_geo **out, size_t *per_source,
                                  strata_keep_sourced_report *report);

#ifdef __cplusplus
}
#endif
#endif
