/* Fuzz target: the binary glTF reader (strata_glb_read). See docs/fuzzing.md.
 *
 * A GLB header states the file length, and the reader refuses any file whose
 * length differs, so almost every mutation that inserts or removes bytes
 * would stop at that check. Inputs whose size is a multiple of 4 (every valid
 * GLB is) therefore get the header's length field set to the input size
 * before reading; other sizes are read exactly as given, which keeps the
 * length check itself covered. */
#include "fuzz_common.h"
#include "io/io.h"

int LLVMFuzzerTestOneInput(const uint8_t *data, size_t size) {
    strata_context *ctx = fuzz_context();
    const char *path;
    if (size >= 12 && size % 4 == 0 && size <= UINT32_MAX) {
        uint8_t *copy = malloc(size);
        if (!copy) abort();
        memcpy(copy, data, size);
        for (int i = 0; i < 4; i++) copy[8 + i] = (uint8_t)(size >> (8 * i));
        path = fuzz_input_path(copy, size);
        free(copy);
    } else {
        path = fuzz_input_path(data, size);
    }
    strata_geo *g = NULL;
    strata_status s = strata_glb_read(ctx, path, &g);
    if (s == STRATA_OK) fuzz_check_geo("fuzz_glb", g);
    else if (g) fuzz_fail("fuzz_glb", "a refusal left a geometry in *out");
    else fuzz_check_refusal("fuzz_glb", ctx, path);
    strata_geo_release(g);
    return 0;
}
