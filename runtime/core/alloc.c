/* Allocation with a failure switch (the idea of Lua's ltests.c allocator), so
 * tests can prove that running out of memory is an error, not a crash. */
#include "core/core.h"
#include <stdlib.h>
#include <string.h>

static _Thread_local long fail_countdown; /* per thread: tests stay deterministic */
static _Thread_local int fail_sticky;     /* once failing, every later allocation fails too */

void strata_alloc_fail_after(long n) { fail_countdown = n; fail_sticky = 0; }
void strata_alloc_fail_from(long n) { fail_countdown = n; fail_sticky = n > 0; }

static int should_fail(void) {
    if (fail_countdown <= 0) return 0;
    if (fail_countdown == 1 && fail_sticky) return 1; /* stays at 1: fails until reset */
    return --fail_countdown == 0;
}

void *strata_malloc(size_t bytes) { return should_fail() ? NULL : malloc(bytes ? bytes : 1); }
void *strata_calloc(size_t n, size_t size) { return should_fail() ? NULL : calloc(n ? n : 1, size ? size : 1); }
void *strata_realloc(void *p, size_t bytes) { return should_fail() ? NULL : realloc(p, bytes ? bytes : 1); }
void strata_free(void *p) { free(p); }

int strata_mul_overflow(size_t a, size_t b, size_t *out) {
    if (a && b > (size_t)-1 / a) return -1;
    *out = a * b;
    return 0;
}

strata_buffer *strata_buffer_new(size_t bytes) {
    strata_buffer *b = strata_malloc(sizeof *b);
    if (!b) return NULL;
    b->data = strata_calloc(1, bytes ? bytes : 1);
    if (!b->data) { strata_free(b); return NULL; }
    b->refcount = 1;
    b->bytes = bytes;
    return b;
}

strata_buffer *strata_buffer_retain(strata_buffer *b) {
    if (b) __atomic_add_fetch(&b->refcount, 1, __ATOMIC_RELAXED);
    return b;
}

void strata_buffer_release(strata_buffer *b) {
    if (!b) return;
    if (__atomic_sub_fetch(&b->refcount, 1, __ATOMIC_ACQ_REL) == 0) {
        strata_free(b->data);
        strata_free(b);
    }
}

int strata_buffer_make_unique(strata_buffer **b) {
    if (__atomic_load_n(&(*b)->refcount, __ATOMIC_ACQUIRE) == 1) return 0;
    strata_buffer *c = strata_buffer_new((*b)->bytes);
    if (!c) return -1;
    memcpy(c->data, (*b)->data, (*b)->bytes);
    strata_buffer_release(*b);
    *b = c;
    return 0;
}

int strata_buffer_resize(strata_buffer **b, size_t bytes) {
    if (strata_buffer_make_unique(b)) return -1;
    void *p = strata_realloc((*b)->data, bytes ? bytes : 1);
    if (!p) return -1;
    if (bytes > (*b)->bytes) memset((char *)p + (*b)->bytes, 0, bytes - (*b)->bytes);
    (*b)->data = p;
    (*b)->bytes = bytes;
    return 0;
}
