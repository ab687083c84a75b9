/*
 * strata volumes: the C ABI of runtime/bridge/vdb.h on top of OpenVDB 10
 * (Museth, "VDB: High-Resolution Sparse Volumes with Dynamic Topology",
 * ACM TOG 32(3), 2013).
 *
 *  - mesh -> level set: openvdb::tools::meshToLevelSet (closest-primitive
 *    voxelisation of the narrow band + sign by flood fill, MeshToVolume.h);
 *  - level set -> mesh: openvdb::tools::volumeToMesh (dual contouring style,
 *    one point per surface voxel, VolumeToMesh.h); quads split here;
 *  - files: openvdb::io::File, written to a temporary name and renamed.
 *
 * This is the only C++ file that includes OpenVDB (its headers are heavy).
 * Every entry point runs its body inside guarded(): every exception becomes a
 * status + message in the context, none crosses the C ABI (STYLE.md, "LOVE").
 * Every call that may run TBB work runs it inside the thread pool's arena for
 * strata_context_threads(ctx) (in_arena, core/pool.hpp), the arena
 * strata_parallel_for uses too, so OpenVDB never uses more threads than the
 * context allows, and concurrent calls from contexts with different thread
 * counts do not fight over one process-wide setting.
 */
#include "bridge/vdb.h"
#include "bridge/vdb_internal.hpp"
#include "geo/winding.h"

#include <openvdb/openvdb.h>
#include <openvdb/io/File.h>
#include <openvdb/tools/ChangeBackground.h>
#include <openvdb/tools/MeshToVolume.h>
#include <openvdb/tools/Morphology.h>
#include <openvdb/tools/SignedFloodFill.h>
#include <openvdb/tree/LeafManager.h>
#include <openvdb/tools/VolumeToMesh.h>
#include <openvdb/tools/ValueTransformer.h>
#include <openvdb/util/NullInterrupter.h>
#include <tbb/blocked_range.h>
#include <tbb/parallel_for.h>
#include <tbb/task_arena.h>

#include <atomic>
#include <cctype>
#include <cerrno>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <limits>
#include <memory>
#include <mutex>
#include <new>
#include <string>
#include <thread>
#include <vector>

#include <unistd.h>


using namespace strata_vdb;

