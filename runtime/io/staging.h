/*
 * strata output transaction: a run writes its outputs into a staging folder
 * beside the output folder, and the complete set replaces the old folder in
 * one step when the whole run succeeded. A failed, stopped or killed run
 * leaves the previous outputs exactly as they were, never a mix.
 *
 *   strata_staging *st;
 *   if (strata_staging_begin(ctx, "out/level", recipe_dir, &st) != STRATA_OK) ... message in ctx
 *   ... write files under strata_staging_dir(st) ...
 *   strata_staging_commit(ctx, st);   or   strata_staging_abort(st);
 *
 * Layout, for an output folder parent/name:
 *   parent/.name.staging-PID   the new outputs while the run writes them
 *   parent/.name.old-PID       the old outputs, set aside by the two-rename
 *                              fallback (file systems without RENAME_EXCHANGE)
 *   parent/name/.strata-outputs  the manifest: one relative path a line, the
 *                              files strata wrote, sorted
 * Files in the old folder that are not in its manifest (a designer's notes, a
 * folder another tool fills) are carried into the new one as hard links;
 * strata's own files of the last run that this run did not write go.
 *
 * Messages name the folder as given, worded for the command line ("--out
 * DIR: ..."), since that is where it comes from. No Lua here: the host
 * (runtime/lua/host.c) only calls these.
 */
#ifndef STRATA_IO_STAGING_H
#define STRATA_IO_STAGING_H

#include "core/core.h"

#ifdef __cplusplus
extern "C" {
#endif

typedef struct strata_staging strata_staging;

/* Starts a transaction for the output folder out_dir (relative to the working
 * folder, or absolute; created with its parents when missing). recipe_dir,
 * when not NULL, is the real folder of the recipe.
 * Refused with STRATA_ERR_INVALID (nothing written), the message naming
 * out_dir: an empty name, ".", "..", the root folder, an existing file, the
 * working folder or one of its ancestors, recipe_dir or one of its ancestors
 * (the output folder is replaced as a whole), a parent that cannot be created
 * or a path too long.
 * Then clears what runs killed outright left for this folder: staging folders
 * of dead processes are removed, an old folder set aside by a dead process is
 * put back when the output folder is missing (else removed), and inside the
 * output folder temporary files and ".staging-PID" folders of dead processes
 * are removed. Last, makes the staging folder (STRATA_ERR_IO when it cannot
 * be made: "DIR: cannot create the output folder: ...").
 * On success *out is the transaction; end it with exactly one of
 * strata_staging_commit or strata_staging_abort. */
strata_status strata_staging_begin(strata_context *ctx, const char *out_dir, const char *recipe_dir,
                                   strata_staging **out);

/* The staging folder, absolute: where this run writes its outputs. Valid
 * until the transaction ends. */
const char *strata_staging_dir(const strata_staging *st);
/* The output folder, absolute and resolved. Valid until the transaction ends. */
const char *strata_staging_out(const strata_staging *st);

/* Writes the manifest into the staging folder, carries the old folder's
 * foreign files over, and swaps the staging folder into place with one
 * renameat2(RENAME_EXCHANGE) (two renames where the file system lacks it);
 * the old outputs are then removed. A stop requested before the swap
 * (strata_stop_requested) commits nothing: STRATA_ERR_INTERRUPTED. On any
 * failure the previous outputs are as they were and the staging folder is
 * removed, as by strata_staging_abort. Ends the transaction and frees st
 * whatever the result. */
strata_status strata_staging_commit(strata_context *ctx, strata_staging *st);

/* Ends the transaction without committing: removes the staging folder, and
 * the output folder when it did not exist before begin and is empty; the
 * previous outputs stay as they were. Frees st; NULL is a no-op. */
void strata_staging_abort(strata_staging *st);

#ifdef __cplusplus
}
#endif
#endif
