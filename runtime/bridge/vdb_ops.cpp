/*
 * strata volumes, part 2: operations on level sets (runtime/bridge/vdb.h).
 *
 *  - CSG: exact booleans with openvdb::tools::csg{Union,Difference,
 *    Intersection}Copy (Composite.h; inputs are not touched); smooth booleans
 *    with the polynomial smooth minimum of I. Quilez ("smooth minimum",
 *    https://iquilezles.org/articles/smin/) evaluated on the signed distances,
 *    then re-normalised in place by fast sweeping (tools::sdfToSdf,
 *    FastSweeping.h; Zhao, "A fast sweeping method for Eikonal equations",
 *    Math. Comp. 74, 2005) and trimmed to the output band. Inputs whose band
 *    is too narrow are widened by tools::dilateSdf (same header). Both replace
 *    the levelSetRebuild (mesh + re-voxelise) round trips this used to make, which
 *    were about 4x slower (bench_foundation "csg", 2 threads:
 *    88k -> 399k result voxels/s). Where the blend acts on a small part of
 *    the volume (a tunnel's mouths), only that part is widened, blended and
 *    re-normalised (blend_mask, sparse_smooth_csg; bench/bench_csg.c: 7.8x
 *    less wall time for a 500 m tunnel through a 6 M voxel terrain).
 *  - filters: tools::LevelSetFilter (offset, mean curvature, Gaussian; each
 *    step re-normalised by its LevelSetTracker, LevelSetFilter.h).
 *  - rebuild_level_set: the shared "same surface at another voxel size"
 *    used by to_mesh{resolution = k} (vdb.cpp).
 *
 * In a translation unit of its own so it compiles in parallel with vdb.cpp.
 * Same rules as vdb.cpp: every entry point runs inside guarded() (no
 * exception crosses the C ABI) and every TBB call inside in_arena() (the
 * context's thread count).
 */
#include "bridge/vdb_internal.hpp"
#include "geo/noise.h"

#include <openvdb/tools/ChangeBackground.h>
#include <openvdb/tools/Clip.h>
#include <openvdb/tools/Composite.h>
#include <openvdb/tools/FastSweeping.h>
#include <openvdb/tools/LevelSetFilter.h>
#include <openvdb/tools/LevelSetRebuild.h>
#include <openvdb/tools/Morphology.h>
#include <openvdb/tools/Prune.h>
#include <openvdb/tree/LeafManager.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <optional>
#include <string>

using namespace strata_vdb;

FloatGrid::Ptr strata_vdb::rebuild_level_set(const FloatGrid &grid, double voxel, double band,
                                             ProgressInterrupter *interrupter) {
    /* from_mesh makes its transforms the same way, so a rebuild at the
     * volume's own voxel size keeps the index space (and CSG partners match). */
    auto xf = openvdb::math::Transform::createLinearTransform(voxel);
    FloatGrid::Ptr g = openvdb::tools::levelSetRebuild(grid, 0.0f, (float)band, (float)band, xf.get(), interrupter);
    if (g) {
        g->setGridClass(openvdb::GRID_LEVEL_SET);
        g->setName("surface");
    }
    return g;
}

