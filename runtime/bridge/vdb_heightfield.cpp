/*
 * strata volumes: a narrow-band level set straight from a heightfield grid
 * (strata_volume_from_heightfield, runtime/bridge/vdb.h), and the voxel by
 * voxel comparison of two volumes the tests and the bench measure it with.
 *
 * The terrain solid of report 3.2 is "the stamped surface extruded down",
 * built until now as S.volume.from_mesh(ground:extrude{...}): OpenVDB's
 * meshToLevelSet rasterises every triangle of the top, walls and bottom,
 * signs the band by flood fill and grows it layer by layer (MeshToVolume.h),
 * holding an Int32 closest-primitive grid and per-thread partial trees on
 * the way (about 48 bytes per active voxel at its peak). A heightfield needs
 * none of that: the solid is {(x, z) in a rectangle R, bottom <= y <= h(x, z)}
 * with h the grid's piecewise-linear surface, so every voxel column knows
 * where the surface is (h at the column) and which triangles can be near it
 * (the cells within the band horizontally). Each 8^3 leaf is computed once,
 * in place, from those; the result is the same kind of grid meshToLevelSet
 * makes (transform, band, background, inactive inside at -background).
 *
 * Values (p a voxel centre, w = band * voxel):
 *  - top: the exact Euclidean distance to the grid's triangles (closest point
 *    on a triangle: Ericson, "Real-Time Collision Detection", 2005, 5.1.5),
 *    negative below the surface (the surface is a graph over XZ, so "below"
 *    is exact). The point straight above or below is on the surface, so only
 *    triangles nearer than |y - h(x, z)| (and w) horizontally can be closer;
 *    more than w inside the grid, only those within d L / sqrt(1 + L^2) (L
 *    the steepest slope around: see Builder::column). Each voxel looks at
 *    them in order of their horizontal distance, stops at the first one out
 *    of reach of the best distance so far, and skips one whose height range
 *    is far from y (distance^2 >= horizontal^2 + vertical gap^2).
 *  - walls and bottom: the exact signed distance of the prism R x [bottom, oo)
 *    (for orthogonal factors A x B, d^2 = d_A^2 + d_B^2 outside).
 *  - the solid's value is max(top, prism), the signed distance of an
 *    intersection (Ricci 1973's max), exact except near the rim where the top
 *    meets a wall of a rectangle smaller than the grid.
 * Which voxels need the top at all: by the height's Lipschitz bound L over the
 * cells within w, distance >= |y - h(x, z)| / sqrt(1 + L^2) (the closest
 * surface point q at horizontal distance r has |q_y - h| <= L r; minimise
 * r^2 + (u - L r)^2 over r), so a column's top band lies within
 * h(x, z) +- w sqrt(1 + L^2), and also within the heights of those cells +- w.
 *
 * Threads: leaf columns (8 x 8 voxel columns) are independent; each is a pure
 * function of the grid, written to its own slot, and the leaves are added to
 * the tree serially in slot order, so 1 and N threads give the same grid.
 */
#include "bridge/vdb.h"
#include "bridge/vdb_internal.hpp"

#include <openvdb/openvdb.h>
#include <openvdb/tools/MeshToVolume.h>
#include <openvdb/tools/Prune.h>
#include <openvdb/tools/SignedFloodFill.h>
#include <openvdb/tree/LeafManager.h>
#include <tbb/blocked_range.h>
#include <tbb/parallel_for.h>

#include <algorithm>
#include <atomic>
#include <cmath>
#include <cstdarg>
#include <cstdio>
#include <cstring>
#include <limits>
#include <memory>
#include <vector>

using namespace strata_vdb;

namespace {

using openvdb::Coord;
using openvdb::FloatGrid;
using FloatTree = FloatGrid::TreeType;
using Leaf = FloatTree::LeafNodeType;

constexpr double kDefaultBand = 3.0;
constexpr double kDefaultDepth = 20.0;
const char *const kGridName = "surface";
/* Points of one grid column may differ in x (of a row, in z) by this
 * fraction of a cell: the surface is then the grid with each column at its
 * first point's x, within 1e-5 cell of the mesh (far below the 1e-3 voxel the
 * values are held to). Lattice nodes may sit off the uniform spacing by 1%. */
constexpr double kColumnTolerance = 1e-5;
constexpr double kLatticeTolerance = 1e-2;

/* ---- the lattice, found from the mesh ---- */

struct Lattice {
    int nx = 0, nz = 0;          /* cells */
    std::vector<double> X, Z;    /* nx + 1 column x, nz + 1 row z (the points' own) */
    std::vector<float> H;        /* heights, (nx + 1) * (nz + 1), index j * (nx + 1) + i */
    std::vector<uint8_t> diag;   /* per cell (j * nx + i): 0 = the diagonal (i+1, j)-(i, j+1)
                                    (what S.grid makes), 1 = (i, j)-(i+1, j+1) */
    std::vector<float> cmin, cmax; /* per cell: lowest and highest corner height */
    std::vector<float> cgrad;    /* per cell: the steeper triangle's |grad h| (rounded up) */
    double x0 = 0, dx = 1, z0 = 0, dz = 1; /* nominal lattice: x0 + i dx */

