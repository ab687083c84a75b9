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

/* ---- atomic output file ---- */
typedef struct strata_outfile {
    FILE *fp;
    char *path;      /* final path */
    char *tmp_path;  /* temporary beside it */
} strata_outfile;

/* Opens "<dir>/.<name>.tmp.<pid>.<n>" for writing (binary). */
strata_status strata_outfile_open(strata_context *ctx, strata_outfile *f, const char *path);
/* Flushes, fsyncs, closes and renames into place. On failure removes the temp file. */
strata_status strata_outfile_commit(strata_context *ctx, strata_outfile *f);
/* Closes and removes the temporary file (no-op when already committed). */
void strata_outfile_abort(strata_outfile *f);
/* Writes a whole memory block atomically. */
strata_status strata_write_file_atomic(strata_context *ctx, const char *path, const void *data, size_t len);
/* Reads a whole file (refuses files over max_bytes with a message). Caller frees *out. */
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
strata_status strata_glb_read(strata_context *ctx, const char *path, strata_geo **out);
/* GLB: POSITION, NORMAL (computed when absent), TEXCOORD_0 (point or vertex "uv";
 * vertex uvs split points where they differ), COLOR_0 (from "Cd"), uint32 indices.
 * Polygons are triangulated. Output is deterministic byte for byte. */
strata_status strata_glb_write(strata_context *ctx, const strata_geo *g, const char *path);

/* Attribute conventions of the readers/writers: point "P", "N", "uv" (float x2),
 * "Cd" (float x3, linear 0..1). OBJ/GLB uvs and normals that differ per corner
 * become vertex attributes "uv" / "N". */

/* ---- PNG (libpng) ---- */
/* rgb: width*height*3 bytes, rows top to bottom. */
strata_status strata_png_write_rgb8(strata_context *ctx, const char *path, int width, int height,
                                    const unsigned char *rgb);
/* Reads 8 or 16-bit grey / RGB(A) PNG as float grey 0..1 (for heightmaps). Caller frees *out. */
strata_status strata_png_read_grey(strata_context *ctx, const char *path, int *width, int *height,
                                   float **out);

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
