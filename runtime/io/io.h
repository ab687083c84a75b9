/*
 * strata file I/O: OBJ, PLY, glTF binary (.glb), PNG, and the atomic file
 * writer every output goes through.
 *
 * Every reader treats its input as hostile: wrong counts, out-of-range indices,
 * truncation, NaN/Inf, huge numbers and absurd sizes are errors naming the file
 * and the line (text) or byte offset (binary); no reader allocates more than the
 * file's own size can justify.
 * Every writer writes to a temporary name beside the target and renames it into
 * place, so a failed run leaves the old file or none, never half a file.
 * Floats are written with '.' whatever the process locale.
 */
#ifndef STRATA_IO_H
#define STRATA_IO_H

#include "core/core.h"
#include "geo/geo.h"
#include <stdio.h>

#ifdef __cplusplus
extern "C" {
#endif

/* Readers and writers poll strata_check_stop every STRATA_IO_POLL elements
 * (lines, vertices, faces, values) and between chunks of STRATA_IO_CHUNK
 * bytes read or written, so a stop lands within milliseconds; on a stop
 * they return STRATA_ERR_INTERRUPTED and a writer leaves neither its target
 * nor its temporary file. */
#define STRATA_IO_POLL 65536u
#define STRATA_IO_CHUNK ((size_t)1 << 20)

/* ---- atomic output file ---- */
typedef struct strata_outfile {
    FILE *fp;
    char *path;      /* final path */
    char *tmp_path;  /* temporary beside it */
    int error;       /* errno of the first failed write, 0 while all went well */
} strata_outfile;

/* Opens "<dir>/.<name>.tmp.<pid>.<n>" for writing (binary). */
strata_status strata_outfile_open(strata_context *ctx, strata_outfile *f, const char *path);
/* Writes through stdio and keeps the errno of the first failure (ENOSPC, EIO...)
 * in f->error, so the commit reports the real cause; after a failure it writes
 * nothing more. Returns 0, or -1 once any write has failed. Writers use these
 * rather than calling fwrite / fprintf on f->fp. */
int strata_outfile_write(strata_outfile *f, const void *data, size_t len);
int strata_outfile_puts(strata_outfile *f, const char *s);
int strata_outfile_printf(strata_outfile *f, const char *fmt, ...)
#if defined(__GNUC__)
    __attribute__((format(printf, 2, 3)))
#endif
    ;
/* Flushes, fsyncs, closes and renames into place. On failure removes the temp
 * file; the message names the path and the first error seen, whether it came
 * from a write, fflush, fsync or fclose ("out.obj: write failed: No space left
 * on device"). */
strata_status strata_outfile_commit(strata_context *ctx, strata_outfile *f);
/* Closes and removes the temporary file (no-op when already committed). */
void strata_outfile_abort(strata_outfile *f);
/* Testing: while device is not NULL, strata_outfile_open still creates the
 * temporary file but writes go to device instead (say "/dev/full"), so a test
 * sees how every writer reports a failing disk. NULL restores normal writes. */
void strata_outfile_test_device(const char *device);
/* Writes a whole memory block atomically. */
strata_status strata_write_file_atomic(strata_context *ctx, const char *path, const void *data, size_t len);
/* Reads a whole file (refuses files over max_bytes, or whose size would take
 * the process past the memory cap, with a message; polls for a stop between
 * chunks). Caller frees *out. */
strata_status strata_read_file(strata_context *ctx, const char *path, size_t max_bytes,
                               unsigned char **out, size_t *len);

/* Locale-independent float formatting: shortest "%.9g"-equivalent that round-trips
 * a float, always with '.'; writes at most 32 bytes including NUL; returns length. */
int strata_format_float(char *buf, float v);
int strata_format_double(char *buf, double v); /* round-trips a double (17 digits max) */
/* Locale-independent strtod for ASCII input; returns 0 on success. end set past number. */
int strata_parse_double(const char *s, const char **end, double *out);

/* ---- mesh files ---- */
/* Reads OBJ (v [r g b], vt, vn, f with v/vt/vn; polygons kept as faces),
 * PLY (ascii / binary_little_endian; x y z, nx ny nz, s t / u v, red green blue [alpha]),
 * GLB (first mesh, all primitives with mode TRIANGLES) by extension. */
strata_status strata_load(strata_context *ctx, const char *path, strata_geo **out);
/* Writes by extension: .obj .ply (binary LE; ".ascii.ply" or opts for ascii) .glb */
typedef struct strata_save_opts {
    int ply_ascii;       /* 1: write ASCII PLY */
} strata_save_opts;
strata_status strata_save(strata_context *ctx, const strata_geo *g, const char *path,
                          const strata_save_opts *opts);

strata_status strata_obj_read(strata_context *ctx, const char *path, strata_geo **out);
strata_status strata_obj_write(strata_context *ctx, const strata_geo *g, const char *path);
strata_status strata_ply_read(strata_context *ctx, const char *path, strata_geo **out);
strata_status strata_ply_write(strata_context *ctx, const strata_geo *g, const char *path, int ascii);
/* 1 when strata_ply_write writes attribute a of g: P and the standard N / uv /
 * Cd / Alpha, every other point attribute whose name is a PLY header word
 * (printable ASCII, no spaces) and clashes with no other property, and int
 * detail attributes whose name holds a ':' (name tables, written as header
 * comments). For strata_save's one-line list of what a format drops. */
int strata_ply_writes(const strata_geo *g, const strata_attr *a);
strata_status strata_glb_read(strata_context *ctx, const char *path, strata_geo **out);
/* GLB: POSITION, NORMAL (computed when absent), TEXCOORD_0 (point or vertex "uv";
 * vertex uvs split points where they differ), COLOR_0 (from "Cd"), uint32 indices.
 * Polygons are triangulated. Output is deterministic byte for byte. */
strata_status strata_glb_write(strata_context *ctx, const strata_geo *g, const char *path);
/* A scene of several meshes, each on its own node, instanced with
 * EXT_mesh_gpu_instancing when `instances` is not NULL (count instances:
 * translation x3, rotation quaternion x, y, z, w x4, scale x3 floats each). */
typedef struct strata_glb_instances {
    size_t count;
    const float *translation, *rotation, *scale;
} strata_glb_instances;
typedef struct strata_glb_item {
    const strata_geo *mesh;
    const char *name;                       /* the mesh's and node's name, or NULL */
    const strata_glb_instances *instances;  /* NULL: the mesh once, where it is */
} strata_glb_item;
strata_status strata_glb_write_scene(strata_context *ctx, const char *path, const strata_glb_item *items, size_t n);
/* 1 when strata_glb_write writes point attribute a of g beyond P / N / uv /
 * Cd / Alpha: "mask" (float, as COLOR_1) and float point attributes of 1-4
 * components named "_<name>" (application-specific attributes "_<NAME>"; of
 * two names with one upper case, the first), and their channel labels (int
 * details "<attribute>:<label>", in the extras). For strata_save's warning. */
int strata_glb_writes(const strata_geo *g, const strata_attr *a);

/* Attribute conventions of the readers/writers: point "P", "N", "uv" (float x2),
 * "Cd" (float x3, linear 0..1). OBJ/GLB uvs and normals that differ per corner
 * become vertex attributes "uv" / "N". */

/* ---- PNG (libpng) ---- */
/* rgb: width*height*3 bytes, rows top to bottom. */
strata_status strata_png_write_rgb8(strata_context *ctx, const char *path, int width, int height,
                                    const unsigned char *rgb);
/* Reads any PNG (1- to 16-bit grey, RGB, palette; with or without alpha or a
 * tRNS chunk) as float grey 0..1 for heightmaps: colours by their Rec. 709
 * luma, alpha ignored. Ancillary chunks other than tRNS are skipped unread;
 * the decoded size is checked against the memory cap first. Caller frees *out. */
strata_status strata_png_read_grey(strata_context *ctx, const char *path, int *width, int *height,
                                   float **out);
/* One channel of any PNG as floats 0..1 (16-bit precision kept), rows top to
 * bottom: red, green or blue (a grey image gives its grey for each), alpha (a
 * channel or a tRNS chunk; 1 without either), or luma as strata_png_read_grey.
 * The same checks and limits as strata_png_read_grey. Caller frees *out. */
typedef enum strata_png_channel {
    STRATA_PNG_LUMA = 0,
    STRATA_PNG_RED,
    STRATA_PNG_GREEN,
    STRATA_PNG_BLUE,
    STRATA_PNG_ALPHA
} strata_png_channel;
strata_status strata_png_read_channel(strata_context *ctx, const char *path, strata_png_channel channel, int *width,
                                      int *height, float **out);

/* ---- heightmaps ---- */
typedef struct strata_heightmap_opts {
    float size[2];    /* metres in X and Z */
    float height[2];  /* height of black and of white, metres */
    float center[3];
} strata_heightmap_opts;
/* A grey PNG as a terrain grid: one point per pixel, row 0 at -Z, column 0 at -X. */
strata_status strata_heightmap_png(strata_context *ctx, const char *path, const strata_heightmap_opts *o,
                                   strata_geo **out);

#ifdef __cplusplus
}
#endif
#endif