    size_t node(int i, int j) const { return (size_t)j * (size_t)(nx + 1) + (size_t)i; }
    size_t cell(int i, int j) const { return (size_t)j * (size_t)nx + (size_t)i; }
    /* the cell column holding x (clamped to the grid) */
    int cell_x(double x) const { return locate(x, x0, dx, nx, X); }
    int cell_z(double z) const { return locate(z, z0, dz, nz, Z); }
    static int locate(double v, double v0, double dv, int n, const std::vector<double> &V) {
        double f = std::floor((v - v0) / dv);
        int i = f < 0 ? 0 : f > n - 1 ? n - 1 : (int)f;
        while (i > 0 && v < V[(size_t)i]) i--;
        while (i < n - 1 && v >= V[(size_t)i + 1]) i++;
        return i;
    }
    /* Height of the triangle surface at (x, z), clamped to the grid: the
     * plane of the triangle holding it, by its cell's diagonal. */
    double height(double x, double z) const {
        x = std::min(std::max(x, X.front()), X.back());
        z = std::min(std::max(z, Z.front()), Z.back());
        int i = cell_x(x), j = cell_z(z);
        double s = (x - X[(size_t)i]) / (X[(size_t)i + 1] - X[(size_t)i]);
        double t = (z - Z[(size_t)j]) / (Z[(size_t)j + 1] - Z[(size_t)j]);
        double h00 = H[node(i, j)], h10 = H[node(i + 1, j)], h01 = H[node(i, j + 1)], h11 = H[node(i + 1, j + 1)];
        if (diag[cell(i, j)] == 0) {
            if (s + t <= 1) return h00 + s * (h10 - h00) + t * (h01 - h00);
            return h11 + (1 - s) * (h01 - h11) + (1 - t) * (h10 - h11);
        }
        if (s >= t) return h00 + s * (h10 - h00) + t * (h11 - h10);
        return h00 + t * (h01 - h00) + s * (h11 - h01);
    }
};

strata_status not_a_grid(strata_context *ctx, const char *what, const char *fmt, ...)
    __attribute__((format(printf, 3, 4)));
strata_status not_a_grid(strata_context *ctx, const char *what, const char *fmt, ...) {
    char why[400];
    va_list ap;
    va_start(ap, fmt);
    vsnprintf(why, sizeof why, fmt, ap);
    va_end(ap);
    return strata_fail(ctx, STRATA_ERR_INVALID,
                       "%s: the ground is not a regular XZ grid (%s); it must be a triangle grid as S.grid makes "
                       "it, moved only in Y (displace_noise, S.stamp); use S.volume.from_mesh(ground:extrude{...}) "
                       "for other surfaces",
                       what, why);
}

/* Finds the lattice of a grid mesh: the node of every point by rounding to
 * the spacing of the first triangle's legs, every node used once, every
 * triangle spanning one cell, every cell covered by two triangles along one
 * of its diagonals. Points are numbered from 1 in messages, as from_mesh's. */
strata_status find_lattice(strata_context *ctx, const char *what, const strata_geo *mesh, Lattice &L) {
    if (!mesh) return strata_fail(ctx, STRATA_ERR_INVALID, "%s: ground is NULL", what);
    if (mesh->kind != STRATA_MESH)
        return strata_fail(ctx, STRATA_ERR_INVALID, "%s: the ground is not a mesh (kind %d)", what, (int)mesh->kind);
    const float *P = strata_geo_P(mesh);
    const uint32_t *fs = strata_geo_face_start(mesh), *cp = strata_geo_corners(mesh);
    if (!P || mesh->npoints < 4 || mesh->nfaces < 2 || !fs || !cp)
        return not_a_grid(ctx, what, "%zu points and %zu faces: a grid has at least 4 points and 2 triangles",
                          mesh->npoints, mesh->nfaces);
    if (strata_geo_has_nonfinite(mesh, 0))
        return strata_fail(ctx, STRATA_ERR_INVALID, "%s: the ground has NaN or infinite point positions", what);
    for (size_t f = 0; f < mesh->nfaces; f++)
        if (fs[f + 1] - fs[f] != 3)
            return not_a_grid(ctx, what, "face %zu has %u corners; a grid's faces are triangles", f + 1,
                              (unsigned)(fs[f + 1] - fs[f]));
    double xmin = INFINITY, xmax = -INFINITY, zmin = INFINITY, zmax = -INFINITY;
    for (size_t k = 0; k < mesh->npoints; k++) {
        xmin = std::min(xmin, (double)P[3 * k]);
        xmax = std::max(xmax, (double)P[3 * k]);
        zmin = std::min(zmin, (double)P[3 * k + 2]);
        zmax = std::max(zmax, (double)P[3 * k + 2]);
    }
    /* the first triangle's legs: a grid triangle spans one cell in x and z */
    double lx = 0, lz = 0;
    for (int e = 0; e < 3; e++) {
        const float *a = P + 3 * (size_t)cp[e], *b = P + 3 * (size_t)cp[(e + 1) % 3];
        lx = std::max(lx, std::fabs((double)b[0] - a[0]));
        lz = std::max(lz, std::fabs((double)b[2] - a[2]));
    }
    if (!(lx > 0) || !(lz > 0) || !(xmax > xmin) || !(zmax > zmin))
        return not_a_grid(ctx, what, "face 1 spans %g m in x and %g m in z; the grid spans %g x %g m", lx, lz,
                          xmax - xmin, zmax - zmin);
    double fx = (xmax - xmin) / lx, fz = (zmax - zmin) / lz;
    if (fx > 65535.5 || fz > 65535.5)
        return not_a_grid(ctx, what, "face 1's cell (%g x %g m) makes more than 65535 cells a side", lx, lz);
    int nx = (int)std::lround(fx), nz = (int)std::lround(fz);
    if (nx < 1 || nz < 1 || std::fabs(fx - nx) > kLatticeTolerance * 10 || std::fabs(fz - nz) > kLatticeTolerance * 10)
        return not_a_grid(ctx, what, "its extent %g x %g m is not a whole number of face 1's cells (%g x %g m)",
                          xmax - xmin, zmax - zmin, lx, lz);
    size_t nodes = (size_t)(nx + 1) * (size_t)(nz + 1);
    if (mesh->npoints != nodes)
        return not_a_grid(ctx, what, "%zu points, but a %d x %d cell grid of its extent has %zu", mesh->npoints, nx,
                          nz, nodes);
    if (mesh->nfaces != 2 * (size_t)nx * (size_t)nz)
        return not_a_grid(ctx, what, "%zu triangles, but a %d x %d cell grid has %zu", mesh->nfaces, nx, nz,
                          2 * (size_t)nx * (size_t)nz);
    L.nx = nx;
    L.nz = nz;
    L.x0 = xmin;
    L.z0 = zmin;
    L.dx = (xmax - xmin) / nx;
    L.dz = (zmax - zmin) / nz;
    L.X.assign((size_t)nx + 1, NAN);
    L.Z.assign((size_t)nz + 1, NAN);
    L.H.assign(nodes, 0.0f);
    std::vector<uint32_t> node_of(mesh->npoints);
    std::vector<uint32_t> owner(nodes, UINT32_MAX);
    for (size_t k = 0; k < mesh->npoints; k++) {
        if ((k & 0xffff) == 0) {
            strata_status s = strata_check_stop(ctx, what);
            if (s != STRATA_OK) return s;
        }
        double x = P[3 * k], z = P[3 * k + 2];
        long i = std::lround((x - xmin) / L.dx), j = std::lround((z - zmin) / L.dz);
        double ex = std::fabs(x - (xmin + (double)i * L.dx)), ez = std::fabs(z - (zmin + (double)j * L.dz));
        if (ex > kLatticeTolerance * L.dx || ez > kLatticeTolerance * L.dz)
            return not_a_grid(ctx, what,
                              "point %zu at x = %g, z = %g is off the lattice x = %g + i * %g, z = %g + j * %g",
                              k + 1, x, z, xmin, L.dx, zmin, L.dz);
        size_t n = (size_t)j * (size_t)(nx + 1) + (size_t)i;
        if (owner[n] != UINT32_MAX)
            return not_a_grid(ctx, what, "points %u and %zu are both at lattice node (%ld, %ld), x = %g, z = %g",
                              owner[n] + 1, k + 1, i, j, x, z);
        owner[n] = (uint32_t)k;
        node_of[k] = (uint32_t)n;
        double &cx = L.X[(size_t)i], &cz = L.Z[(size_t)j];
        if (std::isnan(cx)) cx = x;
        else if (std::fabs(x - cx) > kColumnTolerance * L.dx)
            return not_a_grid(ctx, what, "point %zu has x = %.9g but its grid column has x = %.9g", k + 1, x, cx);
        if (std::isnan(cz)) cz = z;
        else if (std::fabs(z - cz) > kColumnTolerance * L.dz)
            return not_a_grid(ctx, what, "point %zu has z = %.9g but its grid row has z = %.9g", k + 1, z, cz);
        L.H[n] = P[3 * k + 1];
    }
    /* Every node is used once (counts match), so every column and row has a
     * coordinate; they increase since nodes were found by rounding. */
    size_t ncells = (size_t)nx * (size_t)nz;
    std::vector<uint8_t> missing(ncells, 0), count(ncells, 0);
    for (size_t f = 0; f < mesh->nfaces; f++) {
        int ci[3], cj[3];
        for (int c = 0; c < 3; c++) {
            uint32_t n = node_of[cp[3 * f + (size_t)c]];
            ci[c] = (int)(n % (uint32_t)(nx + 1));
            cj[c] = (int)(n / (uint32_t)(nx + 1));
        }
        int i0 = std::min({ci[0], ci[1], ci[2]}), i1 = std::max({ci[0], ci[1], ci[2]});
        int j0 = std::min({cj[0], cj[1], cj[2]}), j1 = std::max({cj[0], cj[1], cj[2]});
        unsigned have = 0;
        for (int c = 0; c < 3; c++) have |= 1u << (((ci[c] - i0) + 2 * (cj[c] - j0)) & 3);
        if (i1 - i0 != 1 || j1 - j0 != 1 || __builtin_popcount(have) != 3)
            return not_a_grid(ctx, what, "face %zu (points %u, %u, %u) does not span one grid cell", f + 1,
                              cp[3 * f] + 1, cp[3 * f + 1] + 1, cp[3 * f + 2] + 1);
        size_t c = (size_t)j0 * (size_t)nx + (size_t)i0;
        if (count[c] >= 2)
            return not_a_grid(ctx, what, "face %zu is a third triangle in cell (%d, %d)", f + 1, i0, j0);
        /* corner bits: 1 = (i, j), 2 = (i+1, j), 4 = (i, j+1), 8 = (i+1, j+1) */
        missing[c] |= (uint8_t)(~have & 15u);
        count[c]++;
    }
    L.diag.resize(ncells);
    L.cmin.resize(ncells);
    L.cmax.resize(ncells);
    L.cgrad.resize(ncells);
    for (int j = 0; j < nz; j++)
        for (int i = 0; i < nx; i++) {
            size_t c = L.cell(i, j);
            /* two triangles on one diagonal miss opposite corners: 1 and 8 for
             * the (i+1, j)-(i, j+1) diagonal, 2 and 4 for (i, j)-(i+1, j+1) */
            if (count[c] != 2 || (missing[c] != 9 && missing[c] != 6))
                return not_a_grid(ctx, what, "cell (%d, %d) at x = %g, z = %g is not split into two triangles "
                                  "along one diagonal", i, j, L.X[(size_t)i], L.Z[(size_t)j]);
            L.diag[c] = missing[c] == 9 ? 0 : 1;
            double h00 = L.H[L.node(i, j)], h10 = L.H[L.node(i + 1, j)], h01 = L.H[L.node(i, j + 1)],
                   h11 = L.H[L.node(i + 1, j + 1)];
            double cw = L.X[(size_t)i + 1] - L.X[(size_t)i], ch = L.Z[(size_t)j + 1] - L.Z[(size_t)j];
            if (!(cw > 0) || !(ch > 0))
                return not_a_grid(ctx, what, "cell (%d, %d) has zero width", i, j);
            L.cmin[c] = (float)std::min({h00, h10, h01, h11});
            L.cmax[c] = (float)std::max({h00, h10, h01, h11});
            double g0, g1;
            if (L.diag[c] == 0) {
                g0 = std::hypot((h10 - h00) / cw, (h01 - h00) / ch);
                g1 = std::hypot((h11 - h01) / cw, (h11 - h10) / ch);
            } else {
                g0 = std::hypot((h10 - h00) / cw, (h11 - h10) / ch);
                g1 = std::hypot((h11 - h01) / cw, (h01 - h00) / ch);
            }
            /* a bound: round up */
            L.cgrad[c] = std::nextafter((float)std::max(g0, g1), INFINITY);
        }
    return STRATA_OK;
}

/* ---- the solid ---- */

struct Solid {
    double rx0, rx1, rz0, rz1; /* the rectangle, clipped to the grid */
    double bottom;             /* m */
    double lowest;             /* the lowest height inside the rectangle */
    double highest;            /* the highest corner height of the cells it touches */
    double h;                  /* voxel */
    float w;                   /* band half-width in metres, as meshToLevelSet rounds it: float(band) * float(h) */
};

/* Lowest height of the surface inside the rectangle: h is linear on each
 * triangle, so its minimum over the rectangle is at a node inside it or on the
 * rectangle's edges where they cross grid lines or diagonals, or at a corner. */
double lowest_inside(const Lattice &L, const Solid &S) {
    double lo = INFINITY;
    for (int j = 0; j <= L.nz; j++) {
        if (L.Z[(size_t)j] < S.rz0 || L.Z[(size_t)j] > S.rz1) continue;
        for (int i = 0; i <= L.nx; i++)
            if (L.X[(size_t)i] >= S.rx0 && L.X[(size_t)i] <= S.rx1) lo = std::min(lo, (double)L.H[L.node(i, j)]);
    }
    /* an edge along x at z (x from x0 to x1): grid columns and diagonal crossings */
    auto along_x = [&](double z, double x0, double x1) {
        lo = std::min({lo, L.height(x0, z), L.height(x1, z)});
        int j = L.cell_z(z);
        double t = (z - L.Z[(size_t)j]) / (L.Z[(size_t)j + 1] - L.Z[(size_t)j]);
        for (int i = L.cell_x(x0); i <= L.cell_x(x1); i++) {
            double xa = L.X[(size_t)i], xb = L.X[(size_t)i + 1];
            double s = L.diag[L.cell(i, j)] == 0 ? 1 - t : t; /* where the diagonal crosses this z */
            for (double x : {xa, xb, xa + s * (xb - xa)})
                if (x >= x0 && x <= x1) lo = std::min(lo, L.height(x, z));
        }
    };
    auto along_z = [&](double x, double z0, double z1) {
        lo = std::min({lo, L.height(x, z0), L.height(x, z1)});
        int i = L.cell_x(x);
        double s = (x - L.X[(size_t)i]) / (L.X[(size_t)i + 1] - L.X[(size_t)i]);
        for (int j = L.cell_z(z0); j <= L.cell_z(z1); j++) {
            double za = L.Z[(size_t)j], zb = L.Z[(size_t)j + 1];
            double t = L.diag[L.cell(i, j)] == 0 ? 1 - s : s;
            for (double z : {za, zb, za + t * (zb - za)})
                if (z >= z0 && z <= z1) lo = std::min(lo, L.height(x, z));
        }
    };
    along_x(S.rz0, S.rx0, S.rx1);
    along_x(S.rz1, S.rx0, S.rx1);
    along_z(S.rx0, S.rz0, S.rz1);
    along_z(S.rx1, S.rz0, S.rz1);
    return lo;
}

/* signed distance to the rectangle in XZ (negative inside), exact */
inline double rect_sdf(const Solid &S, double x, double z) {
    double ox = std::max(S.rx0 - x, x - S.rx1), oz = std::max(S.rz0 - z, z - S.rz1);
    if (ox > 0 || oz > 0) {
        ox = std::max(ox, 0.0);
        oz = std::max(oz, 0.0);
        return std::sqrt(ox * ox + oz * oz); /* metres: no overflow to guard against (std::hypot is slower) */
    }
    return std::max(ox, oz);
}

inline int floor_div8(int v) { return v >= 0 ? v / 8 : -((-v + 7) / 8); }

/* One triangle near one voxel column (x, z), set up for every height y of the
 * column: Ericson's closest point on a triangle (2005, 5.1.5,
 * ClosestPtPointTriangle) classifies p by the signs of d1 = ab.ap, d2 = ac.ap
 * and of d3..d6, the same products from b and c; with ap = (px, y - ay, pz)
 * those are d1 = k1 + ab_y (y - ay), d2 = k2 + ac_y (y - ay), d3 = d1 - ab.ab,
 * d4 = d2 - ab.ac, d5 = d1 - ab.ac, d6 = d2 - ac.ac (bp = ap - ab, cp = ap -
 * ac), so a voxel costs two products and the residual. */
struct Tri {
    double hd2;          /* squared horizontal distance from the column to the triangle */
    double lo, hi;       /* its lowest and highest corner */
    double px, pz, ay;   /* the column minus corner a in x and z; a's height */
    double ab[3], ac[3];
    double d00, d01, d11; /* ab.ab, ab.ac, ac.ac */
    double k1, k2;       /* ab.ap and ac.ap without their y terms */
    uint32_t key;        /* cell and half, for a total order on ties */

