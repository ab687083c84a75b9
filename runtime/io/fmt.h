/*
 * Fast, locale-independent number formatting for the text writers.
 *
 * strata_fmt_f32 writes the shortest decimal that reads back (strtof, or any
 * correctly rounding reader) to the same float32, bit for bit; among the
 * shortest it picks the one nearest to the float (ties to an even last
 * digit). The digits come from the interval method of Ulf Adams, "Ryu: fast
 * float-to-string conversion" (PLDI 2018); runtime/io/fmt.c says how the
 * interval bounds are computed.
 *
 * Text format (like printf's "%g" with 9 significant digits, minus its
 * padding, so never longer than "%.9g"):
 *  - plain notation while the leading digit's decimal exponent X is in
 *    -4 <= X <= 8: "0", "1", "100", "0.25", "-12.5", "0.0001", "123456790";
 *  - otherwise d[.ddd]e<sign><at least two digits>, as "%g" writes it:
 *    "1e-07", "3.4028235e+38", "1.4e-45", "1e+09";
 *  - no trailing zeros after a '.', and no '.' without digits after it;
 *  - "-0" for negative zero (reads back as -0.0f);
 *  - always '.' as the decimal mark, whatever the process locale.
 * NaN and infinities are not numbers in any strata file; the writers refuse
 * them before formatting (strata_fmt_f32 writes "0" for them, never "nan").
 */
#ifndef STRATA_IO_FMT_H
#define STRATA_IO_FMT_H

#include <stddef.h>
#include <stdint.h>

#ifdef __cplusplus
extern "C" {
#endif

/* Buffer sizes including the terminating NUL: "-1.23456789e-38" is the
 * longest float (15 characters); 18446744073709551615 the longest uint64. */
#define STRATA_FMT_F32_MAX 16
#define STRATA_FMT_U64_MAX 21

/* Writes the shortest round-trip text of v (format above) and a NUL into buf
 * (at least STRATA_FMT_F32_MAX bytes); returns the length without the NUL.
 * Thread-safe, no allocation, about 20-40 ns. */
size_t strata_fmt_f32(char *buf, float v);

/* Writes v in decimal (no sign, no leading zeros) and a NUL into buf (at
 * least STRATA_FMT_U64_MAX bytes); returns the length without the NUL. */
size_t strata_fmt_u64(char *buf, uint64_t v);

#ifdef __cplusplus
}
#endif
#endif
