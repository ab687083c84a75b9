// OpenMesh 9's DecimaterT on the inputs of bench_reduce (bench/reduce_inputs.lua),
// for the study in bench/README-reduce.md of why it is slow: the same PLY (read
// with strata_load, so the vertex order is the one the other methods see) as
// an OpenMesh TriMesh, then DecimaterT + ModQuadricT (priority module, no
// error limit), optionally + ModNormalFlippingT (binary module, its default
// 90 degrees), to TARGET faces with decimate_to_faces(0, TARGET), or to
// TARGET vertices with --vertices (decimate_to_faces(TARGET), the call's first
// argument). Prints one JSON object per line and mode: the phases' median
// wall times (TriMesh build, initialize = quadrics, decimate, garbage
// collection), process CPU time, faces reached, the collapses done and the
// candidate collapses evaluated (a counting binary module after the others:
// how many times a collapse's priority was computed), the result's open and
// non-manifold edges, and its Hausdorff distance to the input
// (runtime/ray/hausdorff.h). --no-count leaves the counting module out (one
// virtual call per candidate; the counts are then 0). --reorder builds the
// TriMesh with its points in Morton order and its faces sorted by their first
// point: the same surface stored in a more local order (it is not faster;
// bench/README-reduce.md).
//   cmake --build build --target openmesh_decimate
//   ./build/bench/openmesh_decimate [--repeats 3] [--samples 1000000] [--mode quadric|normal_flipping|both]
//       [--vertices] [--no-count] [--reorder] out/reduce_inputs/reduce_845k.ply 50000
// C++ here only because OpenMesh is: the project's runtime stays C (bench/ may hold C++17).
#include <OpenMesh/Core/Mesh/TriMesh_ArrayKernelT.hh>
#include <OpenMesh/Tools/Decimater/DecimaterT.hh>
#include <OpenMesh/Tools/Decimater/ModNormalFlippingT.hh>
#include <OpenMesh/Tools/Decimater/ModQuadricT.hh>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <ctime>
#include <string>
#include <vector>

#include "geo/geo.h"
#include "io/io.h"
#include "ray/hausdorff.h"

typedef OpenMesh::TriMesh_ArrayKernelT<> Mesh;
typedef OpenMesh::Decimater::DecimaterT<Mesh> Decimater;
typedef OpenMesh::Decimater::ModQuadricT<Mesh>::Handle HQuadric;
typedef OpenMesh::Decimater::ModNormalFlippingT<Mesh>::Handle HNormalFlipping;

// A binary module that accepts every collapse and counts how often it is asked:
// BaseDecimaterT::collapse_priority asks the binary modules first, once per
// candidate that passed is_collapse_legal.
template <class MeshT> class ModCountT : public OpenMesh::Decimater::ModBaseT<MeshT> {
public:
    DECIMATING_MODULE(ModCountT, MeshT, Count);
    explicit ModCountT(MeshT &m) : Base(m, true) {}
    float collapse_priority(const CollapseInfo &) override {
        ++evaluated;
        return Base::LEGAL_COLLAPSE;
    }
    void postprocess_collapse(const CollapseInfo &) override { ++collapses; }
    unsigned long long evaluated = 0, collapses = 0;
};
typedef ModCountT<Mesh>::Handle HCount;

static double wall_now() {
    timespec t;
    clock_gettime(CLOCK_MONOTONIC, &t);
    return (double)t.tv_sec + 1e-9 * (double)t.tv_nsec;
}
static double cpu_now() {
    timespec t;
    clock_gettime(CLOCK_PROCESS_CPUTIME_ID, &t);
    return (double)t.tv_sec + 1e-9 * (double)t.tv_nsec;
}
static double median(std::vector<double> v) {
    std::sort(v.begin(), v.end());
    size_t n = v.size();
    return n % 2 ? v[n / 2] : 0.5 * (v[n / 2 - 1] + v[n / 2]);
}

// Spreads the low 21 bits of x to every third bit (a Morton code's one axis).
static uint64_t spread3(uint64_t x) {
    x &= 0x1fffff;
    x = (x | x << 32) & 0x1f00000000ffffULL;
    x = (x | x << 16) & 0x1f0000ff0000ffULL;
    x = (x | x << 8) & 0x100f00f00f00f00fULL;
    x = (x | x << 4) & 0x10c30c30c30c30c3ULL;
    x = (x | x << 2) & 0x1249249249249249ULL;
    return x;
}