    void set(double x, double z, const double a[3], const double b[3], const double c[3]) {
        for (int k = 0; k < 3; k++) { ab[k] = b[k] - a[k]; ac[k] = c[k] - a[k]; }
        px = x - a[0];
        pz = z - a[2];
        ay = a[1];
        d00 = ab[0] * ab[0] + ab[1] * ab[1] + ab[2] * ab[2];
        d01 = ab[0] * ac[0] + ab[1] * ac[1] + ab[2] * ac[2];
        d11 = ac[0] * ac[0] + ac[1] * ac[1] + ac[2] * ac[2];
        k1 = ab[0] * px + ab[2] * pz;
        k2 = ac[0] * px + ac[2] * pz;
        lo = std::min({a[1], b[1], c[1]});
        hi = std::max({a[1], b[1], c[1]});
    }
    /* squared distance from (x, y, z) to the triangle */
    double dist2(double y) const {
        const double py = y - ay;
        const double d1 = k1 + ab[1] * py, d2 = k2 + ac[1] * py;
        double v, w;
        if (d1 <= 0 && d2 <= 0) {
            v = 0; w = 0;                             /* vertex a */
        } else {
            const double d3 = d1 - d00, d4 = d2 - d01;
            const double d5 = d1 - d01, d6 = d2 - d11;
            const double vc = d1 * d4 - d3 * d2, vb = d5 * d2 - d1 * d6, va = d3 * d6 - d5 * d4;
            if (d3 >= 0 && d4 <= d3) { v = 1; w = 0; }                          /* vertex b */
            else if (vc <= 0 && d1 >= 0 && d3 <= 0) { v = d1 / (d1 - d3); w = 0; } /* edge ab */
            else if (d6 >= 0 && d5 <= d6) { v = 0; w = 1; }                     /* vertex c */
            else if (vb <= 0 && d2 >= 0 && d6 <= 0) { v = 0; w = d2 / (d2 - d6); } /* edge ac */
            else if (va <= 0 && (d4 - d3) >= 0 && (d5 - d6) >= 0) {            /* edge bc */
                w = (d4 - d3) / ((d4 - d3) + (d5 - d6));
                v = 1 - w;
            } else {                                                             /* the face */
                const double denom = 1 / (va + vb + vc);
                v = vb * denom;
                w = vc * denom;
            }
        }
        const double ex = px - v * ab[0] - w * ac[0], ey = py - v * ab[1] - w * ac[1], ez = pz - v * ab[2] - w * ac[2];
        return ex * ex + ey * ey + ez * ez;
    }
};

/* Squared distance in XZ from (x, z) to a half of a cell: the cell's
 * rectangle cut by the diagonal line through (u0, v0)-(u1, v1), keeping the
 * side of corner (kx, kz). On that side the clamp into the rectangle stays in
 * the half (it raises a negative barycentric coordinate only to 0), so the
 * distance is the rectangle's; across the line the closest point lies on the
 * diagonal segment. */
inline double half_cell_dist2(double x, double z, double x0, double x1, double z0, double z1, double u0, double v0,
                              double u1, double v1, double kx, double kz) {
    const double ex = u1 - u0, ez = v1 - v0;
    const double side_p = ex * (z - v0) - ez * (x - u0), side_k = ex * (kz - v0) - ez * (kx - u0);
    if (side_p * side_k >= 0) {
        const double dx = std::max({x0 - x, x - x1, 0.0}), dz = std::max({z0 - z, z - z1, 0.0});
        return dx * dx + dz * dz;
    }
    double t = ((x - u0) * ex + (z - v0) * ez) / (ex * ex + ez * ez);
    t = std::min(std::max(t, 0.0), 1.0);
    const double dx = x - (u0 + t * ex), dz = z - (v0 + t * ez);
    return dx * dx + dz * dz;
}

/* One voxel column of a leaf column: where its values must be computed. */
struct Column {
    double x, z;
    double sr;          /* rect_sdf */
    double hc;          /* surface height at the column (clamped to the grid) */
    double off2;        /* squared horizontal distance from the column to the grid */
    double top_lo, top_hi; /* world y range holding the top's band (empty when lo > hi) */
    double reach2;      /* the closest triangle lies within reach2 * d^2 horizontally (see value) */
    int nranges;        /* 0 (no voxel in the band), 1 or 2 */
    int lo[2], hi[2];   /* voxel index ranges to compute */
};

struct Scratch {
    Column col[64];
    std::vector<Tri> tris;
    std::vector<uint32_t> order;
    std::vector<int> levels;
    std::vector<std::unique_ptr<Leaf>> leaves;
    std::vector<uint32_t> on;
};

struct Builder {
    const Lattice &L;
    const Solid &S;
    double w2;