namespace {

using openvdb::FloatGrid;
using openvdb::Vec3I;
using openvdb::Vec3s;
using openvdb::Vec4I;

constexpr double kDefaultBand = 3.0;
/* Grid metadata holding the band half-width (voxels), so a loaded volume
 * reports the same band as the one saved. */
const char *const kBandMeta = "strata_band";
const char *const kGridName = "surface";

/* ---- mesh checks and the memory estimate ---- */

struct MeshInfo {
    double bmin[3], bmax[3];
    double max_extent;
    double area;                 /* m^2, sum of (fan-triangulated) face areas */
};

struct VolumeParams {
    double voxel;   /* m */
    double band;    /* half-width, voxels */
    double pad;     /* m, < 0 means "band * voxel" */
    strata_volume_fill fill;
    double half_thickness; /* m; the shell fill's band reaches this much further out */
};

strata_status check_mesh(strata_context *ctx, const char *what, const strata_geo *mesh, MeshInfo *info) {
    if (!mesh) return strata_fail(ctx, STRATA_ERR_INVALID, "%s: mesh is NULL", what);
    if (mesh->kind != STRATA_MESH)
        return strata_fail(ctx, STRATA_ERR_INVALID, "%s: geometry is not a mesh (kind %d)", what, (int)mesh->kind);
    if (mesh->nfaces == 0 || !strata_geo_face_start(mesh) || !strata_geo_corners(mesh))
        return strata_fail(ctx, STRATA_ERR_INVALID, "%s: mesh has no faces", what);
    const float *P = strata_geo_P(mesh);
    if (!P || mesh->npoints == 0) return strata_fail(ctx, STRATA_ERR_INVALID, "%s: mesh has no points", what);
    if (strata_geo_has_nonfinite(mesh, 0))
        return strata_fail(ctx, STRATA_ERR_INVALID, "%s: mesh has NaN or infinite point positions", what);
    float mn[3], mx[3];
    strata_geo_bounds(mesh, mn, mx);
    info->max_extent = 0;
    for (int j = 0; j < 3; j++) {
        info->bmin[j] = mn[j];
        info->bmax[j] = mx[j];
        info->max_extent = std::max(info->max_extent, (double)mx[j] - (double)mn[j]);
    }
    const uint32_t *fs = strata_geo_face_start(mesh), *cp = strata_geo_corners(mesh);
    double area = 0;
    for (size_t f = 0; f < mesh->nfaces; f++) {
        const float *a = P + 3 * (size_t)cp[fs[f]];
        for (uint32_t k = fs[f] + 1; k + 1 < fs[f + 1]; k++) {
            const float *b = P + 3 * (size_t)cp[k], *c = P + 3 * (size_t)cp[k + 1];
            double u[3], v[3];
            for (int j = 0; j < 3; j++) { u[j] = (double)b[j] - a[j]; v[j] = (double)c[j] - a[j]; }
            double n0 = u[1] * v[2] - u[2] * v[1], n1 = u[2] * v[0] - u[0] * v[2], n2 = u[0] * v[1] - u[1] * v[0];
            area += 0.5 * std::sqrt(n0 * n0 + n1 * n1 + n2 * n2);
        }
    }
    info->area = area;
    /* Zero-area faces (repeated or collinear points) have no surface: every
     * fill would give an empty volume without saying why. */
    if (!(area > 1e-12 * info->max_extent * info->max_extent))
        return strata_fail(ctx, STRATA_ERR_INVALID,
                           "%s: the mesh has zero area: all of its %zu faces are degenerate (repeated or collinear "
                           "points), so there is no surface to make a volume of",
                           what, mesh->nfaces);
    return STRATA_OK;
}

strata_status check_opts(strata_context *ctx, const char *what, const strata_volume_opts *o,
                         const MeshInfo &info, VolumeParams *p) {
    if (!o) return strata_fail(ctx, STRATA_ERR_INVALID, "%s: options are NULL (voxel size required)", what);
    if (!std::isfinite(o->voxel_size))
        return strata_fail(ctx, STRATA_ERR_INVALID, "%s: voxel size must be a finite number of metres, got %g",
                           what, o->voxel_size);
    if (!(o->voxel_size > 0))
        return strata_fail(ctx, STRATA_ERR_INVALID, "%s: voxel size must be > 0 m, got %g", what, o->voxel_size);
    if (o->voxel_size > info.max_extent)
        return strata_fail(ctx, STRATA_ERR_INVALID,
                           "%s: voxel size %g m is larger than the mesh's largest extent (%g m)", what,
                           o->voxel_size, info.max_extent);
    double band = o->band == 0 ? kDefaultBand : o->band;
    if (!std::isfinite(band) || band < 1)
        return strata_fail(ctx, STRATA_ERR_INVALID, "%s: band must be a finite half-width >= 1 voxel, got %g", what,
                           o->band);
    if (band > 1000)
        return strata_fail(ctx, STRATA_ERR_INVALID, "%s: band %g voxels is absurd (at most 1000)", what, band);
    if (!std::isfinite(o->pad) || o->pad < 0)
        return strata_fail(ctx, STRATA_ERR_INVALID, "%s: pad must be a finite number of metres >= 0, got %g", what,
                           o->pad);
    /* Index coordinates are int32 in OpenVDB; keep far away from overflow. */
    double span = 0;
    for (int j = 0; j < 3; j++)
        span = std::max(span, std::max(std::fabs(info.bmin[j]), std::fabs(info.bmax[j])));
    if (span / o->voxel_size + band + 2 > 1.0e9)
        return strata_fail(ctx, STRATA_ERR_LIMIT,
                           "%s: voxel size %g m is too small for coordinates up to %g m (index space overflow)",
                           what, o->voxel_size, span);
    /* read as an int: loading an out-of-range value through the enum type is
     * undefined (as in strata_volume_csg) */
    int fill_raw;
    static_assert(sizeof fill_raw == sizeof o->fill, "enum size");
    std::memcpy(&fill_raw, &o->fill, sizeof fill_raw);
    if (fill_raw != STRATA_FILL_CLOSED && fill_raw != STRATA_FILL_WINDING && fill_raw != STRATA_FILL_SHELL)
        return strata_fail(ctx, STRATA_ERR_INVALID, "%s: unknown fill %d", what, fill_raw);
    if (!std::isfinite(o->thickness) || o->thickness < 0)
        return strata_fail(ctx, STRATA_ERR_INVALID, "%s: thickness must be a finite number of metres >= 0, got %g",
                           what, o->thickness);
    if (o->thickness > 0 && o->fill != STRATA_FILL_SHELL)
        return strata_fail(ctx, STRATA_ERR_INVALID, "%s: thickness applies only to fill = shell", what);
    p->voxel = o->voxel_size;
    p->band = band;
    p->pad = o->pad;
    p->fill = o->fill;
    p->half_thickness = o->fill == STRATA_FILL_SHELL ? (o->thickness > 0 ? o->thickness : 2 * o->voxel_size) / 2 : 0;
    if (p->half_thickness / o->voxel_size > 1000)
        return strata_fail(ctx, STRATA_ERR_INVALID, "%s: thickness %g m is more than 2000 voxels of %g m", what,
                           2 * p->half_thickness, o->voxel_size);
    return STRATA_OK;
}

/*
 * The estimate, made before anything is allocated.
 *
 * Voxels: the active voxels of a narrow-band level set are those within
 * band*h of the surface on either side. By Steiner's formula, the volume of
 * the shell |d| < r around a closed convex surface of area A is
 * 2*A*r + (4/3)*pi*r^3 (the mean-curvature terms of the two sides cancel);
 * polyhedral edges add about pi*r^2 per metre of edge, which we bound by the
 * three bbox extents (exact for a box). In voxels, with r = (band + 1) * h (the
 * +1 covers the voxels that straddle the band's edge):
 *     A/h^2 * 2(band+1) + pi (band+1)^2 (ex+ey+ez)/h + (4/3) pi (band+1)^3
 * capped by the voxel count of the bbox grown by the pad.
 * Crumpled or self-intersecting meshes have more area than volume shell, so
 * the area term over-counts them: the estimate errs high.
 *
 * Bytes, measured rather than guessed (peak resident growth of
 * meshToLevelSet on a UV sphere and on the bench terrain, 0.7M-5M active
 * voxels, 1 and 2 threads): 40-56 bytes per active voxel. Where it goes: the
 * final grid's 8^3 float leaves (2 KiB of values + 64 B mask each) are only
 * about a third full in a band a few voxels thick, so memUsage() is ~12.5
 * B/voxel; meshToLevelSet also holds, with the same topology, an Int32
 * closest-primitive index grid and bool masks, plus per-thread partial grids
 * while voxelising and allocator slack. We charge 48 B/voxel, plus the
 * internal nodes, which do not scale with voxels: a 16^3 node (128 voxels a
 * side) is ~34 KiB and a 32^3 node (4096 voxels a side) ~264 KiB, whether
 * one voxel or all are active; and 8 MiB for TBB and the allocator.
 */
/* kBytesPerVoxel = 48 (vdb_internal.hpp). */

double estimate_bytes(const MeshInfo &info, const VolumeParams &p, double h, double voxels) {
    const double pad = p.pad > 0 ? p.pad : p.band * h + p.half_thickness;
    double blocks1 = 1, blocks2 = 1;
    for (int j = 0; j < 3; j++) {
        double e = (info.bmax[j] - info.bmin[j] + 2 * pad) / h;
        blocks1 *= std::floor(e / 128) + 2;
        blocks2 *= std::floor(e / 4096) + 2;
    }
    /* A surface crosses about area / side^2 nodes of a given side (x3 for
     * orientation and band thickness), never more than the bbox holds. */
    double n1 = std::min(blocks1, 3 * info.area / ((128 * h) * (128 * h)) + 8);
    double n2 = std::min(blocks2, 3 * info.area / ((4096 * h) * (4096 * h)) + 8);
    return voxels * kBytesPerVoxel + n1 * 34.0 * 1024 + n2 * 264.0 * 1024 + 8.0 * 1024 * 1024;
}

double estimate_voxels(const MeshInfo &info, const VolumeParams &p, double h) {
    /* the shell fill's unsigned band reaches half_thickness further out */
    const double r = p.band + 1 + p.half_thickness / h;
    const double pi = 3.14159265358979323846;
    double ext_sum = 0, box = 1;
    const double pad = p.pad > 0 ? p.pad : p.band * h + p.half_thickness;
    for (int j = 0; j < 3; j++) {
        double e = info.bmax[j] - info.bmin[j];
        ext_sum += e;
        box *= std::floor((e + 2 * pad) / h) + 2;
    }
    double shell = info.area / (h * h) * 2 * r + pi * r * r * ext_sum / h + 4.0 / 3.0 * pi * r * r * r;
    return std::min(shell, box);
}

double estimate_total_bytes(const MeshInfo &info, const VolumeParams &p, double h) {
    return estimate_bytes(info, p, h, estimate_voxels(info, p, h));
}

/* The smallest voxel size (m) whose estimate fits under cap: the estimate
 * decreases with h, so bisect between the requested size and the extent. */
double smallest_fitting_voxel(const MeshInfo &info, const VolumeParams &p, double cap) {
    double lo = p.voxel, hi = info.max_extent;
    if (estimate_total_bytes(info, p, hi) > cap) return -1;
    for (int i = 0; i < 100; i++) {
        double mid = 0.5 * (lo + hi);
        if (estimate_total_bytes(info, p, mid) > cap) lo = mid;
        else hi = mid;
    }
    return hi;
}


/* Content hash of a grid, independent of how it was built: voxel size,
 * background, then every tile above the leaf level and every leaf, in the
 * tree's own iteration order (root table sorted by coordinate, internal nodes
 * by child offset: a pure function of the topology, not of the threads that
 * built it). A leaf contributes its origin, its active mask and its 512
 * values (inactive values too: they carry the inside/outside sign). */
uint64_t grid_hash(const FloatGrid &grid) {
    strata_hasher h;
    strata_hash_init(&h, 0);
    strata_hash_str(&h, "strata.volume.v1");
    double vs = grid.voxelSize()[0];
    strata_hash_update(&h, &vs, sizeof vs);
    float bg = grid.background();
    strata_hash_update(&h, &bg, sizeof bg);
    const auto &tree = grid.tree();
    auto tile = tree.cbeginValueAll();
    tile.setMaxDepth(tile.getLeafDepth() - 1); /* tiles only, no leaf voxels */
    for (; tile; ++tile) {
        openvdb::Coord c = tile.getCoord();
        int32_t rec[5] = {c.x(), c.y(), c.z(), (int32_t)tile.getDepth(), tile.isValueOn() ? 1 : 0};
        strata_hash_update(&h, rec, sizeof rec);
        float value = *tile;
        strata_hash_update(&h, &value, sizeof value);
    }
    using Leaf = FloatGrid::TreeType::LeafNodeType;
    for (auto leaf = tree.cbeginLeaf(); leaf; ++leaf) {
        openvdb::Coord o = leaf->origin();
        int32_t origin[3] = {o.x(), o.y(), o.z()};
        strata_hash_update(&h, origin, sizeof origin);
        const auto &mask = leaf->getValueMask();
        for (openvdb::Index w = 0; w < Leaf::NodeMaskType::WORD_COUNT; w++) {
            uint64_t word = mask.template getWord<uint64_t>(w);
            strata_hash_u64(&h, word);
        }
        strata_hash_update(&h, leaf->buffer().data(), sizeof(float) * Leaf::SIZE);
    }
    return strata_hash_final(&h);
}

/* Builds a unique temporary name beside path: "<dir>/.<name>.tmp.<pid>.<n>"
 * (the same scheme as strata_outfile_open in runtime/io/file.c). */
std::string temp_path_beside(const char *path) {
    static std::atomic<long> counter{0};
    std::string p(path);
    size_t slash = p.rfind('/');
    std::string dir = slash == std::string::npos ? std::string() : p.substr(0, slash + 1);
    std::string name = slash == std::string::npos ? p : p.substr(slash + 1);
    return dir + "." + name + ".tmp." + std::to_string((long)getpid()) + "." + std::to_string(++counter);
}

/* OpenVDB writes a random UUID into every file header (Archive::writeHeader),
 * so two saves of one grid differ. Replace it with one derived from the
 * content hash: the same volume then always gives the same bytes, and the
 * UUID still tells different contents apart (it is only used to identify
 * files for delayed loading). Header layout (io/Archive.cc, file version
 * 222+): int64 magic, uint32 file version, uint32 library major, uint32
 * library minor, uint8 "has grid offsets", 36 ASCII characters of UUID. */
constexpr long kUuidOffset = 8 + 4 + 4 + 4 + 1;
constexpr int kUuidLength = 36;

bool set_header_uuid(FILE *fp, uint64_t hash) {
    char old_uuid[kUuidLength];
    if (fseek(fp, kUuidOffset, SEEK_SET) != 0 || fread(old_uuid, 1, kUuidLength, fp) != (size_t)kUuidLength)
        return false;
    /* Only overwrite what really looks like a UUID (8-4-4-4-12 hex digits). */
    for (int i = 0; i < kUuidLength; i++) {
        bool dash = i == 8 || i == 13 || i == 18 || i == 23;
        if (dash ? old_uuid[i] != '-' : !std::isxdigit((unsigned char)old_uuid[i])) return true;
    }
    uint64_t second = strata_hash_bytes(&hash, sizeof hash, 0x5eedULL);
    char hex[33];
    snprintf(hex, sizeof hex, "%016llx%016llx", (unsigned long long)hash, (unsigned long long)second);
    /* RFC 4122 layout, version 8 ("custom") and variant bits set. */
    hex[12] = '8';
    hex[16] = "89ab"[hex[16] % 4];
    char uuid[kUuidLength + 1];
    snprintf(uuid, sizeof uuid, "%.8s-%.4s-%.4s-%.4s-%.12s", hex, hex + 8, hex + 12, hex + 16, hex + 20);
    return fseek(fp, kUuidOffset, SEEK_SET) == 0 && fwrite(uuid, 1, kUuidLength, fp) == (size_t)kUuidLength;
}

/* OpenVDB's file magic (io/Archive.h OPENVDB_MAGIC = 0x56444220, " BDV"). */
constexpr int64_t kVdbMagic = 0x56444220;

/* Reads the first float grid of a VDB file (the magic number is already checked). */
strata_status load_grid(strata_context *ctx, const char *what, const char *path, strata_volume **out) {
    openvdb::io::File file(path);
    file.open(false); /* no delayed loading: read now, keep no mapping */
    std::string name, others;
    openvdb::GridBase::Ptr meta;
    for (auto it = file.beginName(); it != file.endName(); ++it) {
        others += (others.empty() ? "" : ", ") + it.gridName();
        openvdb::GridBase::Ptr m = file.readGridMetadata(it.gridName());
        if (m && m->isType<FloatGrid>()) {
            name = it.gridName();
            meta = m;
            break;
        }
    }
    if (!meta) {
        file.close();
        if (others.empty())
            return strata_fail(ctx, STRATA_ERR_PARSE, "%s: '%s' holds no grids (empty or truncated VDB file)",
                               what, path);
        return strata_fail(ctx, STRATA_ERR_INVALID, "%s: '%s' holds no float grid (grids: %s)", what, path,
                           others.c_str());
    }
    /* The writer records the in-memory size; refuse before reading it. */
    auto mem = meta->getMetadata<openvdb::Int64Metadata>("file_mem_bytes");
    if (mem) {
        double bytes = (double)mem->value();
        if (!strata_memory_fits(ctx, bytes)) {
            file.close();
            std::string who = std::string(what) + ": '" + path + "': grid '" + name + "'";
            return strata_check_memory(ctx, who.c_str(), bytes, nullptr);
        }
    }
    if (!meta->hasUniformVoxels()) {
        file.close();
        return strata_fail(ctx, STRATA_ERR_INVALID, "%s: '%s': grid '%s' has non-uniform voxels", what, path,
                           name.c_str());
    }
    strata_volume *v = nullptr;
    in_arena(strata_context_threads(ctx), [&] {
            FloatGrid::Ptr grid = openvdb::gridPtrCast<FloatGrid>(file.readGrid(name));
            file.close();
            if (!grid) return;
            double band = 0;
            auto b = grid->getMetadata<openvdb::DoubleMetadata>(kBandMeta);
            if (b) band = b->value();
            if (!std::isfinite(band) || band <= 0)
                band = std::fabs((double)grid->background()) / grid->voxelSize()[0];
            /* The file-level statistics are not part of the volume. */
            for (const char *k : {"file_bbox_min", "file_bbox_max", "file_mem_bytes", "file_voxel_count",
                                  "file_compression", "file_delayed_load"})
                grid->removeMeta(k);
            v = new_volume(grid, band);
    });
    if (!v) return strata_fail(ctx, STRATA_ERR_PARSE, "%s: '%s': grid '%s' could not be read", what, path,
                               name.c_str());
    *out = v;
    return STRATA_OK;
}

} // namespace

