/*
 * strata subdivision: the C ABI of runtime/bridge/subdiv.h on top of
 * OpenSubdiv 3.5's Far layer (Pixar; the schemes are Catmull & Clark,
 * "Recursively generated B-spline surfaces on arbitrary topological meshes",
 * CAD 10(6), 1978; Loop, "Smooth subdivision surfaces based on triangles",
 * MS thesis, U. Utah, 1987; rules as specified by OpenSubdiv's Sdc layer).
 *
 * Flow: Far::TopologyDescriptor (faces + one face-varying channel per float
 * vertex attribute) -> TopologyRefinerFactory::Create -> RefineUniform ->
 * per level: PrimvarRefiner::Interpolate (float point attributes),
 * InterpolateFaceVarying (float vertex attributes), InterpolateFaceUniform
 * (a map to the input face, used for every face attribute) and a min rule for
 * int point attributes -> the last level's faces become the output mesh.
 *
 * Far refines single threaded; everything here is a fixed sequence of loops,
 * so the output is the same bytes on every run. No OpenVDB in this file.
 */
#include "bridge/subdiv.h"

#include <opensubdiv/far/error.h>
#include <opensubdiv/sdc/crease.h>
#include <opensubdiv/far/primvarRefiner.h>
#include <opensubdiv/far/topologyDescriptor.h>
#include <opensubdiv/far/topologyRefinerFactory.h>

#include <algorithm>
#include <climits>
#include <cmath>
#include <cstring>
#include <memory>
#include <mutex>
#include <new>
#include <string>
#include <vector>

