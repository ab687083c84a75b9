/*
 * Hausdorff distance between two meshes, measured on sample points (in the
 * manner of Metro, Cignoni, Rocchini and Scopigno, "Metro: Measuring Error on
 * Simplified Surfaces", Computer Graphics Forum 17(2), 1998): every point a
 * face uses, plus area-weighted points drawn on the triangles, each measured
 * to the closest point of the other mesh with Embree (runtime/ray/scene.h).
 * Used to judge a reduction (runtime/geo/reduce.h) against its input.
 *
 * The result is a lower bound of the true Hausdorff distance that tightens
 * with the number of samples; with the points alone it already catches a
 * point that moved off the other surface, the samples catch faces that
 * bridge over or cut into it.
 *
 * Deterministic: the samples depend only on the mesh (Philox keyed by a fixed
 * seed and the sample's index), the distances are minima (independent of
 * Embree's BVH), and sums are reduced in a fixed chunk order, so the report is
 * the same bit for bit for any thread count.
 */
#ifndef STRATA_RAY_HAUSDORFF_H
#define STRATA_RAY_HAUSDORFF_H

#include "core/core.h"
#include "geo/geo.h"

#ifdef __cplusplus
extern "C" {
#endif

typedef struct strata_hausdorff_report {
    double a_to_b;        /* metres: the largest distance from a sample of a to the surface of b */
    double b_to_a;        /* metres: the largest distance from a sample of b to the surface of a */
    double hausdorff;     /* max(a_to_b, b_to_a) */
    double mean_a_to_b;   /* metres: the mean over a's samples (points and surface samples alike) */
    double mean_b_to_a;
    size_t samples_used;  /* sample points measured, both directions together */
} strata_hausdorff_report;

/* Measures a against b and b against a. Each mesh is sampled at every point
 * its faces use plus `samples` points on its triangles, spread by area
 * (systematic sampling: triangle t gets its share of `samples` to within one;
 * 0: the points only). Polygons are triangulated. Refuses geometry that is not
 * a mesh with faces, non-finite points, and work over the context's memory
 * cap (with the estimate); polls for a stop. */
strata_status strata_mesh_hausdorff(strata_context *ctx, const strata_geo *a, const strata_geo *b, size_t samples,
                                    strata_hausdorff_report *out);

#ifdef __cplusplus
}
#endif
#endif