/* OpenVDB trusts the sizes it reads: a truncated or corrupt file can make it
 * allocate and copy gigabytes of "metadata" before failing. So the layout up
 * to the grid descriptors is checked here first (io/Archive.cc readHeader,
 * MetaMap::readMeta, GridDescriptor::read in OpenVDB 10): every length must fit
 * in the bytes that remain, and every grid must end inside the file. */
namespace {
struct Reader {
    const unsigned char *p, *end;
    bool ok = true;
    template <typename T> T get() {
        T v{};
        if ((size_t)(end - p) < sizeof v) { ok = false; p = end; return v; }
        std::memcpy(&v, p, sizeof v);
        p += sizeof v;
        return v;
    }
    void skip(uint64_t n) {
        if ((uint64_t)(end - p) < n) { ok = false; p = end; return; }
        p += n;
    }
    void string() { skip(get<uint32_t>()); } /* uint32 length + bytes */
};
}

static strata_status check_vdb_layout(strata_context *ctx, const char *what, const char *path) {
    FILE *fp = fopen(path, "rb");
    if (!fp) return strata_fail(ctx, STRATA_ERR_IO, "%s: cannot open '%s': %s", what, path, std::strerror(errno));
    std::vector<unsigned char> buf;
    long size = 0;
    if (fseek(fp, 0, SEEK_END) == 0) size = ftell(fp);
    rewind(fp);
    /* the header, file metadata and descriptors sit at the front; 1 MiB is ample */
    size_t want = (size_t)(size > (1 << 20) ? (1 << 20) : (size > 0 ? size : 0));
    buf.resize(want);
    size_t got = want ? fread(buf.data(), 1, want, fp) : 0;
    fclose(fp);
    Reader r{buf.data(), buf.data() + got};
    auto bad = [&](const char *why) {
        return strata_fail(ctx, STRATA_ERR_PARSE, "%s: '%s' is truncated or corrupt (%s)", what, path, why);
    };
    if (r.get<int64_t>() != kVdbMagic || !r.ok)
        return strata_fail(ctx, STRATA_ERR_PARSE, "%s: '%s' is not a VDB file (bad magic number)", what, path);
    uint32_t version = r.get<uint32_t>();
    if (version < 222 || version > 1000) return bad("unsupported file format version");
    r.get<uint32_t>(); /* library major */
    r.get<uint32_t>(); /* library minor */
    char has_offsets = r.get<char>();
    r.skip(36);        /* UUID text */
    int32_t nmeta = r.get<int32_t>();
    if (nmeta < 0 || nmeta > 100000) return bad("file metadata count");
    for (int32_t i = 0; i < nmeta && r.ok; i++) {
        r.string();                /* name */
        r.string();                /* type name */
        r.skip(r.get<uint32_t>()); /* value */
    }
    if (!r.ok) return bad("file metadata runs past the end");
    if (!has_offsets) return STRATA_OK; /* nothing more to check cheaply */
    int32_t ngrids = r.get<int32_t>();
    if (!r.ok || ngrids < 0 || ngrids > 100000) return bad("grid count");
    for (int32_t i = 0; i < ngrids; i++) {
        r.string(); /* unique name */
        r.string(); /* grid type */
        r.string(); /* instance parent */
        int64_t grid_pos = r.get<int64_t>(), block_pos = r.get<int64_t>(), end_pos = r.get<int64_t>();
        if (!r.ok) return bad("grid descriptors run past the end");
        if (grid_pos <= 0 || block_pos < grid_pos || end_pos < block_pos || end_pos > size)
            return bad("a grid lies outside the file");
        /* descriptors of later grids follow this grid's data */
        if (end_pos > (int64_t)got) break;
        r.p = buf.data() + end_pos;
    }
    return STRATA_OK;
}