namespace {

namespace Far = OpenSubdiv::Far;
namespace Sdc = OpenSubdiv::Sdc;

constexpr double kGiB = 1024.0 * 1024.0 * 1024.0;

/* ---- OpenSubdiv error messages ---- */

/* Far reports topology errors through one process-wide callback (far/error.h);
 * the default prints them. Ours keeps the last message of this thread so the
 * failing call can put it in its own context. */
thread_local std::string t_osd_error;
std::once_flag g_osd_once;

void osd_error_callback(Far::ErrorType, const char *message) {
    if (message) t_osd_error = message;
}

/* Far's warnings (also printed by default) are not ours to print: the
 * checks here report what matters through the context. */
void osd_warning_callback(const char *) {}

void osd_init() {
    std::call_once(g_osd_once, [] {
        Far::SetErrorCallback(osd_error_callback);
        Far::SetWarningCallback(osd_warning_callback);
    });
}

/* ---- primvar adaptors: PrimvarRefiner needs dst[i].Clear() and
 * dst[i].AddWithWeight(src[j] or dst[k], w). A Ref points at the N floats of
 * one element of a flat array; a Span indexes the array. ---- */

template <int N> struct Ref {
    float *p;
    void Clear() {
        for (int j = 0; j < N; j++) p[j] = 0.0f;
    }
    void AddWithWeight(const Ref &s, float w) {
        for (int j = 0; j < N; j++) p[j] += w * s.p[j];
    }
};

template <int N> struct Span {
    float *base;
    Ref<N> operator[](int i) const { return Ref<N>{base + (size_t)N * (size_t)i}; }
};

/* ---- checks and the size estimate ---- */

struct Counts {
    double v, e, f, c;  /* points, edges, faces, corners of one level */
};

/* Exact counts of the next level. Catmark and bilinear split every n-gon
 * into n quads: a face point per face, an edge point per edge, so
 * V' = V + E + F, F' = C (corners), E' = 2E + C (each edge in two, one new
 * edge per corner from its edge point to the face point), C' = 4F'. Loop
 * splits every triangle into four: V' = V + E, F' = 4F, E' = 2E + 3F, C' = 3F'. */
Counts next_level(const Counts &k, strata_subdiv_scheme s) {
    Counts n;
    if (s == STRATA_SUBDIV_LOOP) {
        n.v = k.v + k.e;
        n.f = 4 * k.f;
        n.e = 2 * k.e + 3 * k.f;
        n.c = 3 * n.f;
    } else {
        n.v = k.v + k.e + k.f;
        n.f = k.c;
        n.e = 2 * k.e + k.c;
        n.c = 4 * n.f;
    }
    return n;
}

/* Bytes per corner, edge and point of one refined level of OpenSubdiv's
 * topology (Vtr::Level + Vtr::Refinement: face-vertex and face-edge indices,
 * edge-vertex pairs, edge-face and vertex-face/vertex-edge incidences with
 * their local indices, offsets, sharpness, tags, parent/child maps). Charged
 * per level and calibrated on the whole operation: the peak resident growth
 * of strata_subdivide (VmHWM) on the bench meshes (loop on a 35k-triangle
 * grid, 2 and 3 levels; catmark on a 34.6k-quad sphere, 2 and 3 levels, and
 * on a 21.6k-quad box, 3 levels) was 0.79-0.84 of the estimate below. */
constexpr double kRefinerBytesPerCorner = 20.0;
constexpr double kRefinerBytesPerEdge = 20.0;
constexpr double kRefinerBytesPerPoint = 20.0;

struct AttrPlan {
    const strata_attr *a;
    enum Kind { POINT_FLOAT, POINT_INT, POINT_N, VERTEX_FLOAT, VERTEX_DROP, FACE, DETAIL } kind;
};

struct Plan {
    strata_subdiv_scheme scheme;
    int levels;
    int smooth_uv;
    double corner_angle;  /* degrees */
    std::vector<AttrPlan> attrs;
    Counts base;
    std::vector<Counts> level;  /* [0] = input, [levels] = output */
    double bytes;
};

const char *scheme_name(strata_subdiv_scheme s) {
    switch (s) {
    case STRATA_SUBDIV_CATMARK: return "catmark";
    case STRATA_SUBDIV_LOOP: return "loop";
    case STRATA_SUBDIV_BILINEAR: return "bilinear";
    }
    return "?";
}

strata_status check_input(strata_context *ctx, const char *what, const strata_geo *g, const strata_subdiv_opts *o,
                          Plan *p) {
    if (!g) return strata_fail(ctx, STRATA_ERR_INVALID, "%s: mesh is NULL", what);
    if (g->kind != STRATA_MESH)
        return strata_fail(ctx, STRATA_ERR_INVALID, "%s: geometry is not a mesh (kind %d)", what, (int)g->kind);
    if (g->nfaces == 0 || !strata_geo_face_start(g) || !strata_geo_corners(g))
        return strata_fail(ctx, STRATA_ERR_INVALID, "%s: mesh has no faces", what);
    if (!strata_geo_P(g) || g->npoints == 0) return strata_fail(ctx, STRATA_ERR_INVALID, "%s: mesh has no points", what);
    if (g->npoints > (size_t)INT_MAX || g->ncorners > (size_t)INT_MAX)
        return strata_fail(ctx, STRATA_ERR_LIMIT, "%s: %zu points / %zu corners exceed OpenSubdiv's 31-bit indices",
                           what, g->npoints, g->ncorners);
    if (strata_geo_has_nonfinite(g, 0))
        return strata_fail(ctx, STRATA_ERR_INVALID, "%s: mesh has NaN or infinite point positions", what);
    strata_subdiv_opts def = {};
    if (!o) o = &def;
    int levels = o->levels == 0 ? 1 : o->levels;
    if (levels < 1 || levels > STRATA_SUBDIV_MAX_LEVELS)
        return strata_fail(ctx, STRATA_ERR_INVALID, "%s: levels must be 1 to %d, got %d", what,
                           STRATA_SUBDIV_MAX_LEVELS, o->levels);
    /* read as an int: a C caller may pass any value, and loading an
     * out-of-range value through the C++ enum type is undefined */
    int scheme_raw;
    static_assert(sizeof scheme_raw == sizeof o->scheme, "enum size");
    memcpy(&scheme_raw, &o->scheme, sizeof scheme_raw);
    if (scheme_raw != STRATA_SUBDIV_CATMARK && scheme_raw != STRATA_SUBDIV_LOOP && scheme_raw != STRATA_SUBDIV_BILINEAR)
        return strata_fail(ctx, STRATA_ERR_INVALID, "%s: unknown scheme %d", what, scheme_raw);
    const uint32_t *fs = strata_geo_face_start(g);
    if (o->scheme == STRATA_SUBDIV_LOOP)
        for (size_t f = 0; f < g->nfaces; f++)
            if (fs[f + 1] - fs[f] != 3)
                return strata_fail(ctx, STRATA_ERR_INVALID,
                                   "%s: scheme 'loop' needs triangles, but face %zu has %u corners (use scheme "
                                   "'catmark', or triangulate the mesh first)",
                                   what, f, fs[f + 1] - fs[f]);
    /* A zero-length edge (a point twice in a row) has no sensible
     * subdivision, and OpenSubdiv would treat it as a degenerate edge. */
    const uint32_t *cp = strata_geo_corners(g);
    for (size_t f = 0; f < g->nfaces; f++)
        for (uint32_t c = fs[f]; c < fs[f + 1]; c++) {
            uint32_t next = c + 1 < fs[f + 1] ? c + 1 : fs[f];
            if (cp[c] == cp[next])
                return strata_fail(ctx, STRATA_ERR_INVALID,
                                   "%s: face %zu uses point %u twice in a row (a zero-length edge); fuse or clean "
                                   "the mesh first",
                                   what, f, cp[c]);
        }
    p->scheme = o->scheme;
    p->levels = levels;
    p->smooth_uv = o->smooth_uv != 0;
    double ca = o->corner_angle == 0 ? 30.0 : o->corner_angle;
    if (!std::isfinite(ca) || ca < 0 || ca > 180)
        return strata_fail(ctx, STRATA_ERR_INVALID, "%s: corner angle must be 0 to 180 degrees, got %g", what,
                           o->corner_angle);
    p->corner_angle = ca;
    p->attrs.clear();
    for (size_t i = 0; i < g->nattrs; i++) {
        const strata_attr *a = &g->attrs[i];
        AttrPlan ap{a, AttrPlan::DETAIL};
        switch (a->cls) {
        case STRATA_POINT:
            if (strcmp(a->name, "P") == 0) ap.kind = AttrPlan::POINT_FLOAT;
            else if (strcmp(a->name, "N") == 0 && a->type == STRATA_FLOAT && a->components == 3) ap.kind = AttrPlan::POINT_N;
            else ap.kind = a->type == STRATA_FLOAT ? AttrPlan::POINT_FLOAT : AttrPlan::POINT_INT;
            break;
        case STRATA_VERTEX: ap.kind = a->type == STRATA_FLOAT ? AttrPlan::VERTEX_FLOAT : AttrPlan::VERTEX_DROP; break;
        case STRATA_FACE: ap.kind = AttrPlan::FACE; break;
        case STRATA_DETAIL: ap.kind = AttrPlan::DETAIL; break;
        }
        p->attrs.push_back(ap);
    }
    return STRATA_OK;
}

/* Sorted undirected edge keys ((min << 32) | max), one per corner. */
std::vector<uint64_t> edge_keys(const strata_geo *g) {
    const uint32_t *fs = strata_geo_face_start(g), *cp = strata_geo_corners(g);
    std::vector<uint64_t> keys(g->ncorners);
    size_t k = 0;
    for (size_t f = 0; f < g->nfaces; f++)
        for (uint32_t c = fs[f]; c < fs[f + 1]; c++) {
            uint64_t a = cp[c], b = cp[c + 1 < fs[f + 1] ? c + 1 : fs[f]];
            keys[k++] = a < b ? (a << 32 | b) : (b << 32 | a);
        }
    std::sort(keys.begin(), keys.end());
    return keys;
}

/* Number of distinct undirected edges. */
size_t count_edges(const strata_geo *g) {
    std::vector<uint64_t> keys = edge_keys(g);
    return (size_t)(std::unique(keys.begin(), keys.end()) - keys.begin());
}

/*
 * Border corners. "Edge and corner" boundary interpolation only pins border
 * points that have a single face; a terrain grid's corner point with two
 * triangles (or any border point where the border turns) would be rounded
 * off by the border's smoothing curve, pulling the border off its lines.
 * So every border point where the border turns by more than corner_angle
 * (and every point with other than two border edges: bowties) is given an
 * infinitely sharp corner (TopologyDescriptor corners, Sdc "infinite"
 * sharpness), which OpenSubdiv keeps in place at every level.
 */
std::vector<Far::Index> border_corners(const strata_geo *g, double corner_angle_deg) {
    std::vector<uint64_t> keys = edge_keys(g);
    /* border edges: keys that occur once; as (point, neighbour) pairs both ways */
    std::vector<uint64_t> half;
    for (size_t i = 0; i < keys.size();) {
        size_t j = i;
        while (j < keys.size() && keys[j] == keys[i]) j++;
        if (j - i == 1) {
            uint64_t a = keys[i] >> 32, b = keys[i] & 0xffffffffu;
            half.push_back(a << 32 | b);
            half.push_back(b << 32 | a);
        }
        i = j;
    }
    std::sort(half.begin(), half.end());
    const float *P = strata_geo_P(g);
    const double cos_max = std::cos(corner_angle_deg * 3.14159265358979323846 / 180.0);
    std::vector<Far::Index> out;
    for (size_t i = 0; i < half.size();) {
        size_t j = i;
        uint64_t v = half[i] >> 32;
        while (j < half.size() && (half[j] >> 32) == v) j++;
        bool corner = j - i != 2;
        if (!corner) {
            const float *pv = P + 3 * v, *pa = P + 3 * (half[i] & 0xffffffffu), *pb = P + 3 * (half[i + 1] & 0xffffffffu);
            double d1[3], d2[3], l1 = 0, l2 = 0, dot = 0;
            for (int k = 0; k < 3; k++) {
                d1[k] = (double)pv[k] - pa[k];
                d2[k] = (double)pb[k] - pv[k];
                l1 += d1[k] * d1[k];
                l2 += d2[k] * d2[k];
                dot += d1[k] * d2[k];
            }
            /* the turn from a->v to v->b; zero-length edges do not make corners */
            corner = l1 > 0 && l2 > 0 && dot < cos_max * std::sqrt(l1 * l2);
        }
        if (corner) out.push_back((Far::Index)v);
        i = j;
    }
    return out;
}

void estimate(const strata_geo *g, Plan *p) {
    p->base = Counts{(double)g->npoints, (double)count_edges(g), (double)g->nfaces, (double)g->ncorners};
    p->level.assign(1, p->base);
    double refiner = 0;
    for (int l = 1; l <= p->levels; l++) {
        p->level.push_back(next_level(p->level.back(), p->scheme));
        const Counts &k = p->level.back();
        refiner += k.c * kRefinerBytesPerCorner + k.e * kRefinerBytesPerEdge + k.v * kRefinerBytesPerPoint;
    }
    const Counts &out = p->level[p->levels], &prev = p->level[p->levels - 1];
    double bytes = refiner;
    /* every level's face-varying values are stored in the refiner too: at
     * most one per corner, and our value arrays (two levels at a time) */
    for (const AttrPlan &ap : p->attrs) {
        double n = ap.a->components * 4.0;
        switch (ap.kind) {
        case AttrPlan::POINT_FLOAT: bytes += n * (out.v + prev.v); break;
        case AttrPlan::POINT_INT: bytes += n * (out.v + prev.v); break;
        case AttrPlan::POINT_N: bytes += 12.0 * out.v + 24.0 * out.v; break; /* N + double accumulators */
        case AttrPlan::VERTEX_FLOAT: {
            double values = 0;
            for (int l = 1; l <= p->levels; l++) values += 8.0 * p->level[l].c; /* refiner's value indices + tags */
            bytes += values + n * (out.c + prev.c) + n * out.c;
            break;
        }
        case AttrPlan::FACE: bytes += n * out.f; break;
        default: break;
        }
    }
    /* output topology, the root-face map (two levels), the descriptor */
    bytes += 4.0 * (out.f + 1) + 4.0 * out.c + 4.0 * (out.f + prev.f) + 4.0 * (double)g->nfaces;
    p->bytes = bytes;
}

strata_status check_cap(strata_context *ctx, const char *what, const strata_geo *g, Plan *p) {
    const Counts &out = p->level[p->levels];
    bool idx_over = out.c > (double)INT_MAX || out.v > (double)INT_MAX;
    if (strata_memory_fits(ctx, p->bytes) && !idx_over) return STRATA_OK;
    /* what fits is the cap less what the process already holds */
    double cap = (double)strata_context_memory_cap(ctx) - (double)strata_memory_in_use();
    /* the most levels that fit, for the message */
    Plan q = *p;
    int fit = 0;
    for (int l = p->levels - 1; l >= 1; l--) {
        q.levels = l;
        estimate(g, &q);
        const Counts &o = q.level[l];
        if (q.bytes <= cap && o.c <= (double)INT_MAX && o.v <= (double)INT_MAX) { fit = l; break; }
    }
    char hint[96];
    if (fit > 0) snprintf(hint, sizeof hint, "; at most %d level%s fit%s", fit, fit == 1 ? "" : "s", fit == 1 ? "s" : "");
    else snprintf(hint, sizeof hint, "; even 1 level does not fit");
    if (!idx_over) {
        char who[256];
        snprintf(who, sizeof who, "%s: %d levels of %s on %zu faces (an estimated %.4g faces and %.4g points)", what,
                 p->levels, scheme_name(p->scheme), g->nfaces, out.f, out.v);
        return strata_check_memory(ctx, who, p->bytes, hint + 2);
    }
    return strata_fail(ctx, STRATA_ERR_LIMIT,
                       "%s: %d levels of %s on %zu faces would make an estimated %.4g faces, %.4g points and "
                       "%.4g corners, past the 31-bit index limit%s",
                       what, p->levels, scheme_name(p->scheme), g->nfaces, out.f, out.v, out.c, hint);
}

/* ---- face-varying channels: weld the corners of one point that carry the
 * same value, so the channel is continuous there and a seam elsewhere ---- */

struct FVar {
    const strata_attr *a;
    int comps;
    std::vector<int> index;     /* per input corner: value index */
    std::vector<float> values;  /* level 0 values */
};

void weld(const strata_geo *g, const std::vector<uint32_t> &pt_start, const std::vector<uint32_t> &pt_corners,
          FVar &fv) {
    const float *v = (const float *)fv.a->data->data;
    const int n = fv.comps;
    fv.index.assign(g->ncorners, -1);
    fv.values.clear();
    int next = 0;
    for (size_t p = 0; p + 1 < pt_start.size(); p++) {
        uint32_t b = pt_start[p], e = pt_start[p + 1];
        for (uint32_t i = b; i < e; i++) {
            uint32_t c = pt_corners[i];
            int found = -1;
            for (uint32_t j = b; j < i && found < 0; j++) {
                uint32_t d = pt_corners[j];
                if (memcmp(v + (size_t)n * c, v + (size_t)n * d, sizeof(float) * n) == 0) found = fv.index[d];
            }
            if (found < 0) {
                found = next++;
                fv.values.insert(fv.values.end(), v + (size_t)n * c, v + (size_t)n * c + n);
            }
            fv.index[c] = found;
        }
    }
}

/* ---- per-level interpolation helpers ---- */

template <int N>
void interp_vertex(const Far::PrimvarRefiner &pr, int level, const float *src, float *dst) {
    Span<N> s{const_cast<float *>(src)}, d{dst};
    pr.Interpolate(level, s, d);
}

void interp_vertex_n(const Far::PrimvarRefiner &pr, int level, int n, const float *src, float *dst) {
    switch (n) {
    case 1: interp_vertex<1>(pr, level, src, dst); break;
    case 2: interp_vertex<2>(pr, level, src, dst); break;
    case 3: interp_vertex<3>(pr, level, src, dst); break;
    default: interp_vertex<4>(pr, level, src, dst); break;
    }
}

template <int N>
void interp_fvar(const Far::PrimvarRefiner &pr, int level, const float *src, float *dst, int channel) {
    Span<N> s{const_cast<float *>(src)}, d{dst};
    pr.InterpolateFaceVarying(level, s, d, channel);
}

void interp_fvar_n(const Far::PrimvarRefiner &pr, int level, int n, const float *src, float *dst, int channel) {
    switch (n) {
    case 1: interp_fvar<1>(pr, level, src, dst, channel); break;
    case 2: interp_fvar<2>(pr, level, src, dst, channel); break;
    case 3: interp_fvar<3>(pr, level, src, dst, channel); break;
    default: interp_fvar<4>(pr, level, src, dst, channel); break;
    }
}

/* Int point attributes, one level: children of points keep the value, edge
 * and face points take the per-component minimum of their parents. */
void interp_int(const Far::TopologyLevel &parent, bool face_points, int n, const int32_t *src, int32_t *dst) {
    for (int v = 0; v < parent.GetNumVertices(); v++) {
        Far::Index c = parent.GetVertexChildVertex(v);
        if (c >= 0) memcpy(dst + (size_t)n * c, src + (size_t)n * v, sizeof(int32_t) * n);
    }
    for (int e = 0; e < parent.GetNumEdges(); e++) {
        Far::Index c = parent.GetEdgeChildVertex(e);
        if (c < 0) continue;
        Far::ConstIndexArray ev = parent.GetEdgeVertices(e);
        for (int j = 0; j < n; j++)
            dst[(size_t)n * c + j] = std::min(src[(size_t)n * ev[0] + j], src[(size_t)n * ev[1] + j]);
    }
    /* Loop has no face points (and no face-to-child-vertex map to ask) */
    for (int f = 0; face_points && f < parent.GetNumFaces(); f++) {
        Far::Index c = parent.GetFaceChildVertex(f);
        if (c < 0) continue;
        Far::ConstIndexArray fv = parent.GetFaceVertices(f);
        for (int j = 0; j < n; j++) {
            int32_t m = src[(size_t)n * fv[0] + j];
            for (int i = 1; i < fv.size(); i++) m = std::min(m, src[(size_t)n * fv[i] + j]);
            dst[(size_t)n * c + j] = m;
        }
    }
}

/* Releases a strata_geo on scope exit unless released. */
struct GeoHolder {
    strata_geo *g = nullptr;
    ~GeoHolder() { strata_geo_release(g); }
    strata_geo *release() { strata_geo *r = g; g = nullptr; return r; }
};

struct BufHolder {
    strata_buffer *b = nullptr;
    ~BufHolder() { strata_buffer_release(b); }
};

strata_status run(strata_context *ctx, const strata_geo *g, const strata_subdiv_opts *o, strata_geo **out,
                  strata_subdiv_report *rep) {
    const char *what = "subdivide";
    Plan plan;
    strata_status s = check_input(ctx, what, g, o, &plan);
    if (s) return s;
    estimate(g, &plan);
    if (rep) {
        const Counts &k = plan.level[plan.levels];
        rep->estimate = strata_subdiv_estimate{(size_t)k.f, (size_t)k.v, (size_t)k.c, plan.bytes};
    }
    s = check_cap(ctx, what, g, &plan);
    if (s) return s;
    if ((s = strata_progress(ctx, what, 0.0))) return s;

    double t0 = strata_now();
    const int L = plan.levels;
    const uint32_t *fs = strata_geo_face_start(g), *cp = strata_geo_corners(g);

    /* ---- descriptor: faces, and one face-varying channel per float vertex attribute ---- */
    std::vector<int> verts_per_face(g->nfaces);
    for (size_t f = 0; f < g->nfaces; f++) verts_per_face[f] = (int)(fs[f + 1] - fs[f]);
    std::vector<FVar> fvars;
    int dropped = 0;
    for (const AttrPlan &ap : plan.attrs) {
        if (ap.kind == AttrPlan::VERTEX_FLOAT) fvars.push_back(FVar{ap.a, ap.a->components, {}, {}});
        if (ap.kind == AttrPlan::VERTEX_DROP) {
            strata_warn(ctx, "%s: int vertex attribute '%s' dropped (only float corner attributes are interpolated)",
                        what, ap.a->name);
            dropped++;
        }
    }
    std::vector<Far::TopologyDescriptor::FVarChannel> channels(fvars.size());
    if (!fvars.empty()) {
        std::vector<uint32_t> pt_start(g->npoints + 1, 0), pt_corners(g->ncorners);
        for (size_t c = 0; c < g->ncorners; c++) pt_start[cp[c] + 1]++;
        for (size_t p = 0; p < g->npoints; p++) pt_start[p + 1] += pt_start[p];
        std::vector<uint32_t> fill(pt_start.begin(), pt_start.end() - 1);
        for (size_t c = 0; c < g->ncorners; c++) pt_corners[fill[cp[c]]++] = (uint32_t)c;
        for (size_t i = 0; i < fvars.size(); i++) {
            weld(g, pt_start, pt_corners, fvars[i]);
            channels[i].numValues = (int)(fvars[i].values.size() / (size_t)fvars[i].comps);
            channels[i].valueIndices = fvars[i].index.data();
        }
    }
    Far::TopologyDescriptor desc;
    desc.numVertices = (int)g->npoints;
    desc.numFaces = (int)g->nfaces;
    desc.numVertsPerFace = verts_per_face.data();
    /* uint32 and int share size and representation for indices < 2^31 (checked) */
    std::vector<Far::Index> vert_indices(cp, cp + g->ncorners);
    desc.vertIndicesPerFace = vert_indices.data();
    std::vector<Far::Index> corners = border_corners(g, plan.corner_angle);
    std::vector<float> corner_sharpness(corners.size(), Sdc::Crease::SHARPNESS_INFINITE);
    desc.numCorners = (int)corners.size();
    desc.cornerVertexIndices = corners.empty() ? nullptr : corners.data();
    desc.cornerWeights = corners.empty() ? nullptr : corner_sharpness.data();
    desc.numFVarChannels = (int)channels.size();
    desc.fvarChannels = channels.empty() ? nullptr : channels.data();

    Sdc::Options sdc;
    sdc.SetVtxBoundaryInterpolation(Sdc::Options::VTX_BOUNDARY_EDGE_AND_CORNER);
    sdc.SetFVarLinearInterpolation(plan.smooth_uv ? Sdc::Options::FVAR_LINEAR_CORNERS_ONLY
                                                  : Sdc::Options::FVAR_LINEAR_ALL);
    Sdc::SchemeType type = plan.scheme == STRATA_SUBDIV_LOOP       ? Sdc::SCHEME_LOOP
                           : plan.scheme == STRATA_SUBDIV_BILINEAR ? Sdc::SCHEME_BILINEAR
                                                                   : Sdc::SCHEME_CATMARK;
    osd_init();
    t_osd_error.clear();
    std::unique_ptr<Far::TopologyRefiner> refiner(Far::TopologyRefinerFactory<Far::TopologyDescriptor>::Create(
        desc, Far::TopologyRefinerFactory<Far::TopologyDescriptor>::Options(type, sdc)));
    if (!refiner)
        return strata_fail(ctx, STRATA_ERR_INVALID, "%s: OpenSubdiv rejected the mesh topology: %s", what,
                           t_osd_error.empty() ? "no reason given" : t_osd_error.c_str());
    vert_indices = std::vector<Far::Index>();
    /* RefineUniform takes no interrupter: poll right before it */
    if ((s = strata_check_stop(ctx, what))) return s;
    Far::TopologyRefiner::UniformOptions uo(L);
    uo.fullTopologyInLastLevel = false; /* the last level only needs face-vertices and fvar values */
    refiner->RefineUniform(uo);
    const Far::TopologyLevel &last = refiner->GetLevel(L);
    /* (the counts equal the estimate: next_level is exact for the meshes
     * check_input lets through; the output arrays are sized from the
     * refiner's own counts in any case) */
    double t1 = strata_now();
    if ((s = strata_progress(ctx, what, 0.2))) return s;

    /* ---- the output mesh: topology first (attributes are added after it) ---- */
    const size_t nf = (size_t)last.GetNumFaces(), np = (size_t)last.GetNumVertices();
    const size_t nc = (size_t)last.GetNumFaceVertices();
    GeoHolder res;
    res.g = strata_geo_new(STRATA_MESH, np); /* its zero P is replaced below */
    if (!res.g) return strata_fail(ctx, STRATA_ERR_NOMEM, "%s: out of memory", what);
    {
        BufHolder bfs, bcp;
        bfs.b = strata_buffer_new((nf + 1) * 4);
        bcp.b = strata_buffer_new(nc * 4);
        if (!bfs.b || !bcp.b)
            return strata_fail(ctx, STRATA_ERR_NOMEM, "%s: out of memory for %zu faces", what, nf);
        uint32_t *ofs = (uint32_t *)bfs.b->data, *ocp = (uint32_t *)bcp.b->data;
        uint32_t at = 0;
        for (size_t f = 0; f < nf; f++) {
            if ((f & 0xffff) == 0xffff && (s = strata_check_stop(ctx, what))) return s;
            ofs[f] = at;
            Far::ConstIndexArray fv = last.GetFaceVertices((Far::Index)f);
            for (int i = 0; i < fv.size(); i++) ocp[at++] = (uint32_t)fv[i];
        }
        ofs[nf] = at;
        /* Built here directly (valid by construction), instead of
         * strata_geo_set_faces, which would validate and copy both arrays. */
        res.g->face_start = bfs.b;
        res.g->corner_point = bcp.b;
        bfs.b = bcp.b = nullptr;
        res.g->nfaces = nf;
        res.g->ncorners = nc;
    }
    Far::PrimvarRefiner pr(*refiner);

    /* ---- the map from output face to input face (for every face attribute) ---- */
    std::vector<int32_t> root(g->nfaces), root_next;
    for (size_t f = 0; f < g->nfaces; f++) root[f] = (int32_t)f;
    for (int l = 1; l <= L; l++) {
        root_next.assign((size_t)refiner->GetLevel(l).GetNumFaces(), 0);
        pr.InterpolateFaceUniform(l, root, root_next);
        root.swap(root_next);
        if ((s = strata_check_stop(ctx, what))) return s;
    }
    root_next = std::vector<int32_t>();

    bool had_n = false;
    double done = 0, total = (double)plan.attrs.size() + 1;
    for (const AttrPlan &ap : plan.attrs) {
        const strata_attr *a = ap.a;
        const int n = a->components;
        BufHolder buf;
        switch (ap.kind) {
        case AttrPlan::POINT_N: had_n = true; break;
        case AttrPlan::VERTEX_DROP: break;
        case AttrPlan::DETAIL:
            if (strata_geo_set_buffer(ctx, res.g, STRATA_DETAIL, a->name, a->type, n, a->data)) return strata_last_status(ctx);
            break;
        case AttrPlan::FACE: {
            buf.b = strata_buffer_new(nf * (size_t)n * 4);
            if (!buf.b) return strata_fail(ctx, STRATA_ERR_NOMEM, "%s: out of memory for '%s'", what, a->name);
            const size_t w = (size_t)n * 4;
            const unsigned char *src = (const unsigned char *)a->data->data;
            unsigned char *dst = (unsigned char *)buf.b->data;
            for (size_t f = 0; f < nf; f++) memcpy(dst + w * f, src + w * (size_t)root[f], w);
            if (strata_geo_set_buffer(ctx, res.g, STRATA_FACE, a->name, a->type, n, buf.b)) return strata_last_status(ctx);
            break;
        }
        case AttrPlan::POINT_FLOAT:
        case AttrPlan::POINT_INT: {
            /* level by level; the last level is written straight into the output buffer */
            std::vector<float> cur, nxt;
            std::vector<int32_t> icur, inxt;
            const bool is_int = ap.kind == AttrPlan::POINT_INT;
            buf.b = strata_buffer_new(np * (size_t)n * 4);
            if (!buf.b) return strata_fail(ctx, STRATA_ERR_NOMEM, "%s: out of memory for '%s'", what, a->name);
            for (int l = 1; l <= L; l++) {
                size_t cnt = (size_t)refiner->GetLevel(l).GetNumVertices() * (size_t)n;
                if (is_int) {
                    const int32_t *src = l == 1 ? (const int32_t *)a->data->data : icur.data();
                    int32_t *dst;
                    if (l == L) dst = (int32_t *)buf.b->data;
                    else { inxt.assign(cnt, 0); dst = inxt.data(); }
                    interp_int(refiner->GetLevel(l - 1), plan.scheme != STRATA_SUBDIV_LOOP, n, src, dst);
                    icur.swap(inxt);
                } else {
                    const float *src = l == 1 ? (const float *)a->data->data : cur.data();
                    float *dst;
                    if (l == L) dst = (float *)buf.b->data;
                    else { nxt.assign(cnt, 0.0f); dst = nxt.data(); }
                    interp_vertex_n(pr, l, n, src, dst);
                    cur.swap(nxt);
                }
                if (l < L && (s = strata_progress(ctx, what, 0.2 + 0.8 * (done + (double)l / L) / total))) return s;
                if ((s = strata_check_stop(ctx, what))) return s;
            }
            if (strata_geo_set_buffer(ctx, res.g, STRATA_POINT, a->name, a->type, n, buf.b)) return strata_last_status(ctx);
            break;
        }
        case AttrPlan::VERTEX_FLOAT: {
            int ch = 0;
            while (fvars[(size_t)ch].a != a) ch++;
            std::vector<float> cur = std::move(fvars[(size_t)ch].values), nxt;
            fvars[(size_t)ch].index = std::vector<int>();
            for (int l = 1; l <= L; l++) {
                nxt.assign((size_t)refiner->GetLevel(l).GetNumFVarValues(ch) * (size_t)n, 0.0f);
                interp_fvar_n(pr, l, n, cur.data(), nxt.data(), ch);
                cur.swap(nxt);
                if (l < L && (s = strata_progress(ctx, what, 0.2 + 0.8 * (done + (double)l / L) / total))) return s;
                if ((s = strata_check_stop(ctx, what))) return s;
            }
            nxt = std::vector<float>();
            buf.b = strata_buffer_new(nc * (size_t)n * 4);
            if (!buf.b) return strata_fail(ctx, STRATA_ERR_NOMEM, "%s: out of memory for '%s'", what, a->name);
            float *dst = (float *)buf.b->data;
            const size_t w = (size_t)n;
            size_t at = 0;
            for (size_t f = 0; f < nf; f++) {
                if ((f & 0xffff) == 0xffff && (s = strata_check_stop(ctx, what))) return s;
                Far::ConstIndexArray vals = last.GetFaceFVarValues((Far::Index)f, ch);
                for (int i = 0; i < vals.size(); i++, at++) memcpy(dst + w * at, cur.data() + w * (size_t)vals[i], 4 * w);
            }
            if (strcmp(a->name, "N") == 0 && n == 3)
                for (size_t c = 0; c < nc; c++) {
                    float *v = dst + 3 * c;
                    double len = std::sqrt((double)v[0] * v[0] + (double)v[1] * v[1] + (double)v[2] * v[2]);
                    if (len > 0) for (int j = 0; j < 3; j++) v[j] = (float)(v[j] / len);
                }
            if (strata_geo_set_buffer(ctx, res.g, STRATA_VERTEX, a->name, a->type, n, buf.b)) return strata_last_status(ctx);
            break;
        }
        }
        done += 1;
        if ((s = strata_check_stop(ctx, what))) return s;
    }
    refiner.reset();
    if ((s = strata_check_stop(ctx, what))) return s;
    if (had_n && (s = strata_geo_compute_normals(ctx, res.g))) return s;
    double t2 = strata_now();
    if ((s = strata_progress(ctx, what, 1.0))) return s;
    if (rep) {
        rep->refine_s = t1 - t0;
        rep->build_s = t2 - t1;
        rep->dropped = dropped;
    }
    *out = res.release();
    return STRATA_OK;
}

template <class F> strata_status guarded(strata_context *ctx, const char *what, F &&f) {
    try {
        return f();
    } catch (const std::bad_alloc &) {
        return strata_fail(ctx, STRATA_ERR_NOMEM, "%s: out of memory", what);
    } catch (const std::exception &e) {
        return strata_fail(ctx, STRATA_ERR_INTERNAL, "%s: %s", what, e.what());
    } catch (...) {
        return strata_fail(ctx, STRATA_ERR_INTERNAL, "%s: unknown C++ exception", what);
    }
}

} // namespace

