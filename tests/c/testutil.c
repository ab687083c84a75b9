#include "testutil.h"
#include <stdlib.h>
#include <string.h>
#include <sys/stat.h>
#include <unistd.h>

int strata_test_passed, strata_test_failed;

#ifndef STRATA_TEST_TMP
#define STRATA_TEST_TMP "/tmp/strata-test"
#endif

static void mkdirs(const char *path) {
    char buf[1024];
    snprintf(buf, sizeof buf, "%s", path);
    for (char *p = buf + 1; *p; p++)
        if (*p == '/') { *p = 0; mkdir(buf, 0777); *p = '/'; }
    mkdir(buf, 0777);
}

const char *test_path(const char *name) {
    static char paths[16][1024];
    static int next;
    char dir[900];
    snprintf(dir, sizeof dir, "%s/c-%ld", STRATA_TEST_TMP, (long)getpid());
    mkdirs(dir);
    char *out = paths[next++ % 16];
    snprintf(out, 1024, "%s/%s", dir, name);
    return out;
}

const char *test_write(const char *name, const void *data, size_t len) {
    const char *p = test_path(name);
    /* a fresh file, not a truncated one: ext4 flushes truncated files on close
     * (auto_da_alloc), which makes thousands of rewrites take seconds */
    remove(p);
    FILE *f = fopen(p, "wb");
    if (!f) { perror(p); exit(2); }
    fwrite(data, 1, len, f);
    fclose(f);
    return p;
}

int test_finish(void) {
    printf("%d passed, %d failed\n", strata_test_passed, strata_test_failed);
    return strata_test_failed ? 1 : 0;
}