    /* The cells near (x, z) (those within w horizontally) as an index box. */
    void cell_box(double x, double z, int &i0, int &i1, int &j0, int &j1) const {
        const double w = S.w;
        i0 = L.cell_x(x - w);
        i1 = L.cell_x(x + w);
        j0 = L.cell_z(z - w);
        j1 = L.cell_z(z + w);
    }

    /* Fills the column's ranges from the cells within w: their height range
     * and steepest slope bound the top's band. */
    void column(Column &c, double x, double z) const {
        const double w = S.w;
        c.x = x;
        c.z = z;
        c.sr = rect_sdf(S, x, z);
        c.nranges = 0;
        c.top_lo = INFINITY;
        c.top_hi = -INFINITY;
        if (!(c.sr < w)) return;
        double cx = std::min(std::max(x, L.X.front()), L.X.back());
        double cz = std::min(std::max(z, L.Z.front()), L.Z.back());
        c.off2 = (x - cx) * (x - cx) + (z - cz) * (z - cz);
        c.hc = L.height(cx, cz);
        int i0, i1, j0, j1;
        cell_box(x, z, i0, i1, j0, j1);
        double grad = 0, hmin = INFINITY, hmax = -INFINITY;
        for (int j = j0; j <= j1; j++) {
            double dz = std::max({L.Z[(size_t)j] - z, z - L.Z[(size_t)j + 1], 0.0});
            for (int i = i0; i <= i1; i++) {
                double dx = std::max({L.X[(size_t)i] - x, x - L.X[(size_t)i + 1], 0.0});
                if (!(dx * dx + dz * dz < w2)) continue;
                size_t ci = L.cell(i, j);
                grad = std::max(grad, (double)L.cgrad[ci]);
                hmin = std::min(hmin, (double)L.cmin[ci]);
                hmax = std::max(hmax, (double)L.cmax[ci]);
            }
        }
        const double h = S.h;
        /* Where the closest surface point q is not on the grid's outer edge
         * (the column is more than w inside it), p - q lies in the normal cone
         * of the surface at q, whose directions have |horizontal| <= L
         * |vertical| for slopes up to L (the polar of the tangent cone of
         * the region under a graph with |grad h| <= L), so q lies within
         * d L / sqrt(1 + L^2) of the column horizontally. */
        const double edge = std::min({x - L.X.front(), L.X.back() - x, z - L.Z.front(), L.Z.back() - z});
        c.reach2 = edge > w ? grad * grad / (1 + grad * grad) * (1 + 1e-9) : 1.0;
        if (hmin <= hmax) {
            /* the top's band: |y - hc| < w sqrt(1 + L^2) (Lipschitz) and within
             * the cells' heights +- w; a part in a million of slack for rounding */
            double reach = w * std::sqrt(1 + grad * grad) * (1 + 1e-6) + 1e-6 * h;
            c.top_lo = std::max(c.hc - reach, hmin - w);
            c.top_hi = std::min(c.hc + reach, hmax + w);
        }
        int bot_lo = (int)std::floor((S.bottom - w) / h), bot_hi = (int)std::ceil((S.bottom + w) / h);
        int top_lo = bot_lo, top_hi = bot_hi;
        if (c.top_lo <= c.top_hi) {
            top_lo = (int)std::floor(c.top_lo / h);
            top_hi = (int)std::ceil(c.top_hi / h);
        }
        if (c.sr > -w || top_lo <= bot_hi + 1) {
            /* a wall column (every height between is within the band of the
             * wall), or top and bottom bands meet: one range */
            c.nranges = 1;
            c.lo[0] = std::min(bot_lo, top_lo);
            c.hi[0] = std::max(bot_hi, top_hi);
        } else {
            c.nranges = 2;
            c.lo[0] = bot_lo;
            c.hi[0] = bot_hi;
            c.lo[1] = top_lo;
            c.hi[1] = top_hi;
        }
    }

