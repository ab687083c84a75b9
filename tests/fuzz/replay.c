/* Replays saved inputs through one fuzz target without libFuzzer: links with
 * one tests/fuzz/fuzz_<reader>.c and feeds LLVMFuzzerTestOneInput every file
 * of the folders (or the files) named on the command line, in sorted order.
 * Names starting with '.' and README files are skipped. A crash or an oracle
 * failure aborts the process, which fails the ctest test; a missing argument
 * path is an error too. Prints "<n> inputs replayed" at the end.
 *
 * usage: fuzz_replay_<reader> DIR_OR_FILE...
 */
#define _POSIX_C_SOURCE 200809L
#include <dirent.h>
#include <stdint.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/stat.h>

int LLVMFuzzerTestOneInput(const uint8_t *data, size_t size);

static int replay_file(const char *path) {
    FILE *f = fopen(path, "rb");
    if (!f) { perror(path); return -1; }
    size_t cap = 4096, len = 0;
    unsigned char *buf = malloc(cap);
    if (!buf) { fclose(f); return -1; }
    for (;;) {
        if (len == cap) {
            unsigned char *nb = realloc(buf, cap * 2);
            if (!nb) { free(buf); fclose(f); return -1; }
            buf = nb;
            cap *= 2;
        }
        size_t n = fread(buf + len, 1, cap - len, f);
        len += n;
        if (n == 0) break;
    }
    int bad = ferror(f);
    fclose(f);
    if (bad) { fprintf(stderr, "%s: read error\n", path); free(buf); return -1; }
    /* libFuzzer hands over a buffer of exactly the input's size: copy so a
     * read past the end is as visible here as under the fuzzer */
    unsigned char *exact = malloc(len ? len : 1);
    if (!exact) { free(buf); return -1; }
    memcpy(exact, buf, len);
    free(buf);
    fprintf(stderr, "replay %s (%zu bytes)\n", path, len);
    LLVMFuzzerTestOneInput(exact, len);
    free(exact);
    return 0;
}

static int skipped(const char *name) {
    return name[0] == '.' || strncmp(name, "README", 6) == 0;
}

static int by_name(const void *a, const void *b) {
    return strcmp(*(char *const *)a, *(char *const *)b);
}

static int replay_dir(const char *dir, long *count) {
    DIR *d = opendir(dir);
    if (!d) { perror(dir); return -1; }
    char **names = NULL;
    size_t n = 0, cap = 0;
    struct dirent *e;
    int failed = 0;
    while ((e = readdir(d))) {
        if (skipped(e->d_name)) continue;
        if (n == cap) {
            cap = cap ? cap * 2 : 64;
            char **nn = realloc(names, cap * sizeof *names);
            if (!nn) { failed = 1; break; }
            names = nn;
        }
        size_t k = strlen(dir) + strlen(e->d_name) + 2;
        names[n] = malloc(k);
        if (!names[n]) { failed = 1; break; }
        snprintf(names[n], k, "%s/%s", dir, e->d_name);
        n++;
    }
    closedir(d);
    if (n) qsort(names, n, sizeof *names, by_name);
    for (size_t i = 0; i < n; i++) {
        struct stat st;
        if (!failed && stat(names[i], &st) == 0 && S_ISREG(st.st_mode)) {
            if (replay_file(names[i])) failed = 1;
            else (*count)++;
        }
        free(names[i]);
    }
    free(names);
    return failed ? -1 : 0;
}

int main(int argc, char **argv) {
    if (argc < 2) {
        fprintf(stderr, "usage: %s DIR_OR_FILE...\n", argv[0]);
        return 2;
    }
    long count = 0;
    int failed = 0;
    for (int i = 1; i < argc; i++) {
        struct stat st;
        if (stat(argv[i], &st) != 0) { perror(argv[i]); failed = 1; continue; }
        if (S_ISDIR(st.st_mode)) failed |= replay_dir(argv[i], &count) != 0;
        else if (replay_file(argv[i]) == 0) count++;
        else failed = 1;
    }
    printf("%ld inputs replayed\n", count);
    return failed ? 1 : 0;
}
