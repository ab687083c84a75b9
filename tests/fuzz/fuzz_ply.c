/* Fuzz target: the PLY reader (strata_ply_read), ASCII and binary. See docs/fuzzing.md. */
#include "fuzz_common.h"
#include "io/io.h"

int LLVMFuzzerTestOneInput(const uint8_t *data, size_t size) {
    strata_context *ctx = fuzz_context();
    const char *path = fuzz_input_path(data, size);
    strata_geo *g = NULL;
    strata_status s = strata_ply_read(ctx, path, &g);
    if (s == STRATA_OK) fuzz_check_geo("fuzz_ply", g);
    else if (g) fuzz_fail("fuzz_ply", "a refusal left a geometry in *out");
    else fuzz_check_refusal("fuzz_ply", ctx, path);
    strata_geo_release(g);
    return 0;
}