namespace {

const char *csg_name(strata_csg_op op) {
    switch (op) {
    case STRATA_CSG_UNION: return "volume.union";
    case STRATA_CSG_SUBTRACT: return "volume.subtract";
    case STRATA_CSG_INTERSECT: return "volume.intersect";
    }
    return "volume.csg";
}

/* Quilez's polynomial smooth minimum with k = the blend radius:
 *   h = clamp(0.5 + 0.5 (b - a) / k, 0, 1),  smin = mix(b, a, h) - k h (1 - h).
 * It equals min(a, b) when |a - b| >= k and lies in [min - k/4, min]
 * otherwise. smax(a, b) = -smin(-a, -b). Double precision, and the build's
 * -ffp-contract=off, keep it bit-identical however the voxels are split
 * between threads. */
inline double smin(double a, double b, double k) {
    double h = std::min(1.0, std::max(0.0, 0.5 + 0.5 * (b - a) / k));
    return b * (1 - h) + a * h - k * h * (1 - h);
}

inline float smooth_op(strata_csg_op op, float a, float b, double k) {
    switch (op) {
    case STRATA_CSG_UNION: return (float)smin(a, b, k);
    case STRATA_CSG_SUBTRACT: return (float)-smin(-(double)a, b, k);             /* smax(a, -b) */
    case STRATA_CSG_INTERSECT: return (float)-smin(-(double)a, -(double)b, k);  /* smax(a, b) */
    }
    return a;
}

strata_status check_volume(strata_context *ctx, const char *what, const strata_volume *v, const char *name) {
    if (!v || !v->grid) return strata_fail(ctx, STRATA_ERR_INVALID, "%s: %s is NULL", what, name);
    return STRATA_OK;
}

/* Refuses, with the estimate, an operation whose peak would pass the cap. */
strata_status check_cap(strata_context *ctx, const char *what, double voxels, double bytes, const char *hint) {
    if (strata_memory_fits(ctx, bytes)) return STRATA_OK;
    char who[128];
    snprintf(who, sizeof who, "%s: an estimated %.3g voxels", what, voxels);
    return strata_check_memory(ctx, who, bytes, hint);
}

/* Smallest world extent of a volume's active voxels (m), for growth estimates. */
double min_extent(const strata_volume *v) {
    if (v->voxels == 0 || v->bbox.empty()) return 0;
    openvdb::Coord d = v->bbox.dim();
    return std::max(1, std::min(d.x(), std::min(d.y(), d.z()))) * v->voxel_size;
}

/* Narrow band of `grid` widened to at least `band` voxels (half-width).
 * tools::dilateSdf adds layers with the 26-neighbour stencil (a cube, so
 * every voxel within the Euclidean distance band * h of the surface is
 * covered; face neighbours alone grow a diamond and miss the diagonals) and
 * computes their distances by fast sweeping from the existing band, whose
 * values are kept. The background is then set to band * h: smooth_csg reads
 * it wherever the widened grid has no voxel, and the band rule relies on
 * that value being at least the band. Each sweep processes the planes
 * i +- j +- k = const in order and the voxels of one plane in parallel; a
 * voxel reads only face neighbours, which lie in other planes, so the result
 * does not depend on the thread count. */
/* dilateSdf takes no interrupter and cannot be cancelled from outside (a
 * cancelled TBB context leaves FastSweeping's mask tree broken): the callers
 * poll right before and after it. Returns nullptr when a stop was requested
 * before it started. */
FloatGrid::Ptr widen_band(const FloatGrid &grid, double have, double band) {
    namespace vt = openvdb::tools;
    if (strata_stop_requested()) return nullptr;
    int layers = (int)std::ceil(band - have - 1e-9);
    FloatGrid::Ptr g = layers > 0 ? vt::dilateSdf(grid, layers, vt::NN_FACE_EDGE_VERTEX, 1) : grid.deepCopy();
    if (!g) return nullptr;
    vt::changeLevelSetBackground(g->tree(), (float)(band * grid.voxelSize()[0]));
    g->setGridClass(openvdb::GRID_LEVEL_SET);
    return g;
}

/* Makes `g` a level set of half-width `band` voxels: every voxel with
 * |value| >= band * h becomes inactive with value +-band * h (its sign
 * kept), the background is changed to match, and nodes left with no active
 * voxel are pruned to inside/outside tiles (tools::pruneLevelSet). Per voxel,
 * so independent of the thread split. */
void trim_band(FloatGrid &g, double band) {
    using TreeT = FloatGrid::TreeType;
    using LeafT = TreeT::LeafNodeType;
    const float w = (float)(band * g.voxelSize()[0]);
    openvdb::tree::LeafManager<TreeT> leaves(g.tree());
    leaves.foreach([w](LeafT &leaf, size_t) {
        for (openvdb::Index i = 0; i < LeafT::SIZE; ++i) {
            float x = leaf.getValue(i);
            if (std::fabs(x) >= w) leaf.setValueOff(i, x < 0 ? -w : w);
        }
    });
    openvdb::tools::changeLevelSetBackground(g.tree(), w);
    openvdb::tools::pruneLevelSet(g.tree());
}

/* `g` (active voxels: an approximate signed distance, e.g. after a blend or
 * added noise) as a true signed distance level set of its zero crossing with
 * a half-width of `band` voxels. tools::sdfToSdf keeps the zero crossing
 * (voxels next to it get their distance from the linear crossing along each
 * axis) and recomputes every other active voxel by fast sweeping; trim_band
 * then cuts the band to `band`. sdfToSdf throws when there is no crossing or
 * nothing to sweep (an empty or all-band-surface result); `g` is then kept
 * as it is, only trimmed.
 *
 * lipschitz: the caller promises |grad g| <= 1, so |g| is at most the
 * distance to g's zero crossing and every voxel within band * h of it has
 * |g| < band * h. The band is then trimmed to band + 1 voxels before the
 * sweep, which only has to visit those (the smooth CSG's wide input band
 * would otherwise double its work). */
FloatGrid::Ptr renormalise(FloatGrid::Ptr g, double band, bool lipschitz, ProgressInterrupter *interrupter) {
    if (lipschitz) trim_band(*g, band + 1);
    /* sdfToSdf takes no interrupter: poll before it (and the caller after) */
    if (interrupter && interrupter->wasInterrupted()) return g;
    FloatGrid::Ptr r = g;
    if (g->activeVoxelCount() > 0 && !g->tree().hasActiveTiles()) {
        try {
            r = openvdb::tools::sdfToSdf(*g, 0.0f, 1);
        } catch (const openvdb::RuntimeError &) {
            r = g;
        }
        /* stopped while it ran: the caller's interrupter sees the request next */
        if (strata_stop_requested()) return g;
    }
    if (!r) r = g;
    trim_band(*r, band);
    r->setGridClass(openvdb::GRID_LEVEL_SET);
    return r;
}

} // namespace

FloatGrid::Ptr strata_vdb::renormalise_level_set(FloatGrid::Ptr g, double band, bool lipschitz,
                                                 ProgressInterrupter *interrupter) {
    return renormalise(g, band, lipschitz, interrupter);
}

void strata_vdb::trim_level_set(FloatGrid &g, double band) { trim_band(g, band); }

