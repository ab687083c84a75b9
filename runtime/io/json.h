/*
 * A small, strict, bounded JSON reader (RFC 8259) and a growable text buffer
 * for writing JSON, shared by the glTF reader/writer and later exporters.
 *
 * Reading: strata_json_parse builds a tree of strata_json values. Every value
 * remembers the byte offset where it starts, so callers can report semantic
 * errors ("accessor 3: byteOffset past the buffer") at a byte position.
 * Limits: nesting depth STRATA_JSON_MAX_DEPTH; the number of values can never
 * exceed the input size (each takes at least one byte), so memory stays
 * proportional to the input. Strings must be valid UTF-8 (escapes included;
 * lone surrogates are refused). Duplicate object keys are accepted and the
 * first one wins in strata_json_get (RFC 8259 section 4 leaves this open).
 * Lookups: an object with more than a few members gets a sorted index of its
 * keys when it is parsed (a stable merge sort, so equal keys stay in file
 * order), and strata_json_get binary-searches it: O(log n) string comparisons,
 * so readers that look keys up per primitive stay near linear in the file
 * size whatever padding a file carries. Parsing polls strata_check_stop and
 * counts its nodes and indexes against the memory cap (strata_check_memory).
 *
 * Writing: strata_strbuf appends text; numbers go through the locale-independent
 * strata_format_float / strata_format_double.
 */
#ifndef STRATA_JSON_H
#define STRATA_JSON_H

#include "core/core.h"
#include <stddef.h>
#include <stdint.h>

#ifdef __cplusplus
extern "C" {
#endif

#define STRATA_JSON_MAX_DEPTH 128

typedef enum strata_json_type {
    STRATA_JSON_NULL = 0,
    STRATA_JSON_BOOL,
    STRATA_JSON_NUMBER,
    STRATA_JSON_STRING,
    STRATA_JSON_ARRAY,
    STRATA_JSON_OBJECT
} strata_json_type;

typedef struct strata_json strata_json;
struct strata_json {
    strata_json_type type;
    size_t offset;        /* byte offset of the value (plus the parse's base offset) */
    int boolean;          /* BOOL */
    double number;        /* NUMBER (always finite) */
    char *string;         /* STRING: NUL-terminated UTF-8 (may contain escaped NULs; see length) */
    size_t length;        /* STRING: bytes; ARRAY / OBJECT: number of items */
    strata_json *items;   /* ARRAY items / OBJECT values */
    char **keys;          /* OBJECT keys (NUL-terminated), parallel to items */
    size_t *order;        /* OBJECT with more than a few keys: item indices sorted by key
                             (strcmp), equal keys by index; NULL for small objects */
};

/* Parses text[0..len) as one JSON value (surrounding whitespace allowed).
 * `what` (usually the file path) and `base_offset` (where the text starts in
 * the file) are used in error messages: "<what>: offset N: <message>".
 * On success *out is a tree the caller frees with strata_json_free. */
strata_status strata_json_parse(strata_context *ctx, const char *what, const char *text, size_t len,
                                size_t base_offset, strata_json **out);
void strata_json_free(strata_json *v);

/* Member of an object (NULL when v is not an object or the key is absent). */
const strata_json *strata_json_get(const strata_json *v, const char *key);
/* Testing: key comparisons strata_json_get made on this thread so far, so a
 * test can bound lookup work without timing it. */
uint64_t strata_json_lookup_comparisons(void);
/* Item i of an array (NULL when out of range or not an array). */
const strata_json *strata_json_at(const strata_json *v, size_t i);
/* 1 and *out when v is a number that is an integer in [0, max]; otherwise 0. */
int strata_json_uint(const strata_json *v, uint64_t max, uint64_t *out);
/* The string of a STRING value, or NULL. */
const char *strata_json_str(const strata_json *v);

/* ---- writing ---- */
typedef struct strata_strbuf {
    char *data;
    size_t len, cap;
    int failed;  /* set when an allocation failed; later appends are ignored */
} strata_strbuf;

void strata_strbuf_init(strata_strbuf *b);
void strata_strbuf_free(strata_strbuf *b);
void strata_strbuf_append(strata_strbuf *b, const void *data, size_t len);
void strata_strbuf_puts(strata_strbuf *b, const char *s);
void strata_strbuf_printf(strata_strbuf *b, const char *fmt, ...)
#if defined(__GNUC__)
    __attribute__((format(printf, 2, 3)))
#endif
    ;
/* Appends a float / double with '.' whatever the locale (non-finite -> 0). */
void strata_strbuf_float(strata_strbuf *b, float v);
void strata_strbuf_double(strata_strbuf *b, double v);
/* Appends s as a quoted JSON string with the required escapes (RFC 8259 section 7). */
void strata_strbuf_json_string(strata_strbuf *b, const char *s);

#ifdef __cplusplus
}
#endif
#endif
