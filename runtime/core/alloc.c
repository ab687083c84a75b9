/* Allocation with a failure switch (the idea of Lua's ltests.c allocator), so
 * tests can prove that running out of memory is an error, not a crash. */
#define _DEFAULT_SOURCE /* madvise, MADV_HUGEPAGE */
#include "core/core.h"
#include <stdint.h>
#include <stdlib.h>
#include <string.h>
#include <sys/mman.h>

static _Thread_local long fail_countdown; /* per thread: tests stay deterministic */
static _Thread_local int fail_sticky;     /* once failing, every later allocation fails too */

void strata_alloc_fail_after(long n) { fail_countdown = n; fail_sticky = 0; }
void strata_alloc_fail_from(long n) { fail_countdown = n; fail_sticky = n > 0; }

static int should_fail(void) {
    if (fail_countdown <= 0) return 0;
    if (fail_countdown == 1 && fail_sticky) return 1; /* stays at 1: fails until reset */
    return --fail_countdown == 0;
}

/* Large blocks ask for transparent huge pages. A 1 km level's grids and
 * reduction arrays are hundreds of MB touched once each; with 4 KiB pages a
 * fifth to a third of some stages went to the kernel's page faults (perf:
 * clear_page_erms and the fault path on top of canyon-1000's stamp and UV
 * stages), and a fault is dear on a virtual machine. glibc serves blocks
 * this large from their own mappings, so the 2 MiB-aligned inside of the
 * block is ours to advise; with THP set to "madvise" (Debian's default) the
 * kernel then backs it with huge pages as it is touched. Contents and
 * results do not change; only the faults do. canyon-1000: 13.9 s -> 12.3 s
 * back to back when this was glibc's glibc.malloc.hugetlb=1 (which needs a
 * restart of the process to take effect, 0.1 s a run); the advice here gives
 * the same (11.4-13.4 s against 12.0-12.8 s with the restart). */
#define HUGE_MIN ((size_t)4 << 20)
#define HUGE_PAGE ((uintptr_t)2 << 20)
static int huge_off = -1; /* STRATA_HUGEPAGES=0: no advice (to compare, or to rule it out) */
static void *advise_huge(void *p, size_t bytes) {
#ifdef MADV_HUGEPAGE
    if (huge_off < 0) { /* a benign race: every thread computes the same value */
        const char *e = getenv("STRATA_HUGEPAGES");
        huge_off = e && e[0] == '0';
    }
    if (p && bytes >= HUGE_MIN && !huge_off) {
        uintptr_t a = ((uintptr_t)p + HUGE_PAGE - 1) & ~(HUGE_PAGE - 1);
        uintptr_t b = ((uintptr_t)p + bytes) & ~(HUGE_PAGE - 1);
        if (b > a) madvise((void *)a, b - a, MADV_HUGEPAGE); /* advice only: a failure changes nothing */
    }
#else
    (void)bytes;
#endif
    return p;
}

void *strata_malloc(size_t bytes) { return should_fail() ? NULL : advise_huge(malloc(bytes ? bytes : 1), bytes); }
void *strata_calloc(size_t n, size_t size) {
    if (should_fail()) return NULL;
    size_t total;
    return advise_huge(calloc(n ? n : 1, size ? size : 1), strata_mul_overflow(n, size, &total) ? 0 : total);
}
void *strata_realloc(void *p, size_t bytes) {
    return should_fail() ? NULL : advise_huge(realloc(p, bytes ? bytes : 1), bytes);
}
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
