/*
 * periporo/output.h — every file periporo writes: VTU/PVD for ParaView, JSON, CSV.
 *
 * Crash safety: every file is written to `<path>.tmp-<pid>` in the same directory, flushed
 * and fsync'ed, then renamed over `<path>` (rename is atomic on POSIX file systems), so a
 * crash or a full disk never leaves a torn file and never destroys the previous version.
 * On any write error the temporary is removed and PP_ERR_IO names the file and the reason.
 *
 * VTU: an UnstructuredGrid of vertex cells, one per point, binary "appended" raw data
 * (UInt64 headers, little endian), positions and vectors always 3 components (2D: z = 0).
 *
 * Thread-safety: functions are reentrant (no shared state); call them from one thread.
 */
#ifndef PERIPORO_OUTPUT_H
#define PERIPORO_OUTPUT_H

#include <stdio.h>

#include "periporo/points.h"
#include "periporo/state.h"

#ifdef __cplusplus
extern "C" {
#endif

/** A file being written under a temporary name. */
typedef struct {
  FILE *f;
  char path[1100];
  char tmp[1200];
} pp_outfile;

/** Open `path` for writing through a temporary name. */
int pp_out_open(const char *path, pp_outfile *of);

/** Flush, sync, close and rename into place; on failure the temporary is removed. */
int pp_out_commit(pp_outfile *of);

/** Abandon a file being written (removes the temporary); safe on a closed outfile. */
void pp_out_abort(pp_outfile *of);

/** Write a whole text file atomically. */
int pp_output_text(const char *path, const char *text);

/** Create a directory and its parents (like mkdir -p); an existing directory is fine. */
int pp_output_mkdir(const char *dir);

/** One point field for a VTU file: `ncomp` = 1 or 3 components of `n` doubles each. */
typedef struct {
  const char *name;
  int ncomp;
  const double *comp[3]; /**< component arrays; a NULL component is written as 0 */
} pp_field;

/** Write the point cloud with its fields as a VTU file. */
int pp_output_vtu(const char *path, const pp_points *p, const pp_field *fields, int nfields);

/** Write a PVD collection: `n` (time, file name relative to the PVD) pairs. */
int pp_output_pvd(const char *path, int n, const double *times, const char *const *files);

/* ---------------------------------------------------------------- checkpoints */

/*
 * A checkpoint file: the magic "PERIPORO-CKPT", the format version, a byte-order mark, a
 * fingerprint text (what the state belongs to; the caller compares it), then the parts
 * (name, size, bytes) and an FNV-1a 64 checksum of everything before it.  Written like
 * every other file: temporary name, fsync, rename.  Host byte order (the mark refuses a
 * file from a machine of the other order).
 */
int pp_checkpoint_write(const char *path, const char *fingerprint, const pp_state_part *parts,
                        int nparts);

typedef struct pp_checkpoint {
  unsigned char *buf;      /**< the whole file */
  size_t len;
  const char *fingerprint; /**< points into buf (NUL-terminated) */
  char path[1100];
} pp_checkpoint;

/** Read and verify a checkpoint (magic, version, byte order, checksum): PP_ERR_IO when it
 *  cannot be read, PP_ERR_INPUT when it is not a complete checkpoint of this format. */
int pp_checkpoint_read(const char *path, pp_checkpoint *c);
/** Address and size of part `name`, NULL when the checkpoint has none. */
const void *pp_checkpoint_find(const pp_checkpoint *c, const char *name, size_t *bytes);
/** Copy every part back into place: PP_ERR_INPUT when one is missing or of another size. */
int pp_checkpoint_restore(const pp_checkpoint *c, const pp_state_part *parts, int nparts);
void pp_checkpoint_free(pp_checkpoint *c);

/* ---------------------------------------------------------------- JSON text builder */

/** A growing JSON text (no I/O): build with the pp_json_* calls, then write it out. */
typedef struct {
  char *buf;
  size_t len, cap;
  int depth;
  int need_comma[32];
  int failed; /**< out of memory: every later call is a no-op */
} pp_json;

void pp_json_begin(pp_json *j);                 /**< start an object at top level */
void pp_json_key(pp_json *j, const char *key);  /**< next key in the current object */
void pp_json_object(pp_json *j);                /**< open a nested object (after a key) */
void pp_json_array(pp_json *j);                 /**< open an array (after a key) */
void pp_json_close(pp_json *j, char bracket);   /**< close with '}' or ']' */
void pp_json_num(pp_json *j, double v);         /**< %.17g, or null when not finite */
void pp_json_int(pp_json *j, long long v);
void pp_json_str(pp_json *j, const char *s);    /**< escaped string */
void pp_json_bool(pp_json *j, int v);
void pp_json_raw(pp_json *j, const char *text); /**< insert already-valid JSON */
/** Finish (closes the top object) and return the text (owned by j); NULL if out of memory. */
const char *pp_json_end(pp_json *j);
void pp_json_free(pp_json *j);

#ifdef __cplusplus
}
#endif
#endif