    /* The triangles within w of column c horizontally, nearest first (ties
     * by cell and half: a total order, so the same for every run). */
    void triangles(const Column &c, Scratch &sc) const {
        sc.tris.clear();
        sc.order.clear();
        /* no voxel's best exceeds w^2, so no triangle farther than
         * w^2 reach2 horizontally is ever looked at */
        const double limit = w2 * c.reach2, r = std::sqrt(limit);
        const int i0 = L.cell_x(c.x - r), i1 = L.cell_x(c.x + r), j0 = L.cell_z(c.z - r), j1 = L.cell_z(c.z + r);
        for (int j = j0; j <= j1; j++) {
            const double z0 = L.Z[(size_t)j], z1 = L.Z[(size_t)j + 1];
            for (int i = i0; i <= i1; i++) {
                const double x0 = L.X[(size_t)i], x1 = L.X[(size_t)i + 1];
                const double dx = std::max({x0 - c.x, c.x - x1, 0.0}), dz = std::max({z0 - c.z, c.z - z1, 0.0});
                if (!(dx * dx + dz * dz < limit)) continue;
                const size_t ci = L.cell(i, j);
                const double p00[3] = {x0, L.H[L.node(i, j)], z0}, p10[3] = {x1, L.H[L.node(i + 1, j)], z0};
                const double p01[3] = {x0, L.H[L.node(i, j + 1)], z1}, p11[3] = {x1, L.H[L.node(i + 1, j + 1)], z1};
                /* the two halves: corners and the diagonal (u0, v0)-(u1, v1) */
                const double *t[2][3];
                double u0, v0, u1, v1;
                if (L.diag[ci] == 0) {
                    t[0][0] = p00; t[0][1] = p10; t[0][2] = p01;
                    t[1][0] = p10; t[1][1] = p11; t[1][2] = p01;
                    u0 = x1; v0 = z0; u1 = x0; v1 = z1;
                } else {
                    t[0][0] = p00; t[0][1] = p10; t[0][2] = p11;
                    t[1][0] = p00; t[1][1] = p11; t[1][2] = p01;
                    u0 = x0; v0 = z0; u1 = x1; v1 = z1;
                }
                for (int half = 0; half < 2; half++) {
                    /* the corner off the diagonal tells the half's side */
                    const double *k = L.diag[ci] == 0 ? (half == 0 ? p00 : p11) : (half == 0 ? p10 : p01);
                    double hd2 = half_cell_dist2(c.x, c.z, x0, x1, z0, z1, u0, v0, u1, v1, k[0], k[2]);
                    if (!(hd2 < limit)) continue;
                    Tri tri;
                    tri.set(c.x, c.z, t[half][0], t[half][1], t[half][2]);
                    tri.hd2 = hd2;
                    tri.key = (uint32_t)(2 * ci + (size_t)half);
                    sc.order.push_back((uint32_t)sc.tris.size());
                    sc.tris.push_back(tri);
                }
            }
        }
        const std::vector<Tri> &T = sc.tris;
        std::sort(sc.order.begin(), sc.order.end(), [&T](uint32_t a, uint32_t b) {
            return T[a].hd2 < T[b].hd2 || (T[a].hd2 == T[b].hd2 && T[a].key < T[b].key);
        });
    }

    /* The solid's signed distance at height y of column c (metres, not
     * clamped); sc holds the column's triangles. */
    double value(const Column &c, const Scratch &sc, double y) const {
        const double w = S.w;
        double u = y - c.hc;
        double top;
        if (y < c.top_lo || y > c.top_hi) {
            top = u < 0 ? -w : w;
        } else {
            /* the point straight above or below is on the surface: an upper
             * bound; only triangles within reach of the best so far
             * horizontally (and by their height range) can improve it */
            double best = std::min(c.off2 + u * u, w2);
            for (uint32_t k : sc.order) {
                const Tri &t = sc.tris[k];
                if (t.hd2 >= best * c.reach2) break;
                const double gap = std::max({t.lo - y, y - t.hi, 0.0});
                if (t.hd2 + gap * gap >= best) continue;
                best = std::min(best, t.dist2(y));
            }
            top = (u < 0 ? -1.0 : 1.0) * std::sqrt(best);
        }
        /* the prism R x [bottom, oo): orthogonal factors */
        double qy = S.bottom - y;
        double prism;
        if (c.sr > 0 || qy > 0) {
            const double a = std::max(c.sr, 0.0), b = std::max(qy, 0.0);
            prism = std::sqrt(a * a + b * b);
        } else {
            prism = std::max(c.sr, qy);
        }
        return std::max(top, prism);
    }

    /* The sign of a voxel outside every computed range (its |value| >= w). */
    bool inside(const Column &c, double y) const { return c.sr < 0 && y > S.bottom && y < c.hc; }