namespace {

/* OpenVDB's exact boolean of a and b (csg*Copy: the inputs are not touched):
 * what the smooth paths start from and keep wherever the blend does not act. */
FloatGrid::Ptr exact_csg(const FloatGrid &a, const FloatGrid &b, strata_csg_op op) {
    namespace vt = openvdb::tools;
    return op == STRATA_CSG_UNION      ? vt::csgUnionCopy(a, b)
           : op == STRATA_CSG_SUBTRACT ? vt::csgDifferenceCopy(a, b)
                                       : vt::csgIntersectionCopy(a, b);
}

/* The smooth CSG proper (inside the arena). A and B share one transform and
 * have a half-width of at least `band_in` voxels.
 *
 * 1. base = the exact boolean (csg*Copy): right everywhere, tiles included
 *    (deep inside b but far from a's band, say, is inside the union).
 * 2. Give base a leaf wherever A or B has one (topologyUnion): new leaves are
 *    filled with base's tile value, i.e. the exact boolean.
 * 3. Overwrite every voxel of every leaf with the smooth operator of A's and
 *    B's values there. Where an input is a tile its value is its
 *    background (+-band_in * h); the band_in >= band_out + 1.25 r/h rule
 *    (strata_volume_csg) makes this exact wherever the result is within its
 *    band: the smooth op differs from min/max only where |a - b| < r, and
 *    moves the value by at most r/4.
 * 4. The blend is not a distance (its gradient is < 1 in the fillet), so the
 *    result is re-normalised: tools::sdfToSdf keeps the zero crossing (the
 *    voxels next to it get their distance from the linear crossing along
 *    each axis) and recomputes every other active voxel by fast sweeping,
 *    then trim_band cuts the band back to band_out voxels. */
FloatGrid::Ptr smooth_csg(const FloatGrid &A, const FloatGrid &B, strata_csg_op op, double r, double band_out,
                          ProgressInterrupter *interrupter) {
    namespace vt = openvdb::tools;
    FloatGrid::Ptr base = exact_csg(A, B, op);
    base->tree().topologyUnion(A.tree());
    base->tree().topologyUnion(B.tree());
    if (interrupter->wasInterrupted()) return nullptr;

    using TreeT = FloatGrid::TreeType;
    using LeafT = TreeT::LeafNodeType;
    openvdb::tree::LeafManager<TreeT> leaves(base->tree());
    const TreeT &ta = A.tree(), &tb = B.tree();
    /* Unsafe (unregistered) accessors: the input trees are not modified
     * while this runs, and registering one accessor per leaf would serialise
     * on the tree's accessor registry. Each voxel's value depends only on
     * A and B at that voxel: the split between threads cannot change it. */
    leaves.foreach([&](LeafT &leaf, size_t) {
        if (strata_stop_requested()) return; /* 512 voxels a leaf: poll each */
        openvdb::tree::ValueAccessor<const TreeT, false> aa(ta), ab(tb);
        for (openvdb::Index i = 0; i < LeafT::SIZE; ++i) {
            openvdb::Coord c = leaf.offsetToGlobalCoord(i);
            leaf.setValueOnly(i, smooth_op(op, aa.getValue(c), ab.getValue(c), r));
        }
    });
    if (interrupter->wasInterrupted()) return nullptr;
    /* The smooth op's gradient is h grad a + (1 - h) grad b (the k term's
     * derivative cancels where 0 < h < 1), a convex combination of unit
     * vectors: 1-Lipschitz, as are min and max. */
    return renormalise(base, band_out, true, interrupter);
}


/* Where a smooth CSG can differ from the exact one. The smooth op changes a
 * value only where |a - b| < r, and the result matters only within its band,
 * so only where both true distances are under band_in * h: inside both
 * inputs' active bounds grown by band_in voxels (outside an input's band its
 * true distance is at least its band). `replace` grows that core by the
 * result's band and the fillet's reach (r / h), so every voxel whose distance
 * the re-normalised blend can change lies in it; `compute` grows `replace` by
 * band_in + 2 more voxels, so clipping the inputs there cannot disturb the
 * widening or the re-normalisation inside `replace` (each reads at most band_in
 * voxels away). None when the blend could reach most of both inputs anyway
 * (then the whole-grid path is as fast). */
struct BlendRegion {
    openvdb::CoordBBox core, replace, compute;
};

std::optional<BlendRegion> blend_region(const strata_volume &a, const strata_volume &b, double band_in,
                                        double band_out, double r_voxels) {
    if (a.bbox.empty() || b.bbox.empty()) return std::nullopt;
    BlendRegion reg;
    openvdb::CoordBBox ga = a.bbox, gb = b.bbox;
    ga.expand((int)band_in);
    gb.expand((int)band_in);
    reg.core = ga;
    reg.core.intersect(gb);
    reg.replace = reg.core;
    reg.replace.expand((int)std::ceil(band_out + r_voxels) + 2);
    reg.compute = reg.replace;
    reg.compute.expand((int)band_in + 2);
    /* worth it only when the blend is a small part of the larger input */
    const double vc = (double)reg.compute.volume(), va = (double)a.bbox.volume(), vb = (double)b.bbox.volume();
    if (reg.core.empty() || vc > 0.5 * std::max(va, vb)) return std::nullopt;
    return reg;
}

/* The smooth CSG restricted to a region (see blend_region): the exact
 * boolean everywhere, with the smooth result (smooth_csg of the inputs
 * clipped to reg.compute and widened there) copied over its active voxels in
 * reg.replace. The exact boolean's inactive values keep the inside/outside
 * sign outside the blend's band. The band guaranteed is the narrower input's
 * (as for the exact boolean). Deterministic: every step is per voxel or an
 * OpenVDB tool already used above. */
/* The smooth op on the two inputs cut down by `clip` (a copy of the part the
 * blend reads) and widened to band_in there: the local and sparse paths
 * differ only in how they cut. nullptr when stopped. */
template <class Clip>
FloatGrid::Ptr blend_clipped(const strata_volume &a, const strata_volume &b, strata_csg_op op, double r,
                             double band_in, double band_out, Clip &&clip, ProgressInterrupter *interrupter) {
    auto prepared = [&](const strata_volume &v) {
        FloatGrid::Ptr c = clip(v);
        return v.band < band_in ? widen_band(*c, v.band, band_in) : c;
    };
    FloatGrid::Ptr A = prepared(a);
    if (interrupter->wasInterrupted() || !A) return nullptr;
    FloatGrid::Ptr B = prepared(b);
    if (interrupter->wasInterrupted() || !B) return nullptr;
    FloatGrid::Ptr blend = smooth_csg(*A, *B, op, r, band_out, interrupter);
    if (interrupter->wasInterrupted()) return nullptr;
    return blend;
}

FloatGrid::Ptr local_smooth_csg(const strata_volume &a, const strata_volume &b, strata_csg_op op, double r,
                                double band_in, double band_out, const BlendRegion &reg,
                                ProgressInterrupter *interrupter) {
    namespace vt = openvdb::tools;
    FloatGrid::Ptr blend = blend_clipped(a, b, op, r, band_in, band_out, [&](const strata_volume &v) {
        FloatGrid::Ptr c = v.grid->deepCopy();
        c->clip(reg.compute);
        return c;
    }, interrupter);
    if (!blend) return nullptr;
    blend->clip(reg.replace);

    FloatGrid::Ptr base = exact_csg(*a.grid, *b.grid, op);
    if (interrupter->wasInterrupted()) return nullptr;
    using TreeT = FloatGrid::TreeType;
    using LeafT = TreeT::LeafNodeType;
    const float bg = base->background();
    openvdb::tree::LeafManager<TreeT> leaves(base->tree());
    /* the replaced voxels take the blend's sign, not the exact boolean's:
     * where the smooth op removes a thin sliver, the blend can be outside
     * and inactive where the exact result is inside, and keeping that sign
     * would leave a sign change with no active voxel (a phantom surface);
     * sparse_smooth_csg does the same through deactivate */
    leaves.foreach([&](LeafT &leaf, size_t) {
        if (strata_stop_requested() || !leaf.getNodeBoundingBox().hasOverlap(reg.replace)) return;
        openvdb::tree::ValueAccessor<const TreeT, false> sign_acc(blend->tree());
        for (auto it = leaf.beginValueOn(); it; ++it)
            if (reg.replace.isInside(it.getCoord())) {
                float x = sign_acc.getValue(it.getCoord());
                leaf.setValueOff(it.pos(), x < 0 ? -bg : bg);
            }
    });
    if (interrupter->wasInterrupted()) return nullptr;
    vt::compReplace(*base, *blend);
    vt::pruneLevelSet(base->tree());
    return base;
}

/* The sparse form of blend_region: the same core / replace / compute
 * reasoning, on voxel masks instead of boxes. A box around a long diagonal
 * tube covers most of a terrain it crosses, while the blend acts only where
 * both bands meet (the tunnel's mouths): the masks follow those places.
 *
 * core: the voxels where both true distances can be under band_in * h. An
 * input's active band holds (nearly: from_mesh can miss a few at creases,
 * which the extra step below covers) every voxel with |d| < band * h, so a voxel with
 * |d| < band_in * h lies within ceil(band_in - band) + 1 voxels (Chebyshev;
 * the extra voxel covers rounding to voxel centres) of an active one: each
 * input's topology dilated by that many 26-neighbour steps (a cube, so every
 * Euclidean neighbour is included). replace and compute grow the core as
 * blend_region grows its box. The larger input is first cut to the smaller
 * one's neighbourhood, so the dilations touch only voxels near both (a 9 M
 * voxel terrain is never dilated as a whole). Masks are topology only, so
 * they do not depend on the thread split. */
struct BlendMask {
    openvdb::MaskGrid::Ptr replace, compute;
    bool empty = true; /* no core: the smooth result is the exact one */
};

void dilate_mask(openvdb::MaskTree &m, int steps) {
    namespace vt = openvdb::tools;
    if (steps > 0) vt::dilateActiveValues(m, steps, vt::NN_FACE_EDGE_VERTEX, vt::EXPAND_TILES);
}

int reach_steps(double band, double band_in) {
    return band >= band_in ? 0 : (int)std::ceil(band_in - band - 1e-9) + 1;
}

/* None when the compute mask would hold more than max_voxels (the blend then
 * reaches most of the inputs and the box or whole-grid path does as well). */
std::optional<BlendMask> blend_mask(const strata_volume &a, const strata_volume &b, double band_in,
                                    double band_out, double r_voxels, double max_voxels) {
    using openvdb::MaskTree;
    const bool a_small = a.voxels <= b.voxels;
    const strata_volume &small = a_small ? a : b, &large = a_small ? b : a;
    const int ns = reach_steps(small.band, band_in), nl = reach_steps(large.band, band_in);
    MaskTree near_small(false);
    near_small.topologyUnion(small.grid->tree());
    dilate_mask(near_small, ns);
    /* the larger input's voxels that can be within nl steps of near_small */
    MaskTree large_cut(near_small);
    dilate_mask(large_cut, nl);
    large_cut.topologyIntersection(large.grid->tree());
    dilate_mask(large_cut, nl);
    auto core = std::make_shared<MaskTree>(near_small);
    core->topologyIntersection(large_cut);
    openvdb::tools::pruneInactive(*core);
    BlendMask m;
    auto grid_of = [&](MaskTree::Ptr t) {
        openvdb::MaskGrid::Ptr g = openvdb::MaskGrid::create(t);
        g->setTransform(a.grid->transform().copy());
        return g;
    };
    m.empty = core->empty();
    if (m.empty) return m;
    dilate_mask(*core, (int)std::ceil(band_out + r_voxels) + 2);
    auto compute = std::make_shared<MaskTree>(*core);
    dilate_mask(*compute, (int)band_in + 2);
    if ((double)compute->activeVoxelCount() > max_voxels) return std::nullopt;
    m.replace = grid_of(core);
    m.compute = grid_of(compute);
    return m;
}

/* Deactivates the active voxels of `g` inside `mask` (inside = true) or
 * outside it (inside = false), as +-background with the sign of `sign_of`
 * there (default: g itself). Per voxel. */
void deactivate(FloatGrid &g, const openvdb::MaskTree &mask, bool inside, const FloatGrid *sign_of = nullptr) {
    using TreeT = FloatGrid::TreeType;
    using LeafT = TreeT::LeafNodeType;
    const float bg = g.background();
    openvdb::tree::LeafManager<TreeT> leaves(g.tree());
    leaves.foreach([&](LeafT &leaf, size_t) {
        if (strata_stop_requested()) return;
        openvdb::tree::ValueAccessor<const openvdb::MaskTree, false> acc(mask);
        std::optional<openvdb::tree::ValueAccessor<const TreeT, false>> sign_acc;
        if (sign_of) sign_acc.emplace(sign_of->tree());
        const openvdb::MaskTree::LeafNodeType *ml = acc.probeConstLeaf(leaf.origin());
        const bool tile_on = !ml && acc.isValueOn(leaf.origin());
        for (auto it = leaf.beginValueOn(); it; ++it) {
            bool in = ml ? ml->isValueOn(it.pos()) : tile_on;
            if (in == inside) {
                float x = sign_acc ? sign_acc->getValue(it.getCoord()) : *it;
                leaf.setValueOff(it.pos(), x < 0 ? -bg : bg);
            }
        }
    });
}

/* local_smooth_csg on masks (blend_mask): the inputs are clipped to the
 * compute mask (tools::clip keeps a level set's inside as inside), widened
 * and blended there only, and the blend's voxels in the replace mask are
 * copied over the exact boolean. Widening and re-normalisation (the fast
 * sweeps) so cost the blend's neighbourhood, not the volume; the rest is
 * linear copies of the inputs' topology. Same band as local_smooth_csg. */
FloatGrid::Ptr sparse_smooth_csg(const strata_volume &a, const strata_volume &b, strata_csg_op op, double r,
                                 double band_in, double band_out, const BlendMask &m,
                                 ProgressInterrupter *interrupter) {
    namespace vt = openvdb::tools;
    FloatGrid::Ptr base = exact_csg(*a.grid, *b.grid, op);
    if (m.empty || interrupter->wasInterrupted()) return base;
    FloatGrid::Ptr blend = blend_clipped(a, b, op, r, band_in, band_out, [&](const strata_volume &v) {
        /* a shallow copy (the tree is shared, read only) tagged as a level
         * set, so that clip keeps the inside tiles' sign */
        FloatGrid::Ptr shallow = v.grid->copy();
        shallow->setGridClass(openvdb::GRID_LEVEL_SET);
        FloatGrid::Ptr c = vt::clip(*shallow, *m.compute);
        c->setGridClass(openvdb::GRID_LEVEL_SET);
        return c;
    }, interrupter);
    if (!blend) return nullptr;
    deactivate(*blend, m.replace->tree(), false);
    /* The exact boolean's voxels in the replace mask take the blend's sign,
     * not their own: where the smooth op removes a thin sliver (the lens of
     * a smooth intersection, a thin wall of a smooth subtract), the
     * re-normalised blend can be outside and inactive (more than band_out
     * voxels from what is left) where the exact result is inside; keeping
     * the exact sign there would leave a sign change with no active voxel,
     * which the mesher turns into a phantom surface. */
    deactivate(*base, m.replace->tree(), true, blend.get());
    if (interrupter->wasInterrupted()) return nullptr;
    vt::compReplace(*base, *blend);
    vt::pruneLevelSet(base->tree());
    return base;
}

/* Filters share this: copy, run f on a LevelSetFilter of the copy, wrap. */
template <class F>
strata_status run_filter(strata_context *ctx, const char *what, const strata_volume *v, double est_voxels, F &&f,
                         strata_volume **out) {
    /* The copy plus the filter's auxiliary leaf buffers (one or two per
     * leaf while a step runs): twice the grid, at the from_mesh rate. */
    strata_status s = check_cap(ctx, what, est_voxels, 2 * est_voxels * kBytesPerVoxel + 8.0 * 1024 * 1024,
                                "use a larger voxel size");
    if (s != STRATA_OK) return s;
    s = strata_progress(ctx, what, 0.0);
    if (s != STRATA_OK) return s;
    ProgressInterrupter interrupter(ctx, what);
    strata_volume *result = nullptr;
    in_arena(strata_context_threads(ctx), [&] {
        FloatGrid::Ptr copy = v->grid->deepCopy();
        openvdb::tools::LevelSetFilter<FloatGrid, FloatGrid, ProgressInterrupter> filter(*copy, &interrupter);
        f(filter, interrupter);
        if (interrupter.wasInterrupted()) return;
        copy->setGridClass(openvdb::GRID_LEVEL_SET);
        /* The tracker keeps the band's half-width (background / voxel). */
        result = new_volume(copy, v->band);
    });
    return finish_volume(ctx, what, interrupter.stop.load(), result, out);
}

} // namespace

