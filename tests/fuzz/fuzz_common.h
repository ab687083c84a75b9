/* Shared helpers of the fuzz targets (tests/fuzz/fuzz_*.c); see docs/fuzzing.md.
 *
 * Each target keeps one strata_context for the whole process (created on the
 * first input) with a small memory cap, so a file that claims a huge size is
 * refused instead of allocated. Readers that only take a path get the input
 * through a per-process memfd (/proc/self/fd/N), or a temporary file under
 * /tmp when memfd_create is unavailable.
 *
 * What a reader accepts must be usable: fuzz_check_geo aborts (a crash for
 * libFuzzer and a failed replay test) when an accepted mesh has NaN/Inf
 * values, corners past the point count, broken face offsets or attribute
 * buffers of the wrong size. A refusal must come with a message. */
#ifndef STRATA_FUZZ_COMMON_H
#define STRATA_FUZZ_COMMON_H

#ifndef _GNU_SOURCE
#define _GNU_SOURCE /* memfd_create */
#endif
#include "core/core.h"
#include "geo/geo.h"
#include <fcntl.h>
#include <stdint.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/mman.h>
#include <unistd.h>

/* 256 MiB: enough for any seed a thousand times over; far below what a
 * hostile header can claim. */
#define FUZZ_MEMORY_CAP ((uint64_t)256 << 20)

int LLVMFuzzerTestOneInput(const uint8_t *data, size_t size);

static inline void fuzz_quiet(void *user, const char *msg) { (void)user; (void)msg; }

static inline strata_context *fuzz_context(void) {
    static strata_context *ctx;
    if (!ctx) {
        ctx = strata_context_new();
        if (!ctx) abort();
        strata_context_set_memory_cap(ctx, FUZZ_MEMORY_CAP);
        strata_context_set_threads(ctx, 1);
        /* readers warn about every ignored statement: keep the output readable */
        strata_context_set_warn(ctx, fuzz_quiet, NULL);
    }
    strata_clear_error(ctx);
    return ctx;
}

static inline void fuzz_fail(const char *target, const char *what) {
    fprintf(stderr, "%s: oracle failed: %s\n", target, what);
    fflush(stderr);
    abort();
}

static int fuzz_fd = -1;
static char fuzz_tmp_name[64];
static char fuzz_path_buf[80];

static inline void fuzz_remove_tmp(void) {
    if (fuzz_tmp_name[0]) unlink(fuzz_tmp_name);
}

/* Writes the input to the process's scratch file and returns a path a reader
 * can open. The path never changes during the process. */
static inline const char *fuzz_input_path(const uint8_t *data, size_t size) {
    if (fuzz_fd < 0) {
#ifdef MFD_CLOEXEC
        fuzz_fd = memfd_create("strata-fuzz", MFD_CLOEXEC);
#endif
        if (fuzz_fd >= 0) {
            snprintf(fuzz_path_buf, sizeof fuzz_path_buf, "/proc/self/fd/%d", fuzz_fd);
            if (access(fuzz_path_buf, R_OK) != 0) { close(fuzz_fd); fuzz_fd = -1; }
        }
        if (fuzz_fd < 0) {
            snprintf(fuzz_tmp_name, sizeof fuzz_tmp_name, "/tmp/strata-fuzz-%ld-XXXXXX", (long)getpid());
            fuzz_fd = mkstemp(fuzz_tmp_name);
            if (fuzz_fd < 0) { perror("strata fuzz: mkstemp"); abort(); }
            atexit(fuzz_remove_tmp);
            snprintf(fuzz_path_buf, sizeof fuzz_path_buf, "%s", fuzz_tmp_name);
        }
    }
    if (ftruncate(fuzz_fd, 0) != 0) { perror("strata fuzz: ftruncate"); abort(); }
    size_t done = 0;
    while (done < size) {
        ssize_t n = pwrite(fuzz_fd, data + done, size - done, (off_t)done);
        if (n <= 0) { perror("strata fuzz: pwrite"); abort(); }
        done += (size_t)n;
    }
    return fuzz_path_buf;
}

/* A refused input must say why, naming the file. */
static inline void fuzz_check_refusal(const char *target, strata_context *ctx, const char *path) {
    const char *msg = strata_last_error(ctx);
    if (!msg[0]) fuzz_fail(target, "refused without a message");
    if (path && !strstr(msg, path)) {
        fprintf(stderr, "%s: message: %s\n", target, msg);
        fuzz_fail(target, "the refusal message does not name the file");
    }
}

/* What a reader accepted must be a consistent, finite mesh. */
static inline void fuzz_check_geo(const char *target, const strata_geo *g) {
    if (!g) fuzz_fail(target, "STRATA_OK without a geometry");
    if (!strata_geo_P(g)) fuzz_fail(target, "no point attribute P");
    if (strata_geo_has_nonfinite(g, 1)) fuzz_fail(target, "accepted geometry has NaN or Inf values");
    const uint32_t *fs = strata_geo_face_start(g), *cp = strata_geo_corners(g);
    if (g->nfaces) {
        if (!fs || g->face_start->bytes < (g->nfaces + 1) * 4) fuzz_fail(target, "face_start too short");
        if (fs[0] != 0 || fs[g->nfaces] != g->ncorners) fuzz_fail(target, "face_start does not span the corners");
        for (size_t f = 0; f < g->nfaces; f++)
            if (fs[f + 1] < fs[f] + 3) fuzz_fail(target, "a face with fewer than 3 corners");
    }
    if (g->ncorners) {
        if (!cp || g->corner_point->bytes < g->ncorners * 4) fuzz_fail(target, "corner_point too short");
        for (size_t c = 0; c < g->ncorners; c++)
            if (cp[c] >= g->npoints) fuzz_fail(target, "a corner past the point count");
    }
    for (size_t i = 0; i < g->nattrs; i++) {
        const strata_attr *a = &g->attrs[i];
        if (a->components < 1 || a->components > 4) fuzz_fail(target, "attribute with bad component count");
        size_t want = strata_geo_count(g, a->cls) * (size_t)a->components * 4;
        if (!a->data || a->data->bytes != want) fuzz_fail(target, "attribute buffer size does not match its class");
    }
    /* reads every buffer, so a short one shows up under AddressSanitizer */
    uint64_t hash;
    (void)strata_geo_hash(NULL, g, &hash);
}

#endif