    /* Computes the leaves of leaf column (lx, lz) into `out`: the columns'
     * ranges first, then the leaf levels any of them reaches, then column by
     * column every voxel of those leaves. Leaves with no active voxel are left
     * out (the flood fill gives their region its sign). */
    void build(Scratch &sc, int lx, int lz, std::vector<std::unique_ptr<Leaf>> &out) const {
        sc.levels.clear();
        for (int a = 0; a < 8; a++)
            for (int b = 0; b < 8; b++) {
                Column &c = sc.col[a * 8 + b];
                column(c, (double)(8 * lx + a) * S.h, (double)(8 * lz + b) * S.h);
                for (int r = 0; r < c.nranges; r++)
                    for (int l = floor_div8(c.lo[r]); l <= floor_div8(c.hi[r]); l++) sc.levels.push_back(l);
            }
        std::sort(sc.levels.begin(), sc.levels.end());
        sc.levels.erase(std::unique(sc.levels.begin(), sc.levels.end()), sc.levels.end());
        const float w = S.w;
        const size_t nl = sc.levels.size();
        sc.leaves.clear();
        sc.on.assign(nl, 0);
        for (size_t n = 0; n < nl; n++) /* every value +w, inactive: outside */
            sc.leaves.emplace_back(new Leaf(Coord(8 * lx, 8 * sc.levels[n], 8 * lz), w, false));
        for (int a = 0; a < 8; a++)
            for (int b = 0; b < 8; b++) {
                const Column &c = sc.col[a * 8 + b];
                if (c.nranges == 0) continue;
                if (c.top_lo <= c.top_hi) triangles(c, sc);
                for (size_t n = 0; n < nl; n++) {
                    Leaf &leaf = *sc.leaves[n];
                    float *buf = leaf.buffer().data();
                    for (int k = 0; k < 8; k++) {
                        const int iy = 8 * sc.levels[n] + k;
                        const double y = (double)iy * S.h;
                        /* LeafNode::coordToOffset: x major, then y, then z */
                        const openvdb::Index off = (openvdb::Index)((a << 6) | (k << 3) | b);
                        bool computed = false;
                        for (int r = 0; r < c.nranges; r++) computed |= iy >= c.lo[r] && iy <= c.hi[r];
                        if (!computed) {
                            if (inside(c, y)) buf[off] = -w;
                            continue;
                        }
                        const double d = value(c, sc, y);
                        const float v = (float)d;
                        /* meshToLevelSet's band (MeshToVolume.h): voxels whose
                         * distance is strictly inside (-w, w) are active, the
                         * others +-w inactive */
                        if (v < 0 ? !(v > -w) : !(v < w)) {
                            buf[off] = v < 0 ? -w : w;
                        } else {
                            /* minus 1e-7 m, as meshToLevelSet's last pass leaves
                             * every value (its OffsetValues by offset -
                             * Tolerance::epsilon()): a voxel centre on the
                             * surface (walls at whole voxels are common) is
                             * inside the closed solid, and to_mesh puts the
                             * corners where from_mesh's mesh has them */
                            buf[off] = (float)(d - 1e-7);
                            leaf.setActiveState(off, true);
                            sc.on[n]++;
                        }
                    }
                }
            }
        for (size_t n = 0; n < nl; n++)
            if (sc.on[n] > 0) out.push_back(std::move(sc.leaves[n]));
        sc.leaves.clear();
    }
};

/* The plan before allocating: leaf columns that hold any band, leaves and
 * an upper bound of the active voxels, from the cells' height ranges over
 * each leaf column's footprint grown by w (cheap: no distances). */
struct Estimate {
    std::vector<std::pair<int, int>> leaf_columns;
    double leaves = 0, voxels = 0, internal_nodes = 0;
};

strata_status estimate(strata_context *ctx, const char *what, const Lattice &L, const Solid &S, Estimate &E) {
    const double h = S.h, w = S.w;
    const int lx0 = floor_div8((int)std::floor((S.rx0 - w) / h)), lx1 = floor_div8((int)std::ceil((S.rx1 + w) / h));
    const int lz0 = floor_div8((int)std::floor((S.rz0 - w) / h)), lz1 = floor_div8((int)std::ceil((S.rz1 + w) / h));
    const int bot_lo = (int)std::floor((S.bottom - w) / h), bot_hi = (int)std::ceil((S.bottom + w) / h);
    std::vector<std::pair<int, int>> level_spans; /* per leaf column: its lowest and highest leaf level */
    for (int lz = lz0; lz <= lz1; lz++) {
        strata_status s = strata_check_stop(ctx, what); /* a row of leaf columns: well under a second */
        if (s != STRATA_OK) return s;
        for (int lx = lx0; lx <= lx1; lx++) {
            double x0 = 8.0 * lx * h, x1 = (8.0 * lx + 7) * h, z0 = 8.0 * lz * h, z1 = (8.0 * lz + 7) * h;
            /* the columns' rect distances: the footprint's nearest and farthest */
            double near = INFINITY, far = -INFINITY;
            int walls = 0;
            for (int a = 0; a < 8; a++)
                for (int b = 0; b < 8; b++) {
                    double sr = rect_sdf(S, x0 + a * h, z0 + b * h);
                    near = std::min(near, sr);
                    far = std::max(far, sr);
                    walls += sr > -w && sr < w;
                }
            if (!(near < w)) continue;
            double hmin = INFINITY, hmax = -INFINITY;
            for (int j = L.cell_z(z0 - w); j <= L.cell_z(z1 + w); j++)
                for (int i = L.cell_x(x0 - w); i <= L.cell_x(x1 + w); i++) {
                    hmin = std::min(hmin, (double)L.cmin[L.cell(i, j)]);
                    hmax = std::max(hmax, (double)L.cmax[L.cell(i, j)]);
                }
            int top_lo = (int)std::floor((hmin - w) / h), top_hi = (int)std::ceil((hmax + w) / h);
            double layers = (double)(top_hi - top_lo + 1) + (double)(bot_hi - bot_lo + 1);
            double full = (double)(std::max(top_hi, bot_hi) - std::min(top_lo, bot_lo) + 1);
            E.voxels += (64.0 - walls) * std::min(layers, full) + walls * full;
            int l0 = floor_div8(std::min(top_lo, bot_lo)), l1 = floor_div8(std::max(top_hi, bot_hi));
            int b1 = floor_div8(bot_hi), t0 = floor_div8(top_lo);
            if (far > -w || t0 <= b1 + 1) E.leaves += l1 - l0 + 1;
            else E.leaves += (b1 - floor_div8(bot_lo) + 1) + (l1 - t0 + 1);
            E.leaf_columns.emplace_back(lx, lz);
            level_spans.emplace_back(l0, l1);
        }
    }
    /* internal nodes: per 16 x 16 block of leaf columns, the union of their
     * leaf level spans in steps of 16 (an upper bound: top and bottom apart) */
    std::vector<std::pair<long long, std::pair<int, int>>> blocks;
    blocks.reserve(E.leaf_columns.size());
    for (size_t k = 0; k < E.leaf_columns.size(); k++) {
        long long key = ((long long)(E.leaf_columns[k].second >> 4) << 32) ^ (unsigned)(E.leaf_columns[k].first >> 4);
        blocks.push_back({key, level_spans[k]});
    }
    std::sort(blocks.begin(), blocks.end());
    for (size_t k = 0; k < blocks.size();) {
        size_t e = k;
        int lo = blocks[k].second.first, hi = blocks[k].second.second;
        while (e < blocks.size() && blocks[e].first == blocks[k].first) {
            lo = std::min(lo, blocks[e].second.first);
            hi = std::max(hi, blocks[e].second.second);
            e++;
        }
        E.internal_nodes += (hi >> 4) - (lo >> 4) + 1;
        k = e;
    }
    return STRATA_OK;
}

/* Bytes of the result and of the build: each leaf is its node plus a 2 KiB
 * value buffer (LeafBuffer allocates it apart) and the allocator's overhead;
 * each 16^3 internal node ~34 KiB (4096 8-byte table entries and masks, as
 * vdb.cpp's estimate), each 32^3 node above them ~264 KiB (one per 32 x 32 x
 * 32 internal nodes at most, and at least one per root tile in use); the
 * lattice tables, per-thread scratch and 8 MiB for TBB and the allocator. */
double estimate_bytes(const Lattice &L, const Estimate &E) {
    const double leaf = (double)sizeof(Leaf) + 2048.0 + 64.0;
    const double upper = std::ceil(E.internal_nodes / 64.0) + 8;
    const double slots = (double)E.leaf_columns.size() * (sizeof(std::vector<std::unique_ptr<Leaf>>) + 16);
    return E.leaves * leaf + E.internal_nodes * 34.0 * 1024 + upper * 264.0 * 1024 + slots + 8.0 * 1024 * 1024;
}

double lattice_bytes(size_t nodes, size_t cells) {
    /* X, Z are small; H, node_of, owner: 12 B per node; diag, missing, count,
     * cmin, cmax, cgrad: 15 B per cell */
    return (double)nodes * 12.0 + (double)cells * 15.0;
}

struct Request {
    double voxel, band, depth, bottom;
    bool has_bottom, has_min, has_max;
    double min[2], max[2];
};

strata_status check_request(strata_context *ctx, const char *what, const strata_heightfield_opts *o, Request &r) {
    if (!o) return strata_fail(ctx, STRATA_ERR_INVALID, "%s: options are NULL (voxel size required)", what);
    if (!std::isfinite(o->voxel_size) || !(o->voxel_size > 0))
        return strata_fail(ctx, STRATA_ERR_INVALID, "%s: voxel size must be a finite number of metres > 0, got %g",
                           what, o->voxel_size);
    r.voxel = o->voxel_size;
    r.band = o->band == 0 ? kDefaultBand : o->band;
    if (!std::isfinite(r.band) || r.band < 1 || r.band > 1000)
        return strata_fail(ctx, STRATA_ERR_INVALID, "%s: band must be a half-width from 1 to 1000 voxels, got %g",
                           what, o->band);
    r.has_bottom = o->has_bottom != 0;
    if (r.has_bottom && o->depth != 0)
        return strata_fail(ctx, STRATA_ERR_INVALID,
                           "%s: give depth (metres below the lowest point) or bottom (an absolute y), not both", what);
    r.depth = o->depth == 0 ? kDefaultDepth : o->depth;
    if (!std::isfinite(r.depth) || !(r.depth > 0))
        return strata_fail(ctx, STRATA_ERR_INVALID, "%s: depth must be a finite number of metres > 0, got %g", what,
                           o->depth);
    r.bottom = o->bottom;
    if (r.has_bottom && !std::isfinite(r.bottom))
        return strata_fail(ctx, STRATA_ERR_INVALID, "%s: bottom must be a finite y, got %g", what, r.bottom);
    r.has_min = o->has_min != 0;
    r.has_max = o->has_max != 0;
    for (int k = 0; k < 2; k++) {
        r.min[k] = o->min[k];
        r.max[k] = o->max[k];
        if ((r.has_min && !std::isfinite(r.min[k])) || (r.has_max && !std::isfinite(r.max[k])))
            return strata_fail(ctx, STRATA_ERR_INVALID, "%s: the rectangle's corners must be finite", what);
    }
    if (r.has_min && r.has_max && !(r.min[0] < r.max[0] && r.min[1] < r.max[1]))
        return strata_fail(ctx, STRATA_ERR_INVALID,
                           "%s: the rectangle is empty: min {%g, %g} must be below max {%g, %g} on both axes", what,
                           r.min[0], r.min[1], r.max[0], r.max[1]);
    return STRATA_OK;
}

/* The rectangle clipped to the grid, the bottom, the band. */
strata_status make_solid(strata_context *ctx, const char *what, const Lattice &L, const Request &r, Solid &S) {
    const double gx0 = L.X.front(), gx1 = L.X.back(), gz0 = L.Z.front(), gz1 = L.Z.back();
    double ax0 = r.has_min ? r.min[0] : gx0, az0 = r.has_min ? r.min[1] : gz0;
    double ax1 = r.has_max ? r.max[0] : gx1, az1 = r.has_max ? r.max[1] : gz1;
    S.rx0 = std::max(ax0, gx0);
    S.rx1 = std::min(ax1, gx1);
    S.rz0 = std::max(az0, gz0);
    S.rz1 = std::min(az1, gz1);
    /* An edge within 1e-5 cell of a grid line is on it: a rectangle given on
     * grid lines (min = {-12, -8}) then has the walls of the cropped grid,
     * whose float coordinates may be an ulp or two off the decimal value. */
    auto snap = [](double v, const std::vector<double> &V, double x0, double dv) {
        long i = std::lround((v - x0) / dv);
        if (i >= 0 && i < (long)V.size() && std::fabs(v - V[(size_t)i]) <= kColumnTolerance * dv) return V[(size_t)i];
        return v;
    };
    S.rx0 = snap(S.rx0, L.X, L.x0, L.dx);
    S.rx1 = snap(S.rx1, L.X, L.x0, L.dx);
    S.rz0 = snap(S.rz0, L.Z, L.z0, L.dz);
    S.rz1 = snap(S.rz1, L.Z, L.z0, L.dz);
    if (!(S.rx0 < S.rx1 && S.rz0 < S.rz1))
        return strata_fail(ctx, STRATA_ERR_INVALID,
                           "%s: the rectangle x %g to %g, z %g to %g does not overlap the grid "
                           "(x %g to %g, z %g to %g)",
                           what, ax0, ax1, az0, az1, gx0, gx1, gz0, gz1);
    S.h = r.voxel;
    S.w = (float)r.band * (float)r.voxel;
    S.lowest = lowest_inside(L, S);
    S.highest = -INFINITY;
    for (int j = L.cell_z(S.rz0); j <= L.cell_z(S.rz1); j++)
        for (int i = L.cell_x(S.rx0); i <= L.cell_x(S.rx1); i++)
            S.highest = std::max(S.highest, (double)L.cmax[L.cell(i, j)]);
    if (r.has_bottom) {
        if (!(r.bottom < S.lowest))
            return strata_fail(ctx, STRATA_ERR_INVALID,
                               "%s: bottom y = %g m is not below the lowest ground inside the rectangle (%g m)", what,
                               r.bottom, S.lowest);
        S.bottom = r.bottom;
    } else {
        S.bottom = S.lowest - r.depth;
    }
    double extent = std::max({S.rx1 - S.rx0, S.rz1 - S.rz0, S.highest - S.bottom});
    if (r.voxel > extent)
        return strata_fail(ctx, STRATA_ERR_INVALID,
                           "%s: voxel size %g m is larger than the solid's largest extent (%g m)",
                           what, r.voxel, extent);
    double span = std::max({std::fabs(S.rx0), std::fabs(S.rx1), std::fabs(S.rz0), std::fabs(S.rz1),
                            std::fabs(S.bottom), std::fabs(S.highest)});
    if (span / r.voxel + r.band + 16 > 1.0e9)
        return strata_fail(ctx, STRATA_ERR_LIMIT,
                           "%s: voxel size %g m is too small for coordinates up to %g m (index space overflow)", what,
                           r.voxel, span);
    return STRATA_OK;
}

} // namespace