extern "C" {

strata_status strata_volume_csg(strata_context *ctx, const strata_volume *a, const strata_volume *b,
                                strata_csg_op op_arg, double r, strata_volume **out) {
    /* read as an int: a C caller may pass any value, and loading an
     * out-of-range value through the C++ enum type is undefined (UBSan
     * reported it for op = 7) */
    int op_raw;
    static_assert(sizeof op_raw == sizeof op_arg, "enum size");
    std::memcpy(&op_raw, &op_arg, sizeof op_raw);
    const bool op_known = op_raw == STRATA_CSG_UNION || op_raw == STRATA_CSG_SUBTRACT || op_raw == STRATA_CSG_INTERSECT;
    const strata_csg_op op = op_known ? static_cast<strata_csg_op>(op_raw) : STRATA_CSG_UNION;
    const char *what = op_known ? csg_name(op) : "volume.csg";
    if (out) *out = nullptr;
    return guarded(ctx, what, [&]() -> strata_status {
        if (!out) return strata_fail(ctx, STRATA_ERR_INVALID, "%s: out is NULL", what);
        strata_status s = check_volume(ctx, what, a, "the volume");
        if (s == STRATA_OK) s = check_volume(ctx, what, b, "the other volume");
        if (s != STRATA_OK) return s;
        if (!op_known) return strata_fail(ctx, STRATA_ERR_INVALID, "%s: unknown CSG operation %d", what, op_raw);
        if (!std::isfinite(r))
            return strata_fail(ctx, STRATA_ERR_INVALID, "%s: smooth radius must be a finite number of metres, got %g",
                               what, r);
        if (r < 0)
            return strata_fail(ctx, STRATA_ERR_INVALID, "%s: smooth radius must be >= 0 m, got %g", what, r);
        /* Resampling one grid onto the other's voxels would blur it and hide a
         * recipe mistake; both volumes are made by from_mesh, so asking for
         * one voxel size is cheap and exact. */
        const double h = a->voxel_size;
        if (std::fabs(a->voxel_size - b->voxel_size) > 1e-9 * h)
            return strata_fail(ctx, STRATA_ERR_INVALID,
                               "%s: the volumes have different voxel sizes (%g m and %g m); make both with one "
                               "voxel size", what, a->voxel_size, b->voxel_size);
        if (a->grid->transform() != b->grid->transform())
            return strata_fail(ctx, STRATA_ERR_INVALID,
                               "%s: the volumes' voxel grids are not aligned (different transforms)", what);

        const double band_out = std::max(a->band, b->band);
        /* Band needed for the smooth op to be exact within the result's band
         * (see smooth_csg): band_out + 1.25 r / h, rounded up. */
        double band_in = r > 0 ? std::ceil(band_out + 1.25 * r / h - 1e-9) : 0;
        if (band_in > 1000)
            return strata_fail(ctx, STRATA_ERR_LIMIT,
                               "%s: smooth radius %g m needs a band of %.0f voxels at voxel %g m (at most 1000); "
                               "use a larger voxel size or a smaller radius", what, r, band_in, h);
        const bool widen_a = r > 0 && a->band < band_in, widen_b = r > 0 && b->band < band_in;

        /* Estimate before allocating. Band voxels scale with the band's
         * width, so a widened input has voxels * band_in / band. Peak: the
         * (widened) inputs, the exact boolean with the union of their leaves
         * (at most the sum), and the rebuilt result (from_mesh's rate). */
        double va = (double)a->voxels * (widen_a ? band_in / a->band : 1.0);
        double vb = (double)b->voxels * (widen_b ? band_in / b->band : 1.0);
        double base_voxels = va + vb;
        double out_voxels = r > 0 ? ((double)a->voxels / a->band + (double)b->voxels / b->band) * band_out : 0;
        double est_voxels = (widen_a ? va : 0) + (widen_b ? vb : 0) + base_voxels + out_voxels;
        s = check_cap(ctx, what, est_voxels, est_voxels * kBytesPerVoxel + 8.0 * 1024 * 1024,
                      "use a larger voxel size or a smaller smooth radius");
        if (s != STRATA_OK) return s;

        if (widen_a || widen_b)
            strata_note(ctx, "%s: smooth radius %g m needs a band of %.0f voxels; widened from %g", what, r, band_in,
                        widen_a && widen_b ? std::min(a->band, b->band) : widen_a ? a->band : b->band);

        /* Testing and benchmarking aid, not an interface: forces one smooth
         * path ("full", "box" or "sparse") so tests/c/test_csg_sparse.c and
         * bench/bench_csg.c can hold the local paths to the whole-grid one. */
        const char *path_env = std::getenv("STRATA_SMOOTH_CSG_PATH");
        const std::string path = path_env ? path_env : "";
        s = strata_progress(ctx, what, 0.0);
        if (s != STRATA_OK) return s;
        ProgressInterrupter interrupter(ctx, what);
        strata_volume *v = nullptr;
        in_arena(strata_context_threads(ctx), [&] {
            namespace vt = openvdb::tools;
            FloatGrid::Ptr g;
            double band = std::min(a->band, b->band);
            if (r == 0) {
                /* Exact boolean. Its values are the inputs' own, so the band
                 * guaranteed everywhere is the narrower input's. */
                g = exact_csg(*a->grid, *b->grid, op);
            } else if (std::optional<BlendMask> mask;
                       path != "full" && path != "box" &&
                       (mask = blend_mask(*a, *b, band_in, band_out, r / h,
                                          path == "sparse" ? INFINITY : 0.5 * (va + vb)))) {
                g = sparse_smooth_csg(*a, *b, op, r, band_in, band_out, *mask, &interrupter);
            } else if (std::optional<BlendRegion> region;
                       path != "full" && (region = blend_region(*a, *b, band_in, band_out, r / h))) {
                g = local_smooth_csg(*a, *b, op, r, band_in, band_out, *region, &interrupter);
            } else {
                FloatGrid::ConstPtr A = a->grid, B = b->grid;
                if (widen_a) A = widen_band(*a->grid, a->band, band_in);
                if (!interrupter.wasInterrupted() && widen_b) B = widen_band(*b->grid, b->band, band_in);
                if (interrupter.wasInterrupted() || !A || !B) return;
                g = smooth_csg(*A, *B, op, r, band_out, &interrupter);
                band = band_out;
            }
            if (interrupter.wasInterrupted() || !g) return;
            g->setGridClass(openvdb::GRID_LEVEL_SET);
            g->setName("surface");
            v = new_volume(g, band);
        });
        return finish_volume(ctx, what, interrupter.stop.load(), v, out);
    });
}

strata_status strata_volume_noise(strata_context *ctx, const strata_volume *v, const strata_volume_noise_opts *o,
                                  strata_volume **out) {
    const char *what = "volume.noise";
    if (out) *out = nullptr;
    return guarded(ctx, what, [&]() -> strata_status {
        if (!out) return strata_fail(ctx, STRATA_ERR_INVALID, "%s: out is NULL", what);
        strata_status s = check_volume(ctx, what, v, "the volume");
        if (s != STRATA_OK) return s;
        if (!o) return strata_fail(ctx, STRATA_ERR_INVALID, "%s: options are NULL", what);
        const double amp = o->amplitude;
        /* the noise is evaluated in float (noise.h): check the float too */
        if (!std::isfinite(amp) || !std::isfinite((float)amp))
            return strata_fail(ctx, STRATA_ERR_INVALID, "%s: amplitude must be a finite number of metres, got %g",
                               what, amp);
        for (int k = 0; k < 3; k++)
            if (!std::isfinite((float)o->frequency[k]) || o->frequency[k] < 0)
                return strata_fail(ctx, STRATA_ERR_INVALID, "%s: frequency must be finite and >= 0, got %g", what,
                                   o->frequency[k]);
        const int octaves = o->octaves ? o->octaves : 5;
        if (octaves < 1 || octaves > 16)
            return strata_fail(ctx, STRATA_ERR_INVALID, "%s: octaves must be 1 to 16, got %d", what, o->octaves);
        const double lac = o->lacunarity ? o->lacunarity : 2, gain = o->gain ? o->gain : 0.5;
        if (!(lac > 0) || !(gain > 0) || !std::isfinite((float)lac) || !std::isfinite((float)gain))
            return strata_fail(ctx, STRATA_ERR_INVALID, "%s: lacunarity and gain must be finite and > 0", what);
        /* No noise, nothing to do: the input itself (volumes are values). */
        if (amp == 0) {
            *out = strata_volume_retain(const_cast<strata_volume *>(v));
            return STRATA_OK;
        }
        const double h = v->voxel_size, band = v->band;
        /* fbm is in [-1, 1] (noise.h), so the zero crossing moves by at most
         * |amp|; the voxels within band * h of the new surface were within
         * band * h + |amp| of the old one, which the input band must cover. */
        const double band_in = std::ceil(band + std::fabs(amp) / h - 1e-9);
        if (band_in > 1000)
            return strata_fail(ctx, STRATA_ERR_LIMIT,
                               "%s: amplitude %g m needs a band of %.0f voxels at voxel %g m (at most 1000); use a "
                               "larger voxel size or a smaller amplitude", what, amp, band_in, h);
        /* Peak: the widened copy, and the swept copy of it (sdfToSdf). */
        double wide = (double)v->voxels * band_in / band;
        s = check_cap(ctx, what, 2 * wide, 2 * wide * kBytesPerVoxel + 8.0 * 1024 * 1024,
                      "use a larger voxel size or a smaller amplitude");
        if (s != STRATA_OK) return s;
        /* The |amp| / h extra layers are always added (the output keeps the
         * input's band); the user is told only when the amplitude is more
         * than the band itself, i.e. when the noise reaches past it. */
        if (std::fabs(amp) > band * h)
            strata_note(ctx, "%s: amplitude %g m needs a band of %.0f voxels; widened from %g", what, amp, band_in,
                        band);
        s = strata_progress(ctx, what, 0.0);
        if (s != STRATA_OK) return s;
        ProgressInterrupter interrupter(ctx, what);
        strata_fbm_opts fo = {};
        fo.octaves = octaves;
        fo.lacunarity = (float)lac;
        fo.gain = (float)gain;
        for (int k = 0; k < 3; k++) fo.frequency[k] = (float)o->frequency[k];
        fo.seed = o->seed;
        strata_volume *result = nullptr;
        in_arena(strata_context_threads(ctx), [&] {
            FloatGrid::Ptr g = widen_band(*v->grid, band, band_in);
            if (!g || interrupter.wasInterrupted()) return;
            using TreeT = FloatGrid::TreeType;
            using LeafT = TreeT::LeafNodeType;
            const openvdb::math::Transform &xf = g->transform();
            openvdb::tree::LeafManager<TreeT> leaves(g->tree());
            /* Per voxel, from its world position only: independent of the
             * thread split and of where the volume's tiles begin. */
            leaves.foreach([&](LeafT &leaf, size_t) {
                if (strata_stop_requested()) return; /* up to 512 fbm evaluations a leaf */
                for (auto it = leaf.beginValueOn(); it; ++it) {
                    openvdb::Vec3d p = xf.indexToWorld(it.getCoord());
                    float n = strata_noise_fbm(&fo, (float)p.x(), (float)p.y(), (float)p.z());
                    it.setValue((float)((double)*it + amp * (double)n));
                }
            });
            if (interrupter.wasInterrupted()) return;
            /* amp * grad(fbm) can exceed 1: no trimming before the sweep */
            g = renormalise(g, band, false, &interrupter);
            if (interrupter.wasInterrupted()) return;
            g->setName("surface");
            result = new_volume(g, band);
        });
        return finish_volume(ctx, what, interrupter.stop.load(), result, out);
    });
}

strata_status strata_volume_offset(strata_context *ctx, const strata_volume *v, double metres, strata_volume **out) {
    const char *what = "volume.offset";
    if (out) *out = nullptr;
    return guarded(ctx, what, [&]() -> strata_status {
        if (!out) return strata_fail(ctx, STRATA_ERR_INVALID, "%s: out is NULL", what);
        strata_status s = check_volume(ctx, what, v, "the volume");
        if (s != STRATA_OK) return s;
        if (!std::isfinite(metres))
            return strata_fail(ctx, STRATA_ERR_INVALID, "%s: distance must be a finite number of metres, got %g", what,
                               metres);
        /* Each step moves the surface half a voxel (the CFL limit in
         * LevelSetFilter::offset) and re-normalises: cost grows with
         * |metres| / h, so refuse absurd step counts instead of running for hours. */
        if (std::fabs(metres) / v->voxel_size > 20000)
            return strata_fail(ctx, STRATA_ERR_LIMIT,
                               "%s: %g m is %.0f voxels; at most 20000 voxels per offset", what, metres,
                               std::fabs(metres) / v->voxel_size);
        /* Growing by d scales the surface area (and the band voxels) by at
         * most ((E + 2d) / E)^2 for the smallest extent E (exact for a ball). */
        double e = min_extent(v), grow = 1;
        if (metres > 0 && e > 0) grow = std::pow((e + 2 * metres) / e, 2);
        double est = (double)v->voxels * grow;
        /* LevelSetFilter::offset adds the offset to the distance (offsetImpl):
         * a positive value moves the zero crossing inwards. Positive metres
         * here mean "grow", hence the minus. */
        return run_filter(ctx, what, v, est, [&](auto &filter, ProgressInterrupter &) { filter.offset((float)-metres); },
                          out);
    });
}

strata_status strata_volume_smooth(strata_context *ctx, const strata_volume *v, const strata_volume_smooth_opts *o,
                                   strata_volume **out) {
    const char *what = "volume.smooth";
    if (out) *out = nullptr;
    return guarded(ctx, what, [&]() -> strata_status {
        if (!out) return strata_fail(ctx, STRATA_ERR_INVALID, "%s: out is NULL", what);
        strata_status s = check_volume(ctx, what, v, "the volume");
        if (s != STRATA_OK) return s;
        int method_raw = STRATA_VOLUME_SMOOTH_MEAN_CURVATURE; /* as an int: see strata_volume_csg */
        static_assert(sizeof method_raw == sizeof o->method, "enum size");
        if (o) std::memcpy(&method_raw, &o->method, sizeof method_raw);
        int iterations = o && o->iterations ? o->iterations : 1;
        int width = o && o->width ? o->width : 1;
        if (method_raw != STRATA_VOLUME_SMOOTH_MEAN_CURVATURE && method_raw != STRATA_VOLUME_SMOOTH_GAUSSIAN)
            return strata_fail(ctx, STRATA_ERR_INVALID, "%s: unknown method %d", what, method_raw);
        const strata_volume_smooth_method method = static_cast<strata_volume_smooth_method>(method_raw);
        if (iterations < 1 || iterations > 1000)
            return strata_fail(ctx, STRATA_ERR_INVALID, "%s: iterations must be in [1, 1000], got %d", what,
                               iterations);
        /* The kernel must fit in the band, or it averages clamped background values. */
        if (width < 1 || width > std::max(1, (int)std::floor(v->band)))
            return strata_fail(ctx, STRATA_ERR_INVALID,
                               "%s: width must be in [1, %d] voxels (the band's half-width), got %d", what,
                               std::max(1, (int)std::floor(v->band)), width);
        /* Smoothing only shrinks the surface: the voxel count stays. */
        return run_filter(ctx, what, v, (double)v->voxels, [&](auto &filter, ProgressInterrupter &interrupter) {
            /* each iteration is a whole filter pass: poll between them too */
            for (int i = 0; i < iterations && !interrupter.wasInterrupted(); i++) {
                if (method == STRATA_VOLUME_SMOOTH_GAUSSIAN) filter.gaussian(width);
                else filter.meanCurvature();
            }
        }, out);
    });
}

} // extern "C"