extern "C" {

int strata_subdiv_scheme_parse(const char *name, strata_subdiv_scheme *out) {
    if (!name) return -1;
    if (strcmp(name, "catmark") == 0 || strcmp(name, "catmull-clark") == 0) *out = STRATA_SUBDIV_CATMARK;
    else if (strcmp(name, "loop") == 0) *out = STRATA_SUBDIV_LOOP;
    else if (strcmp(name, "bilinear") == 0) *out = STRATA_SUBDIV_BILINEAR;
    else return -1;
    return 0;
}

const char *strata_subdiv_scheme_name(strata_subdiv_scheme s) { return scheme_name(s); }

strata_status strata_subdiv_estimate_size(strata_context *ctx, const strata_geo *mesh, const strata_subdiv_opts *o,
                                          strata_subdiv_estimate *out) {
    return guarded(ctx, "subdivide", [&]() -> strata_status {
        Plan plan;
        strata_status s = check_input(ctx, "subdivide", mesh, o, &plan);
        if (s) return s;
        estimate(mesh, &plan);
        const Counts &k = plan.level[plan.levels];
        *out = strata_subdiv_estimate{(size_t)k.f, (size_t)k.v, (size_t)k.c, plan.bytes};
        return STRATA_OK;
    });
}

strata_status strata_subdivide(strata_context *ctx, const strata_geo *mesh, const strata_subdiv_opts *o,
                               strata_geo **out, strata_subdiv_report *report) {
    if (!out) return strata_fail(ctx, STRATA_ERR_INVALID, "subdivide: out is NULL");
    *out = nullptr;
    if (report) *report = strata_subdiv_report{};
    return guarded(ctx, "subdivide", [&] { return run(ctx, mesh, o, out, report); });
}

} // extern "C"