// The TriMesh in the input's order, or (reorder) with the points sorted along
// a Morton curve and the faces by their first point in that order, so that
// one-ring neighbours lie close together in OpenMesh's arrays.
static void build(const strata_geo *g, Mesh &m, bool reorder) {
    const float *P = strata_geo_P(g);
    const uint32_t *c = strata_geo_corners(g);
    const size_t np = g->npoints, nf = g->nfaces;
    std::vector<uint32_t> order(np), rank(np), faces(nf);
    for (size_t i = 0; i < np; i++) order[i] = (uint32_t)i;
    for (size_t f = 0; f < nf; f++) faces[f] = (uint32_t)f;
    if (reorder) {
        float lo[3], hi[3];
        strata_geo_bounds(g, lo, hi);
        std::vector<uint64_t> code(np);
        for (size_t i = 0; i < np; i++) {
            uint64_t k = 0;
            for (int a = 0; a < 3; a++) {
                double t = hi[a] > lo[a] ? (P[3 * i + a] - lo[a]) / ((double)hi[a] - lo[a]) : 0.0;
                k |= spread3((uint64_t)(t * 2097151.0)) << a;
            }
            code[i] = k;
        }
        std::stable_sort(order.begin(), order.end(), [&](uint32_t x, uint32_t y) { return code[x] < code[y]; });
    }
    for (size_t i = 0; i < np; i++) rank[order[i]] = (uint32_t)i;
    if (reorder) {
        auto first = [&](uint32_t f) { return std::min({rank[c[3 * f]], rank[c[3 * f + 1]], rank[c[3 * f + 2]]}); };
        std::stable_sort(faces.begin(), faces.end(), [&](uint32_t x, uint32_t y) { return first(x) < first(y); });
    }
    m.reserve(np, np + nf, nf);
    std::vector<Mesh::VertexHandle> vh(np);
    for (size_t k = 0; k < np; k++) {
        const size_t i = order[k];
        vh[i] = m.add_vertex(Mesh::Point(P[3 * i], P[3 * i + 1], P[3 * i + 2]));
    }
    for (uint32_t f : faces) m.add_face(vh[c[3 * f]], vh[c[3 * f + 1]], vh[c[3 * f + 2]]);
}

static strata_geo *to_geo(strata_context *ctx, const Mesh &m) {
    std::vector<float> P;
    std::vector<uint32_t> tris;
    P.reserve(3 * m.n_vertices());
    for (auto v : m.vertices()) {
        const Mesh::Point &p = m.point(v);
        P.insert(P.end(), {p[0], p[1], p[2]});
    }
    for (auto f : m.faces())
        for (auto v : m.fv_range(f)) tris.push_back((uint32_t)v.idx());
    strata_geo *g = nullptr;
    if (strata_mesh_from_triangles(ctx, P.data(), m.n_vertices(), tris.data(), tris.size() / 3, &g)) return nullptr;
    return g;
}