/* Defined outside the anonymous namespace: vdb_ops.cpp makes volumes too. */
strata_volume *strata_vdb::new_volume(FloatGrid::Ptr grid, double band) {
    void *mem = strata_malloc(sizeof(strata_volume));
    if (!mem) throw std::bad_alloc();
    strata_volume *v = new (mem) strata_volume();
    v->grid = std::move(grid);
    v->voxel_size = v->grid->voxelSize()[0];
    v->band = band;
    /* activeVoxelCount / evalActiveVoxelBoundingBox / memUsage run TBB
     * reductions; they are computed here, inside the caller's arena, so the
     * context-free accessors never start threads of their own. */
    v->voxels = v->grid->activeVoxelCount();
    v->bbox = v->grid->evalActiveVoxelBoundingBox();
    v->memory = v->grid->memUsage();
    return v;
}

extern "C" {

strata_status strata_volume_estimate(strata_context *ctx, const strata_geo *mesh, const strata_volume_opts *o,
                                     double *voxels, double *bytes) {
    const char *what = "volume.estimate";
    return guarded(ctx, what, [&]() -> strata_status {
        MeshInfo info;
        VolumeParams p;
        strata_status s = check_mesh(ctx, what, mesh, &info);
        if (s == STRATA_OK) s = check_opts(ctx, what, o, info, &p);
        if (s != STRATA_OK) return s;
        double n = estimate_voxels(info, p, p.voxel);
        if (voxels) *voxels = n;
        if (bytes) *bytes = estimate_bytes(info, p, p.voxel, n);
        return STRATA_OK;
    });
}

static const char *fill_name(strata_volume_fill f) {
    return f == STRATA_FILL_WINDING ? "winding" : f == STRATA_FILL_SHELL ? "shell" : "closed";
}

/* Whether any active voxel lies inside (a negative distance). A solid's band
 * always has some; a volume without any meshes to nothing. */
static bool has_inside(const FloatGrid &grid) {
    for (auto it = grid.cbeginValueOn(); it; ++it)
        if (*it < 0) return true;
    return false;
}

/* from_mesh's last check: a volume with no voxel inside the mesh would mesh
 * to nothing (a flat mesh, or faces too small for the voxels); say so
 * instead of returning it. */
static strata_status check_not_empty(strata_context *ctx, const char *what, const VolumeParams &p, const strata_volume *v) {
    if (!v) return STRATA_OK;
    if (v->voxels == 0)
        return strata_fail(ctx, STRATA_ERR_INVALID,
                           "%s: fill = \"%s\" gave an empty volume (no voxel within the band at voxel size %g m); "
                           "the mesh may be too small or too thin for that voxel size",
                           what, fill_name(p.fill), p.voxel);
    if (!has_inside(*v->grid))
        return strata_fail(ctx, STRATA_ERR_INVALID,
                           "%s: fill = \"%s\" found no inside: the volume would be empty (no voxel lies inside "
                           "the mesh at voxel size %g m); is the mesh flat or thinner than a voxel?%s",
                           what, fill_name(p.fill), p.voxel,
                           p.fill == STRATA_FILL_SHELL ? "" : " For a sheet use fill = \"shell\"");
    return STRATA_OK;
}

/* The winding fill's membrane across holes wider than the band. The band
 * around the mesh is signed voxel by voxel; across a wide hole the surface
 * |w| = 1/2 runs through space no band voxel covers, and the flood fill alone
 * would leak the outside in through it. So |w| is sampled on the lattice of
 * leaf corners (every 8 voxels) over the band's bounds; every 8^3 block whose
 * corners disagree on inside/outside gets all its voxels active, valued by an
 * estimate of the signed distance to the membrane, (1/2 - |w|) / |grad |w||
 * (central differences inside the block), negative inside. Voxels the band
 * already holds keep their values. The re-normalisation that follows
 * recomputes every distance from the zero crossings, so only the signs and
 * the crossing positions matter here. Per voxel and per block, in a fixed
 * order: independent of the thread split. */
/* Returns false when a stop was requested (the grid is then half done). Each
 * row of corners and each block polls the stop flag: a few ms of work at most. */
static bool add_membrane(openvdb::FloatGrid &grid, const openvdb::math::Transform &xf, const strata_winding *wind) {
    const openvdb::CoordBBox bb = grid.evalActiveVoxelBoundingBox();
    if (bb.empty()) return true;
    auto down = [](int v) { return (v >= 0 ? v / 8 : -((-v + 7) / 8)) * 8; };
    const openvdb::Coord lo(down(bb.min().x()), down(bb.min().y()), down(bb.min().z()));
    const int nx = (bb.max().x() - lo.x()) / 8 + 2, ny = (bb.max().y() - lo.y()) / 8 + 2,
              nz = (bb.max().z() - lo.z()) / 8 + 2;
    auto inside_at = [&](const openvdb::Coord &c) {
        openvdb::Vec3d q = xf.indexToWorld(c);
        double qq[3] = {q[0], q[1], q[2]};
        return std::fabs(strata_winding_at(wind, qq)) > 0.5;
    };
    std::vector<uint8_t> corner((size_t)nx * ny * nz);
    tbb::parallel_for(tbb::blocked_range<int>(0, nz), [&](const tbb::blocked_range<int> &r) {
        for (int k = r.begin(); k < r.end(); k++)
            for (int j = 0; j < ny; j++) {
                if (strata_stop_requested()) return;
                for (int i = 0; i < nx; i++)
                    corner[((size_t)k * ny + j) * nx + i] =
                        inside_at(openvdb::Coord(lo.x() + 8 * i, lo.y() + 8 * j, lo.z() + 8 * k));
            }
    });
    if (strata_stop_requested()) return false;
    std::vector<openvdb::Coord> blocks;
    for (int k = 0; k + 1 < nz; k++)
        for (int j = 0; j + 1 < ny; j++)
            for (int i = 0; i + 1 < nx; i++) {
                int sum = 0;
                for (int c = 0; c < 8; c++)
                    sum += corner[((size_t)(k + (c >> 2 & 1)) * ny + (j + (c >> 1 & 1))) * nx + (i + (c & 1))];
                if (sum != 0 && sum != 8) blocks.emplace_back(lo.x() + 8 * i, lo.y() + 8 * j, lo.z() + 8 * k);
            }
    if (blocks.empty()) return true;
    /* 10^3 samples per block (one voxel of margin for the differences) */
    std::vector<float> values(blocks.size() * 512);
    const double h = xf.voxelSize()[0];
    tbb::parallel_for(tbb::blocked_range<size_t>(0, blocks.size()), [&](const tbb::blocked_range<size_t> &r) {
        std::vector<double> w(1000);
        for (size_t b = r.begin(); b < r.end(); b++) {
            if (strata_stop_requested()) return;
            const openvdb::Coord o = blocks[b];
            for (int k = 0; k < 10; k++)
                for (int j = 0; j < 10; j++)
                    for (int i = 0; i < 10; i++) {
                        openvdb::Vec3d q = xf.indexToWorld(openvdb::Coord(o.x() + i - 1, o.y() + j - 1, o.z() + k - 1));
                        double qq[3] = {q[0], q[1], q[2]};
                        w[(k * 10 + j) * 10 + i] = std::fabs(strata_winding_at(wind, qq));
                    }
            for (int k = 1; k < 9; k++)
                for (int j = 1; j < 9; j++)
                    for (int i = 1; i < 9; i++) {
                        auto at = [&](int a, int b2, int c) { return w[(c * 10 + b2) * 10 + a]; };
                        double gx = (at(i + 1, j, k) - at(i - 1, j, k)) / (2 * h);
                        double gy = (at(i, j + 1, k) - at(i, j - 1, k)) / (2 * h);
                        double gz = (at(i, j, k + 1) - at(i, j, k - 1)) / (2 * h);
                        double g = std::sqrt(gx * gx + gy * gy + gz * gz);
                        double d = (0.5 - at(i, j, k)) / std::max(g, 1e-3 / h);
                        d = std::max(-16 * h, std::min(16 * h, d));
                        /* leaf offset order: x major, then y, then z (LeafNode::coordToOffset) */
                        values[b * 512 + (size_t)(((i - 1) << 6) | ((j - 1) << 3) | (k - 1))] = (float)d;
                    }
        }
    });
    if (strata_stop_requested()) return false;
    openvdb::FloatGrid::Accessor acc = grid.getAccessor();
    for (size_t b = 0; b < blocks.size(); b++) {
        auto *leaf = acc.touchLeaf(blocks[b]);
        for (openvdb::Index n = 0; n < 512; n++)
            if (!leaf->isValueOn(n)) leaf->setValueOn(n, values[b * 512 + n]);
    }
    return true;
}

/* fill = winding or shell (see strata_volume_fill). Both start from the
 * unsigned distance to the surface in a band around it (meshToVolume with
 * UNSIGNED_DISTANCE_FIELD; its adapter wants index-space points, triangles as
 * quads whose last index is INVALID_IDX).
 *  - shell: d - t/2 is the exact signed distance to the thickened sheet, so
 *    the band just shifts; the unsigned band reaches t/2 further out so the
 *    result keeps `band` voxels on both sides.
 *  - winding: each band voxel takes the sign of 1/2 - |w| at its centre
 *    (|w|: a mesh oriented inwards works too), the inactive inside is signed by
 *    flood fill, and the field is re-normalised from its new zero crossing,
 *    which runs through the mesh and, across a gap, along the membrane where
 *    |w| = 1/2. Per voxel, so independent of the thread split. */
static strata_status open_mesh_to_volume(strata_context *ctx, const char *what, const VolumeParams &p,
                                  const std::vector<Vec3s> &points, const std::vector<Vec3I> &triangles,
                                  const std::vector<Vec4I> &quads, const openvdb::math::Transform &xf,
                                  ProgressInterrupter &interrupter, strata_volume **out) {
    *out = nullptr;
    const double h = p.voxel;
    std::vector<Vec3s> ipoints(points.size());
    for (size_t i = 0; i < points.size(); i++) {
        openvdb::Vec3d q = xf.worldToIndex(openvdb::Vec3d(points[i]));
        ipoints[i] = Vec3s((float)q[0], (float)q[1], (float)q[2]);
    }
    std::vector<Vec4I> polys;
    polys.reserve(triangles.size() + quads.size());
    for (const Vec3I &t : triangles) polys.emplace_back(t[0], t[1], t[2], openvdb::util::INVALID_IDX);
    for (const Vec4I &q : quads) polys.push_back(q);

    strata_winding *wind = nullptr;
    if (p.fill == STRATA_FILL_WINDING) {
        std::vector<float> P(3 * points.size());
        for (size_t i = 0; i < points.size(); i++)
            for (int k = 0; k < 3; k++) P[3 * i + k] = points[i][k];
        std::vector<uint32_t> tris;
        tris.reserve(3 * (triangles.size() + 2 * quads.size()));
        for (const Vec3I &t : triangles) tris.insert(tris.end(), {t[0], t[1], t[2]});
        for (const Vec4I &q : quads) tris.insert(tris.end(), {q[0], q[1], q[2], q[0], q[2], q[3]});
        strata_status s = strata_winding_build(ctx, P.data(), points.size(), tris.data(), tris.size() / 3, &wind);
        if (s == STRATA_ERR_INTERRUPTED && strata_stop_requested()) return strata_check_stop(ctx, what);
        if (s != STRATA_OK) return s;
    }
    std::unique_ptr<strata_winding, void (*)(strata_winding *)> wind_guard(wind, strata_winding_free);

    const double ex_band = p.band + p.half_thickness / h;
    std::atomic<uint64_t> ambiguous{0}, total{0};
    FloatGrid::Ptr grid;
    in_arena(strata_context_threads(ctx), [&] {
        openvdb::tools::QuadAndTriangleDataAdapter<Vec3s, Vec4I> mesh(ipoints, polys);
        grid = openvdb::tools::meshToVolume<FloatGrid>(interrupter, mesh, xf, (float)ex_band, (float)ex_band,
                                                       openvdb::tools::UNSIGNED_DISTANCE_FIELD);
        if (interrupter.wasInterrupted() || !grid) return;
        using TreeT = FloatGrid::TreeType;
        openvdb::tree::LeafManager<TreeT> leaves(grid->tree());
        if (p.fill == STRATA_FILL_SHELL) {
            const float half = (float)p.half_thickness;
            leaves.foreach([half](TreeT::LeafNodeType &leaf, size_t) {
                for (auto it = leaf.beginValueOn(); it; ++it) it.setValue(*it - half);
            });
            openvdb::tools::changeLevelSetBackground(grid->tree(), (float)(ex_band * h - p.half_thickness));
            grid->setGridClass(openvdb::GRID_LEVEL_SET);
            /* already an exact signed distance: only the band is cut back */
            strata_vdb::trim_level_set(*grid, p.band);
            return;
        }
        leaves.foreach([&](TreeT::LeafNodeType &leaf, size_t) {
            /* up to 512 winding numbers per leaf: poll every leaf */
            if (interrupter.wasInterrupted()) return;
            uint64_t amb = 0, n = 0;
            for (auto it = leaf.beginValueOn(); it; ++it) {
                openvdb::Vec3d q = xf.indexToWorld(it.getCoord());
                double qq[3] = {q[0], q[1], q[2]};
                double w = std::fabs(strata_winding_at(wind, qq));
                if (w > 0.5) it.setValue(-*it);
                amb += w > 0.3 && w < 0.7;
                n++;
            }
            ambiguous.fetch_add(amb, std::memory_order_relaxed);
            total.fetch_add(n, std::memory_order_relaxed);
        });
        if (interrupter.wasInterrupted()) return;
        if (!add_membrane(*grid, xf, wind) || interrupter.wasInterrupted()) {
            interrupter.stop.store(true);
            return;
        }
        grid->setGridClass(openvdb::GRID_LEVEL_SET);
        openvdb::tools::signedFloodFill(grid->tree());
        if (interrupter.wasInterrupted()) return;
        grid = strata_vdb::renormalise_level_set(grid, p.band, false, &interrupter);
    });
    if (interrupter.wasInterrupted()) return stopped_status(ctx, what);
    if (!grid) return strata_fail(ctx, STRATA_ERR_INTERNAL, "%s: OpenVDB returned no grid", what);
    if (p.fill == STRATA_FILL_WINDING && total.load() > 0 && ambiguous.load() * 5 > total.load())
        strata_warn(ctx,
                    "%s: fill = winding: %.0f%% of the band has a winding number between 0.3 and 0.7, so the "
                    "mesh looks like an open sheet rather than a solid with gaps; inside and outside are a guess "
                    "there (use fill = \"shell\", or extrude the sheet)",
                    what, 100.0 * (double)ambiguous.load() / (double)total.load());
    grid->setName(kGridName);
    *out = new_volume(grid, p.band);
    return STRATA_OK;
}

strata_status strata_volume_from_mesh(strata_context *ctx, const strata_geo *mesh, const strata_volume_opts *o,
                                      strata_volume **out) {
    const char *what = "volume.from_mesh";
    if (out) *out = nullptr;
    return guarded(ctx, what, [&]() -> strata_status {
        if (!out) return strata_fail(ctx, STRATA_ERR_INVALID, "%s: out is NULL", what);
        MeshInfo info;
        VolumeParams p;
        strata_status s = check_mesh(ctx, what, mesh, &info);
        if (s == STRATA_OK) s = check_opts(ctx, what, o, info, &p);
        if (s != STRATA_OK) return s;

        /* A signed distance needs an inside: refuse open meshes up front, naming
         * an edge, instead of letting the flood fill leak into a wrong sign. */
        strata_edge_report report = {};
        if (p.fill == STRATA_FILL_CLOSED) {
            s = strata_geo_edge_report(ctx, mesh, &report);
            /* a stop during the check is this operation's */
            if (s == STRATA_ERR_INTERRUPTED) return strata_check_stop(ctx, what);
            if (s != STRATA_OK) return s;
        }
        if (report.open_edges > 0)
            return strata_fail(ctx, STRATA_ERR_INVALID,
                               "%s: mesh is not closed: %zu open edges (e.g. between points %u and %u, "
                               "numbered from 1); a signed distance needs a closed solid: extrude a surface first, "
                               "or use fill = \"winding\" (small holes and cracks) or fill = \"shell\" (a sheet)",
                               what, report.open_edges, (unsigned)report.first_open[0] + 1,
                               (unsigned)report.first_open[1] + 1);

        double est_voxels = estimate_voxels(info, p, p.voxel);
        double est_bytes = estimate_bytes(info, p, p.voxel, est_voxels);
        if (!strata_memory_fits(ctx, est_bytes)) {
            /* what fits is the cap less what the process already holds */
            double room = (double)strata_context_memory_cap(ctx) - (double)strata_memory_in_use();
            double fit = room > 0 ? smallest_fitting_voxel(info, p, room) : -1;
            char who[160], hint[96];
            snprintf(who, sizeof who, "%s: voxel size %g m (an estimated %.3g active voxels)", what, p.voxel,
                     est_voxels);
            if (fit > 0) snprintf(hint, sizeof hint, "the smallest voxel size that fits is %.4g m", fit);
            else snprintf(hint, sizeof hint, "no voxel size up to the mesh extent fits");
            return strata_check_memory(ctx, who, est_bytes, hint);
        }

        /* Points and faces for OpenVDB: triangles and quads as they are,
         * longer polygons fan-triangulated first (strata_geo_triangulate). */
        strata_geo *tri_mesh = nullptr;
        const strata_geo *src = mesh;
        bool needs_triangulation = false;
        for (size_t f = 0; f < mesh->nfaces && !needs_triangulation; f++)
            needs_triangulation = strata_geo_face_size(mesh, f) > 4;
        if (needs_triangulation) {
            s = strata_geo_triangulate(ctx, mesh, &tri_mesh);
            if (s != STRATA_OK) return s;
            src = tri_mesh;
        }
        std::unique_ptr<strata_geo, void (*)(strata_geo *)> tri_guard(tri_mesh, strata_geo_release);

        const float *P = strata_geo_P(src);
        std::vector<Vec3s> points(src->npoints);
        for (size_t i = 0; i < src->npoints; i++) points[i] = Vec3s(P[3 * i], P[3 * i + 1], P[3 * i + 2]);
        std::vector<Vec3I> triangles;
        std::vector<Vec4I> quads;
        const uint32_t *fs = strata_geo_face_start(src), *cp = strata_geo_corners(src);
        for (size_t f = 0; f < src->nfaces; f++) {
            const uint32_t *c = cp + fs[f];
            if (fs[f + 1] - fs[f] == 3) triangles.emplace_back(c[0], c[1], c[2]);
            else quads.emplace_back(c[0], c[1], c[2], c[3]);
        }
        tri_guard.reset();

        s = strata_progress(ctx, what, 0.0);
        if (s != STRATA_OK) return s;
        ProgressInterrupter interrupter(ctx, what);
        auto transform = openvdb::math::Transform::createLinearTransform(p.voxel);
        FloatGrid::Ptr grid;
        strata_volume *v = nullptr;
        if (p.fill != STRATA_FILL_CLOSED) {
            s = open_mesh_to_volume(ctx, what, p, points, triangles, quads, *transform, interrupter, &v);
            if (s == STRATA_OK) s = check_not_empty(ctx, what, p, v);
            if (s != STRATA_OK) {
                strata_volume_release(v);
                return s;
            }
            return finish_volume(ctx, what, interrupter.stop.load(), v, out);
        }
        in_arena(strata_context_threads(ctx), [&] {
            grid = openvdb::tools::meshToLevelSet<FloatGrid>(interrupter, *transform, points, triangles, quads,
                                                             (float)p.band);
            if (!interrupter.wasInterrupted() && grid) {
                grid->setGridClass(openvdb::GRID_LEVEL_SET);
                grid->setName(kGridName);
                v = new_volume(grid, p.band);
            }
        });
        if (!interrupter.wasInterrupted() && (s = check_not_empty(ctx, what, p, v)) != STRATA_OK) {
            strata_volume_release(v);
            return s;
        }
        return finish_volume(ctx, what, interrupter.stop.load(), v, out);
    });
}

strata_volume *strata_volume_retain(strata_volume *v) {
    if (v) v->refcount.fetch_add(1, std::memory_order_relaxed);
    return v;
}

void strata_volume_release(strata_volume *v) {
    if (!v) return;
    if (v->refcount.fetch_sub(1, std::memory_order_acq_rel) != 1) return;
    try {
        v->~strata_volume();
    } catch (...) {
        /* destructors of shared_ptr and trees do not throw; nothing to report */
    }
    strata_free(v);
}

uint64_t strata_volume_voxel_count(const strata_volume *v) { return v ? v->voxels : 0; }

double strata_volume_voxel_size(const strata_volume *v) { return v ? v->voxel_size : 0; }

void strata_volume_bounds(const strata_volume *v, double mn[3], double mx[3]) {
    if (!v || v->voxels == 0 || v->bbox.empty()) {
        for (int j = 0; j < 3; j++) { mn[j] = INFINITY; mx[j] = -INFINITY; }
        return;
    }
    /* Voxel i covers [i - 1/2, i + 1/2] in index space (OpenVDB puts voxel
     * centres on integer coordinates); report the extent of the voxel cells. */
    try {
        const auto &xf = v->grid->transform();
        openvdb::Vec3d lo = xf.indexToWorld(v->bbox.min().asVec3d() - openvdb::Vec3d(0.5));
        openvdb::Vec3d hi = xf.indexToWorld(v->bbox.max().asVec3d() + openvdb::Vec3d(0.5));
        for (int j = 0; j < 3; j++) { mn[j] = std::min(lo[j], hi[j]); mx[j] = std::max(lo[j], hi[j]); }
    } catch (...) {
        for (int j = 0; j < 3; j++) { mn[j] = INFINITY; mx[j] = -INFINITY; }
    }
}

double strata_volume_band(const strata_volume *v) { return v ? v->band : 0; }

uint64_t strata_volume_memory_bytes(const strata_volume *v) { return v ? v->memory : 0; }

strata_status strata_volume_hash(strata_context *ctx, const strata_volume *v, uint64_t *out) {
    const char *what = "volume.hash";
    if (out) *out = 0;
    if (!v || !out) return strata_fail(ctx, STRATA_ERR_INVALID, "%s: volume or result missing", what);
    strata_volume *mv = const_cast<strata_volume *>(v); /* the lazily computed cache only */
    /* grid_hash only reads the tree, but call_once may still throw (it is
     * allowed to report a system error); guarded turns that into a status,
     * and a throw leaves the flag unset, so the next call tries again. */
    return guarded(ctx, what, [&]() -> strata_status {
        std::call_once(mv->hash_once, [mv] { mv->hash = grid_hash(*mv->grid); });
        *out = mv->hash;
        return STRATA_OK;
    });
}

strata_status strata_volume_to_mesh(strata_context *ctx, const strata_volume *v, const strata_to_mesh_opts *o,
                                    strata_geo **out) {
    const char *what = "volume.to_mesh";
    if (out) *out = nullptr;
    return guarded(ctx, what, [&]() -> strata_status {
        if (!v || !out) return strata_fail(ctx, STRATA_ERR_INVALID, "%s: volume or out is NULL", what);
        double iso = o ? o->isovalue : 0.0, adaptivity = o ? o->adaptivity : 0.0;
        if (!std::isfinite(iso))
            return strata_fail(ctx, STRATA_ERR_INVALID, "%s: isovalue must be finite, got %g", what, iso);
        double band_m = v->band * v->voxel_size;
        if (std::fabs(iso) >= band_m)
            return strata_fail(ctx, STRATA_ERR_INVALID,
                               "%s: isovalue %g m is outside the narrow band (half-width %g m)", what, iso, band_m);
        if (!std::isfinite(adaptivity) || adaptivity < 0 || adaptivity > 1)
            return strata_fail(ctx, STRATA_ERR_INVALID, "%s: adaptivity must be in [0, 1], got %g", what,
                               adaptivity);
        double k = o ? o->resolution : 0.0;
        if (k == 0) k = 1;
        if (!std::isfinite(k) || k < 0.125 || k > 16)
            return strata_fail(ctx, STRATA_ERR_INVALID,
                               "%s: resolution must be a factor in [0.125, 16] of the volume's voxel density "
                               "(0 or 1 = as is), got %g", what, o ? o->resolution : 0.0);
        /* Output estimate before meshing: the band is 2 * band voxels thick, so
         * about voxels / (2 * band) cells straddle the surface; each gives one
         * point and one quad (two triangles). Per cell: OpenVDB's arrays (12 B
         * point + 16 B quad), the strata mesh (12 B P + 12 B N + 24 B of double
         * normal sums + 2 x 12 B corners) = about 100 B; 128 B with slack. */
        /* At resolution k the grid is first rebuilt at voxel h/k with the same
         * band in voxels: the band is a shell of fixed thickness in voxels
         * around a surface of fixed area, so its voxel count and the surface
         * cells grow by k^2 (not k^3: only a solid fill would), and the
         * rebuild holds the fine grid (48 B/voxel, as from_mesh) while the
         * mesh is made. The coarse surface mesh the rebuild makes first is
         * smaller than the fine one and freed before it. */
        double cells = (double)v->voxels / (2.0 * (v->band > 0 ? v->band : 3.0)) * k * k;
        double fine_voxels = k == 1 ? 0.0 : (double)v->voxels * k * k;
        double need = cells * 128.0 + fine_voxels * kBytesPerVoxel;
        if (!strata_memory_fits(ctx, need)) {
            char who[192];
            snprintf(who, sizeof who, "%s: at resolution %g the surface would have about %.3g triangles (%.3g voxels)",
                     what, k, 2.0 * cells, fine_voxels);
            return strata_check_memory(ctx, who, need, "use a larger voxel size or a lower resolution");
        }
        strata_status s = strata_progress(ctx, what, 0.0);
        if (s != STRATA_OK) return s;

        /* Resolution k != 1: mesh a level set of the iso-surface rebuilt at
         * voxel h/k (levelSetRebuild, LevelSetRebuild.h; resampleToMatch does
         * the same for level sets). The rebuilt grid's zero is the requested
         * iso-surface, so it is meshed at 0. */
        const FloatGrid *mesh_grid = v->grid.get();
        FloatGrid::Ptr fine;
        if (k != 1) {
            ProgressInterrupter interrupter(ctx, what);
            in_arena(strata_context_threads(ctx), [&] {
                FloatGrid::Ptr shifted;
                const FloatGrid *src = v->grid.get();
                if (iso != 0) {
                    /* rebuild the iso-surface: shift values so it is the zero */
                    shifted = v->grid->deepCopy();
                    openvdb::tools::foreach(shifted->beginValueAll(),
                                            [iso](const FloatGrid::ValueAllIter &it) {
                                                it.setValue(*it - (float)iso);
                                            });
                    src = shifted.get();
                }
                fine = rebuild_level_set(*src, v->voxel_size / k, v->band, &interrupter);
            });
            if (interrupter.stop.load()) return stopped_status(ctx, what);
            if (!fine) return strata_fail(ctx, STRATA_ERR_INTERNAL, "%s: OpenVDB returned no resampled grid", what);
            mesh_grid = fine.get();
            iso = 0;
        }

        if ((s = strata_check_stop(ctx, what)) != STRATA_OK) return s;
        std::vector<Vec3s> points;
        std::vector<Vec3I> triangles;
        std::vector<Vec4I> quads;
        /* Output order is a function of the grid alone: volumeToMesh numbers
         * points by a serial prefix sum over the leaves of its sign-flag tree
         * (tree order) and keeps one polygon pool per leaf, concatenated in
         * leaf order, so 1 and N threads give the same arrays
         * (VolumeToMesh.h, VolumeToMesh::operator()); test_volume checks it. */
        /* Where detail is asked for: a mask of the voxels to mesh at full
         * resolution, the detail volumes' active (band) voxels grown until
         * they reach detail_distance from those surfaces (26-neighbour steps,
         * so at least that far in every direction). VolumeToMesh's
         * adaptivity mask marks voxels it must not merge (VolumeToMesh.h,
         * MergeVoxelRegions: masked voxels are left out of every region). */
        openvdb::BoolTree::Ptr detail_mask;
        const size_t ndetail = o && adaptivity > 0 ? o->ndetail : 0;
        for (size_t i = 0; i < ndetail; i++) {
            const strata_volume *d = o->detail[i];
            if (!d || !d->grid)
                return strata_fail(ctx, STRATA_ERR_INVALID, "%s: detail volume %zu is missing", what, i + 1);
            if (d->grid->transform() != v->grid->transform())
                return strata_fail(ctx, STRATA_ERR_INVALID,
                                   "%s: detail volume %zu is on another voxel grid (voxel %g m against %g m, or "
                                   "shifted); make it with the meshed volume's voxel size", what, i + 1,
                                   d->voxel_size, v->voxel_size);
        }
        if (ndetail > 0 && k != 1)
            return strata_fail(ctx, STRATA_ERR_INVALID, "%s: detail volumes need resolution 1 (got %g)", what, k);
        const double detail_m = o ? o->detail_distance : 0.0;
        if (ndetail > 0 && (!std::isfinite(detail_m) || detail_m < 0 || detail_m > 1000 * v->voxel_size))
            return strata_fail(ctx, STRATA_ERR_INVALID,
                               "%s: detail_distance must be in [0, 1000 voxels], got %g m", what, detail_m);
        in_arena(strata_context_threads(ctx), [&] {
            if (ndetail > 0) {
                detail_mask = std::make_shared<openvdb::BoolTree>(false);
                double band = 0;
                for (size_t i = 0; i < ndetail; i++) {
                    detail_mask->topologyUnion(o->detail[i]->grid->tree());
                    band = i == 0 ? o->detail[i]->band : std::min(band, o->detail[i]->band);
                }
                int steps = (int)std::ceil(detail_m / v->voxel_size - band - 1e-9);
                if (steps > 0)
                    openvdb::tools::dilateActiveValues(*detail_mask, steps, openvdb::tools::NN_FACE_EDGE_VERTEX,
                                                       openvdb::tools::IGNORE_TILES);
            }
            /* volumeToMesh (VolumeToMesh.h) is this class and these copies:
             * points in point-list order, then each leaf's pool of quads and
             * triangles in pool order, so the arrays are the free function's */
            openvdb::tools::VolumeToMesh mesher(iso, adaptivity, true);
            if (detail_mask) mesher.setAdaptivityMask(detail_mask);
            mesher(*mesh_grid);
            points.resize(mesher.pointListSize());
            for (size_t i = 0; i < points.size(); i++) points[i] = mesher.pointList()[i];
            mesher.pointList().reset(nullptr);
            openvdb::tools::PolygonPoolList &pools = mesher.polygonPoolList();
            size_t nq = 0, nt = 0;
            for (size_t n = 0; n < mesher.polygonPoolListSize(); n++) {
                nq += pools[n].numQuads();
                nt += pools[n].numTriangles();
            }
            quads.reserve(nq);
            triangles.reserve(nt);
            for (size_t n = 0; n < mesher.polygonPoolListSize(); n++) {
                for (size_t i = 0; i < pools[n].numQuads(); i++) quads.push_back(pools[n].quad(i));
                for (size_t i = 0; i < pools[n].numTriangles(); i++) triangles.push_back(pools[n].triangle(i));
            }
        });
        detail_mask.reset();
        fine.reset(); /* the mesh arrays are made; the fine grid is no longer needed */
        /* OpenVDB 10's volumeToMesh takes no interrupter, so a stop request
         * made while it runs is honoured here, before the output is built
         * (the rebuild at a finer resolution above is interruptible). */
        s = strata_progress(ctx, what, 0.8);
        if (s != STRATA_OK) return s;

        size_t ntris = triangles.size() + 2 * quads.size();
        if (points.size() > (size_t)UINT32_MAX || ntris > (size_t)UINT32_MAX / 3)
            return strata_fail(ctx, STRATA_ERR_LIMIT, "%s: %zu points / %zu triangles exceed 32-bit indices", what,
                               points.size(), ntris);
        std::vector<float> P(points.size() * 3);
        for (size_t i = 0; i < points.size(); i++)
            for (int j = 0; j < 3; j++) P[3 * i + j] = points[i][j];
        points = std::vector<Vec3s>();

        /* Winding: for a level set (negative inside) OpenVDB emits polygons
         * whose right-hand normal points into the solid (checked in
         * test_volume by the signed volume of a sphere), so every triangle is
         * written with its last two corners swapped: normals point out. */
        std::vector<uint32_t> T;
        T.reserve(ntris * 3);
        auto emit = [&T](uint32_t a, uint32_t b, uint32_t c) {
            T.push_back(a);
            T.push_back(c);
            T.push_back(b);
        };
        for (const Vec3I &t : triangles) emit(t[0], t[1], t[2]);
        size_t nq = 0;
        for (const Vec4I &q : quads) {
            if ((++nq & 0xffff) == 0 && (s = strata_check_stop(ctx, what)) != STRATA_OK) return s;
            /* Split along the shorter diagonal (better shaped triangles); on a
             * tie, the 0-2 diagonal. Depends only on positions: deterministic. */
            const float *p0 = &P[3 * (size_t)q[0]], *p1 = &P[3 * (size_t)q[1]];
            const float *p2 = &P[3 * (size_t)q[2]], *p3 = &P[3 * (size_t)q[3]];
            double d02 = 0, d13 = 0;
            for (int j = 0; j < 3; j++) {
                double a = (double)p2[j] - p0[j], b = (double)p3[j] - p1[j];
                d02 += a * a;
                d13 += b * b;
            }
            if (d02 <= d13) {
                emit(q[0], q[1], q[2]);
                emit(q[0], q[2], q[3]);
            } else {
                emit(q[0], q[1], q[3]);
                emit(q[1], q[2], q[3]);
            }
        }
        triangles = std::vector<Vec3I>();
        quads = std::vector<Vec4I>();

        strata_geo *g = nullptr;
        if (ntris == 0) {
            g = strata_geo_new(STRATA_MESH, 0);
            if (!g) return strata_fail(ctx, STRATA_ERR_NOMEM, "%s: out of memory", what);
        } else {
            s = strata_mesh_from_triangles(ctx, P.data(), P.size() / 3, T.data(), ntris, &g);
            if (s != STRATA_OK) return s;
        }
        s = strata_geo_compute_normals(ctx, g);
        if (s == STRATA_OK) s = strata_progress(ctx, what, 1.0);
        if (s != STRATA_OK) {
            strata_geo_release(g);
            return s;
        }
        *out = g;
        return STRATA_OK;
    });
}

strata_status strata_volume_save(strata_context *ctx, const strata_volume *v, const char *path) {
    const char *what = "volume.save";
    std::string tmp;
    strata_status result = guarded(ctx, what, [&]() -> strata_status {
        if (!v || !path || !*path) return strata_fail(ctx, STRATA_ERR_INVALID, "%s: volume or path missing", what);
        /* A shallow copy (shares the tree) so the metadata OpenVDB adds while
         * writing (file_bbox_min, file_voxel_count, ...) never touches the
         * shared, immutable grid of the volume. */
        FloatGrid::Ptr copy = v->grid->copy();
        copy->setName(kGridName);
        copy->setGridClass(openvdb::GRID_LEVEL_SET);
        copy->insertMeta(kBandMeta, openvdb::DoubleMetadata(v->band));
        uint64_t hash;
        strata_status hs = strata_volume_hash(ctx, v, &hash); /* the file's UUID */
        if (hs != STRATA_OK) return hs;
        tmp = temp_path_beside(path);
        in_arena(strata_context_threads(ctx), [&] {
            openvdb::io::File file(tmp);
            openvdb::GridCPtrVec grids{copy};
            file.write(grids);
            file.close();
        });
        FILE *fp = fopen(tmp.c_str(), "r+b");
        if (!fp) return strata_fail(ctx, STRATA_ERR_IO, "%s: %s: cannot reopen temporary file: %s", what, path,
                                    std::strerror(errno));
        bool ok = set_header_uuid(fp, hash);
        ok = fflush(fp) == 0 && ok;
        ok = (fsync(fileno(fp)) == 0 || errno == EINVAL) && ok;
        ok = fclose(fp) == 0 && ok;
        if (!ok) return strata_fail(ctx, STRATA_ERR_IO, "%s: %s: write failed: %s", what, path, std::strerror(errno));
        if (std::rename(tmp.c_str(), path) != 0)
            return strata_fail(ctx, STRATA_ERR_IO, "%s: %s: cannot rename into place: %s", what, path,
                               std::strerror(errno));
        tmp.clear();
        return STRATA_OK;
    });
    if (!tmp.empty()) std::remove(tmp.c_str()); /* failed part-way: leave no half file */
    return result;
}

strata_status strata_volume_load(strata_context *ctx, const char *path, strata_volume **out) {
    const char *what = "volume.load";
    if (out) *out = nullptr;
    return guarded(ctx, what, [&]() -> strata_status {
        if (!path || !out) return strata_fail(ctx, STRATA_ERR_INVALID, "%s: path or out is NULL", what);
        /* Check the file ourselves first: OpenVDB's messages for a missing or
         * foreign file are less direct, and it trusts sizes it reads. */
        strata_status ls = check_vdb_layout(ctx, what, path);
        if (ls != STRATA_OK) return ls;

        /* Anything OpenVDB throws while reading is a malformed file: say which. */
        try {
            return load_grid(ctx, what, path, out);
        } catch (const std::bad_alloc &) {
            throw;
        } catch (const std::exception &e) {
            return strata_fail(ctx, STRATA_ERR_PARSE, "%s: '%s': malformed VDB file: %s", what, path, e.what());
        }
    });
}

} // extern "C"
