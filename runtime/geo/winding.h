/*
 * Generalised winding numbers of triangle meshes (Jacobson, Kavan and
 * Sorkine-Hornung, "Robust Inside-Outside Segmentation using Generalized
 * Winding Numbers", SIGGRAPH 2013), evaluated fast with a bounding hierarchy
 * whose far clusters are replaced by their dipole term (Barill, Dickson,
 * Schmidt, Levin and Jacobson, "Fast Winding Numbers for Soups and Clouds",
 * SIGGRAPH 2018, order-1 expansion).
 *
 * w(q) is 1 inside a closed, outward-oriented mesh and 0 outside; across a
 * hole or a crack it changes smoothly, so thresholding at 1/2 closes gaps with a
 * "virtual membrane". Used by volume.from_mesh{fill = "winding"} to sign the
 * distance field of meshes that are not closed.
 */
#ifndef STRATA_WINDING_H
#define STRATA_WINDING_H

#include "core/core.h"

#ifdef __cplusplus
extern "C" {
#endif

typedef struct strata_winding strata_winding;

/* Builds the hierarchy over ntris triangles (tris: 3 point indices each,
 * all < npoints). Deterministic; allocates about 100 bytes per triangle. */
strata_status strata_winding_build(strata_context *ctx, const float *P, size_t npoints, const uint32_t *tris,
                                   size_t ntris, strata_winding **out);
void strata_winding_free(strata_winding *w);

/* Winding number at q. The far-field approximation is used for clusters
 * farther than beta times their radius (beta = 2: error well under 1e-2 of
 * the exact value away from the surface, exact terms within a cluster's
 * reach). Pure and thread-safe. */
double strata_winding_at(const strata_winding *w, const double q[3]);
/* The exact value (sum of every triangle's solid angle): for tests. */
double strata_winding_exact(const strata_winding *w, const double q[3]);

#ifdef __cplusplus
}
#endif
#endif