int main(int argc, char **argv) {
    int repeats = 3, by_vertices = 0, count = 1, reorder = 0;
    size_t samples = 1000000;
    std::string mode = "both";
    int i = 1;
    for (; i < argc && !strncmp(argv[i], "--", 2); i++) {
        if (!strcmp(argv[i], "--vertices")) { by_vertices = 1; continue; }
        if (!strcmp(argv[i], "--no-count")) { count = 0; continue; }
        if (!strcmp(argv[i], "--reorder")) { reorder = 1; continue; }
        if (i + 1 >= argc) break;
        if (!strcmp(argv[i], "--repeats")) repeats = atoi(argv[++i]);
        else if (!strcmp(argv[i], "--samples")) samples = (size_t)strtoull(argv[++i], nullptr, 10);
        else if (!strcmp(argv[i], "--mode")) mode = argv[++i];
        else break;
    }
    if (i + 2 != argc || repeats < 1 || (mode != "quadric" && mode != "normal_flipping" && mode != "both")) {
        fprintf(stderr, "usage: openmesh_decimate [--repeats R] [--samples S] [--mode quadric|normal_flipping|both] "
                        "[--vertices] [--no-count] [--reorder] INPUT.ply TARGET\n");
        return 2;
    }
    const char *path = argv[i];
    const size_t target = (size_t)atol(argv[i + 1]);
    strata_context *ctx = strata_context_new();
    strata_geo *in = nullptr;
    if (strata_load(ctx, path, &in) || !strata_geo_all_triangles(in)) {
        fprintf(stderr, "openmesh_decimate: %s: %s\n", path, in ? "not a triangle mesh" : strata_last_error(ctx));
        return 1;
    }
    float lo[3], hi[3];
    strata_geo_bounds(in, lo, hi);
    double diag = 0;
    for (int k = 0; k < 3; k++) diag += ((double)hi[k] - lo[k]) * ((double)hi[k] - lo[k]);
    diag = std::sqrt(diag);
    const char *base = strrchr(path, '/') ? strrchr(path, '/') + 1 : path;

    for (int nf = 0; nf < 2; nf++) {
        if ((nf && mode == "quadric") || (!nf && mode == "normal_flipping")) continue;
        std::vector<double> t_build, t_init, t_dec, t_gc, cpu;
        unsigned long long evaluated = 0, collapses = 0;
        strata_geo *out = nullptr;
        size_t faces = 0, verts = 0;
        for (int r = 0; r < repeats; r++) {
            Mesh m;
            double w0 = wall_now();
            build(in, m, reorder != 0);
            double w1 = wall_now(), c1 = cpu_now();
            if (nf) {
                m.request_face_normals();
                m.update_face_normals();
            }
            Decimater dec(m);
            HQuadric hq;
            HNormalFlipping hn;
            HCount hc;
            dec.add(hq);
            dec.module(hq).unset_max_err();
            if (nf) dec.add(hn);
            if (count) dec.add(hc);
            dec.initialize();
            double w2 = wall_now();
            if (by_vertices) dec.decimate_to_faces(target);
            else dec.decimate_to_faces(0, target);
            double w3 = wall_now();
            if (count) {
                evaluated = dec.module(hc).evaluated;
                collapses = dec.module(hc).collapses;
            }
            m.garbage_collection();
            double w4 = wall_now(), c4 = cpu_now();
            t_build.push_back(w1 - w0);
            t_init.push_back(w2 - w1);
            t_dec.push_back(w3 - w2);
            t_gc.push_back(w4 - w3);
            cpu.push_back(c4 - c1);
            faces = m.n_faces();
            verts = m.n_vertices();
            if (r == repeats - 1) out = to_geo(ctx, m);
        }
        strata_hausdorff_report hr;
        memset(&hr, 0, sizeof hr);
        strata_edge_report er;
        memset(&er, 0, sizeof er);
        if (out) strata_geo_edge_report(ctx, out, &er);
        if (!out || strata_mesh_hausdorff(ctx, in, out, samples, &hr)) {
            fprintf(stderr, "openmesh_decimate: %s\n", strata_last_error(ctx));
            return 1;
        }
        printf("{\"input\": \"%s\", \"input_triangles\": %zu, \"target\": %zu, \"target_is\": \"%s\", \"reordered\": %s, "
               "\"method\": \"%s\", \"runs\": %d, \"build_s\": %.3f, \"initialize_s\": %.3f, \"decimate_s\": %.3f, "
               "\"garbage_collection_s\": %.3f, \"wall_s\": %.3f, \"cpu_s\": %.3f, \"triangles\": %zu, "
               "\"points\": %zu, \"open_edges\": %zu, \"nonmanifold_edges\": %zu, \"collapses\": %llu, "
               "\"candidates_evaluated\": %llu, "
               "\"hausdorff\": %.6g, \"hausdorff_rel\": %.6g, \"mean_in_to_out\": %.6g, \"mean_out_to_in\": %.6g}\n",
               base, in->nfaces, target, by_vertices ? "vertices" : "faces", reorder ? "true" : "false",
               nf ? "openmesh_quadric_normal_flipping" : "openmesh_quadric", repeats, median(t_build),
               median(t_init), median(t_dec), median(t_gc), median(t_init) + median(t_dec) + median(t_gc),
               median(cpu), faces, verts, er.open_edges, er.nonmanifold_edges, collapses, evaluated, hr.hausdorff, hr.hausdorff / diag, hr.mean_a_to_b,
               hr.mean_b_to_a);
        fflush(stdout);
        strata_geo_release(out);
    }
    strata_geo_release(in);
    strata_context_release(ctx);
    return 0;
}