extern "C" {

strata_status strata_volume_from_heightfield(strata_context *ctx, const strata_geo *ground,
                                             const strata_heightfield_opts *o, strata_volume **out) {
    const char *what = "volume.from_heightfield";
    if (out) *out = nullptr;
    return guarded(ctx, what, [&]() -> strata_status {
        if (!out) return strata_fail(ctx, STRATA_ERR_INVALID, "%s: out is NULL", what);
        Request req;
        strata_status s = check_request(ctx, what, o, req);
        if (s != STRATA_OK) return s;
        if (ground && ground->kind == STRATA_MESH) {
            char who[96];
            snprintf(who, sizeof who, "%s: the grid's tables (%zu points)", what, ground->npoints);
            s = strata_check_memory(ctx, who, lattice_bytes(ground->npoints, ground->nfaces / 2), nullptr);
            if (s != STRATA_OK) return s;
        }
        Lattice L;
        s = find_lattice(ctx, what, ground, L);
        if (s != STRATA_OK) return s;
        Solid S;
        s = make_solid(ctx, what, L, req, S);
        if (s != STRATA_OK) return s;

        /* Refused with the estimate, what is in use and the cap, and a voxel
         * size that would fit: leaves and voxels scale as 1 / voxel^2 at a
         * fixed band in voxels (a band of fixed voxels over a fixed area). */
        auto refuse = [&](double voxels, double leaves, double bytes, const char *bound) {
            double room = (double)strata_context_memory_cap(ctx) - (double)strata_memory_in_use();
            char who[192], hint[96];
            snprintf(who, sizeof who, "%s: voxel size %g m (%s %.3g active voxels in %.3g leaves)", what, S.h, bound,
                     voxels, leaves);
            if (room > 0)
                snprintf(hint, sizeof hint, "a voxel size of about %.3g m would fit",
                         S.h * std::sqrt(bytes / room) * 1.05);
            else
                snprintf(hint, sizeof hint, "use a larger voxel size");
            return strata_check_memory(ctx, who, bytes, hint);
        };
        /* First a bound that costs nothing: every leaf column over the
         * rectangle holds at least one leaf of the top's band (the plan
         * below visits every leaf column, so it must not run for a voxel
         * size absurdly small for the grid). */
        {
            const double cols = std::floor((S.rx1 - S.rx0) / (8 * S.h)) * std::floor((S.rz1 - S.rz0) / (8 * S.h));
            const double least = cols * ((double)sizeof(Leaf) + 2048.0);
            if (!strata_memory_fits(ctx, least)) return refuse(cols * 64.0 * 2 * req.band, cols, least, "at least");
        }
        Estimate E;
        s = estimate(ctx, what, L, S, E);
        if (s != STRATA_OK) return s;
        double bytes = estimate_bytes(L, E);
        if (!strata_memory_fits(ctx, bytes)) return refuse(E.voxels, E.leaves, bytes, "an estimated");
        s = strata_progress(ctx, what, 0.0);
        if (s != STRATA_OK) return s;

        ProgressInterrupter interrupter(ctx, what);
        const size_t ncols = E.leaf_columns.size();
        std::vector<std::vector<std::unique_ptr<Leaf>>> slots(ncols);
        std::atomic<size_t> done{0};
        Builder B{L, S, (double)S.w * (double)S.w};
        strata_volume *v = nullptr;
        bool empty_inside = false;
        in_arena(strata_context_threads(ctx), [&] {
            tbb::parallel_for(tbb::blocked_range<size_t>(0, ncols), [&](const tbb::blocked_range<size_t> &range) {
                Scratch sc;
                for (size_t k = range.begin(); k < range.end(); k++) {
                    /* a leaf column is ~0.1 ms of work: poll each */
                    int pct = (int)(90.0 * (double)done.load(std::memory_order_relaxed) / (double)ncols);
                    if (interrupter.wasInterrupted(pct)) return;
                    B.build(sc, E.leaf_columns[k].first, E.leaf_columns[k].second, slots[k]);
                    done.fetch_add(1, std::memory_order_relaxed);
                }
            });
            if (interrupter.wasInterrupted(90)) return;
            FloatGrid::Ptr grid = FloatGrid::create(S.w);
            grid->setTransform(openvdb::math::Transform::createLinearTransform(S.h));
            grid->setGridClass(openvdb::GRID_LEVEL_SET);
            grid->setName(kGridName);
            FloatTree &tree = grid->tree();
            /* in slot order: the tree is a function of the leaves alone */
            for (auto &slot : slots) {
                for (auto &leaf : slot) tree.addLeaf(leaf.release());
                std::vector<std::unique_ptr<Leaf>>().swap(slot);
            }
            /* The leaves carry their own signs; the tiles between them (the
             * solid's inside between the top and bottom bands) get -w from
             * the scanline fill above the leaf level (minLevel 1), as
             * meshToLevelSet's signedFloodFillWithValues gives them. */
            openvdb::tools::signedFloodFill(tree, true, 1, 1);
            if (interrupter.wasInterrupted(95)) return;
            openvdb::tools::pruneLevelSet(tree);
            v = new_volume(grid, req.band);
            bool neg = false;
            for (auto it = grid->cbeginValueOn(); it && !neg; ++it) neg = *it < 0;
            empty_inside = !neg;
        });
        if (!interrupter.stop.load() && v && (v->voxels == 0 || empty_inside)) {
            strata_volume_release(v);
            return strata_fail(ctx, STRATA_ERR_INVALID,
                               "%s: no voxel lies inside the solid at voxel size %g m (the rectangle or the depth "
                               "is thinner than a voxel?)",
                               what, S.h);
        }
        return finish_volume(ctx, what, interrupter.stop.load(), v, out);
    });
}

strata_status strata_volume_from_mesh_unrenormalised(strata_context *ctx, const strata_geo *mesh, double voxel,
                                                   double band, strata_volume **out) {
    const char *what = "volume.from_mesh_unrenormalised";
    if (out) *out = nullptr;
    return guarded(ctx, what, [&]() -> strata_status {
        if (!out || !mesh) return strata_fail(ctx, STRATA_ERR_INVALID, "%s: mesh or out is NULL", what);
        strata_volume_opts vo = {voxel, band, 0, STRATA_FILL_CLOSED, 0};
        double voxels = 0, bytes = 0;
        strata_status s = strata_volume_estimate(ctx, mesh, &vo, &voxels, &bytes);
        if (s != STRATA_OK) return s;
        s = strata_check_memory(ctx, what, bytes, nullptr);
        if (s != STRATA_OK) return s;
        strata_geo *tri = nullptr;
        s = strata_geo_triangulate(ctx, mesh, &tri);
        if (s != STRATA_OK) return s;
        std::unique_ptr<strata_geo, void (*)(strata_geo *)> guard(tri, strata_geo_release);
        const float *P = strata_geo_P(tri);
        const uint32_t *cp = strata_geo_corners(tri);
        const double b = band == 0 ? kDefaultBand : band;
        auto xf = openvdb::math::Transform::createLinearTransform(voxel);
        /* the adapter wants index-space points (as meshToLevelSet makes them) */
        std::vector<openvdb::Vec3s> points(tri->npoints);
        for (size_t i = 0; i < tri->npoints; i++) {
            openvdb::Vec3d q = xf->worldToIndex(openvdb::Vec3d(P[3 * i], P[3 * i + 1], P[3 * i + 2]));
            points[i] = openvdb::Vec3s((float)q[0], (float)q[1], (float)q[2]);
        }
        std::vector<openvdb::Vec3I> tris(tri->nfaces);
        for (size_t f = 0; f < tri->nfaces; f++) tris[f] = openvdb::Vec3I(cp[3 * f], cp[3 * f + 1], cp[3 * f + 2]);
        guard.reset();
        ProgressInterrupter interrupter(ctx, what);
        strata_volume *v = nullptr;
        in_arena(strata_context_threads(ctx), [&] {
            openvdb::tools::QuadAndTriangleDataAdapter<openvdb::Vec3s, openvdb::Vec3I> adapter(points, tris);
            FloatGrid::Ptr grid = openvdb::tools::meshToVolume<FloatGrid>(
                interrupter, adapter, *xf, (float)b, (float)b, openvdb::tools::DISABLE_RENORMALIZATION);
            if (interrupter.wasInterrupted() || !grid) return;
            grid->setGridClass(openvdb::GRID_LEVEL_SET);
            grid->setName(kGridName);
            v = new_volume(grid, b);
        });
        return finish_volume(ctx, what, interrupter.stop.load(), v, out);
    });
}

strata_status strata_volume_compare(strata_context *ctx, const strata_volume *a, const strata_volume *b,
                                    const strata_volume_compare_opts *o, strata_volume_comparison *out) {
    const char *what = "volume.compare";
    return guarded(ctx, what, [&]() -> strata_status {
        if (!a || !b || !out) return strata_fail(ctx, STRATA_ERR_INVALID, "%s: volume or result missing", what);
        if (a->voxel_size != b->voxel_size)
            return strata_fail(ctx, STRATA_ERR_INVALID, "%s: voxel sizes differ (%g and %g m)", what, a->voxel_size,
                               b->voxel_size);
        std::memset(out, 0, sizeof *out);
        const double near = o && o->near > 0 ? o->near : INFINITY;
        const bool absolute = o && o->absolute;
        double lo[3] = {-INFINITY, -INFINITY, -INFINITY}, hi[3] = {INFINITY, INFINITY, INFINITY};
        if (o && o->has_box)
            for (int k = 0; k < 3; k++) { lo[k] = o->min[k]; hi[k] = o->max[k]; }
        const double h = a->voxel_size;
        auto in_box = [&](const Coord &c) {
            return c.x() * h >= lo[0] && c.x() * h <= hi[0] && c.y() * h >= lo[1] && c.y() * h <= hi[1] &&
                   c.z() * h >= lo[2] && c.z() * h <= hi[2];
        };
        struct Part {
            uint64_t both = 0, compared = 0, only = 0, sign = 0;
            double max = 0, sum = 0;
        };
        /* per leaf, summed in leaf order: the same figures for any thread count */
        auto scan = [&](const FloatGrid &g, const FloatGrid &other, bool first, std::vector<Part> &parts) {
            openvdb::tree::LeafManager<const FloatTree> leaves(g.tree());
            parts.assign(leaves.leafCount(), Part());
            const tbb::blocked_range<size_t> all(0, leaves.leafCount());
            tbb::parallel_for(all, [&](const tbb::blocked_range<size_t> &r) {
                if (strata_stop_requested()) return; /* reported by strata_check_stop below */
                FloatGrid::ConstAccessor acc = other.getConstAccessor();
                for (size_t n = r.begin(); n < r.end(); n++) {
                    Part &p = parts[n];
                    for (auto it = leaves.leaf(n).cbeginValueOn(); it; ++it) {
                        const Coord c = it.getCoord();
                        if (!in_box(c)) continue;
                        float ov;
                        bool on = acc.probeValue(c, ov);
                        if (!on) {
                            p.only++;
                            if ((*it < 0) != (ov < 0)) p.sign++;
                            continue;
                        }
                        if (!first) continue;
                        p.both++;
                        if ((*it < 0) != (ov < 0)) p.sign++;
                        if (!(std::fabs(ov) < near)) continue; /* near the reference's surface */
                        double d = absolute ? std::fabs(std::fabs((double)*it) - std::fabs((double)ov))
                                            : std::fabs((double)*it - (double)ov);
                        p.compared++;
                        p.max = std::max(p.max, d);
                        p.sum += d;
                    }
                }
            });
        };
        std::vector<Part> pa, pb;
        in_arena(strata_context_threads(ctx), [&] {
            scan(*a->grid, *b->grid, true, pa);
            scan(*b->grid, *a->grid, false, pb);
        });
        double sum = 0;
        for (const Part &p : pa) {
            out->both += p.both;
            out->compared += p.compared;
            out->only_a += p.only;
            out->sign_differs += p.sign;
            out->max_difference = std::max(out->max_difference, p.max);
            sum += p.sum;
        }
        for (const Part &p : pb) {
            out->only_b += p.only;
            out->sign_differs += p.sign;
        }
        out->mean_difference = out->compared ? sum / (double)out->compared : 0;
        return strata_check_stop(ctx, what);
    });
}

} // extern "C"
