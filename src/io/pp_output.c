/*
 * pp_output.c — atomic files, VTU/PVD writers and the JSON text builder (see output.h).
 */
#define _POSIX_C_SOURCE 200809L
#include "periporo/output.h"

#include <errno.h>
#include <math.h>
#include <stdarg.h>
#include <stdint.h>
#include <stdlib.h>
#include <string.h>
#include <sys/stat.h>
#include <unistd.h>

#include "periporo/error.h"

/* ------------------------------------------------------------------ atomic files */

int pp_out_open(const char *path, pp_outfile *of) {
  memset(of, 0, sizeof *of);
  PP_CHECK(strlen(path) < sizeof of->path, PP_ERR_IO, "%s: path too long", path);
  snprintf(of->path, sizeof of->path, "%s", path);
  snprintf(of->tmp, sizeof of->tmp, "%s.tmp-%ld", path, (long)getpid());
  of->f = fopen(of->tmp, "wb");
  PP_CHECK(of->f != NULL, PP_ERR_IO, "cannot write %s: %s; check that the output folder exists and is writable",
           of->tmp, strerror(errno));
  return 0;
}

void pp_out_abort(pp_outfile *of) {
  if (of->f) fclose(of->f);
  of->f = NULL;
  if (of->tmp[0]) remove(of->tmp);
  of->tmp[0] = '\0';
}

int pp_out_commit(pp_outfile *of) {
  int bad = ferror(of->f) != 0;
  int err = bad ? EIO : 0;
  if (!bad && fflush(of->f) != 0) bad = 1, err = errno;
  if (!bad && fsync(fileno(of->f)) != 0 && errno != EINVAL) bad = 1, err = errno;
  if (fclose(of->f) != 0 && !bad) bad = 1, err = errno;
  of->f = NULL;
  if (!bad && rename(of->tmp, of->path) != 0) bad = 1, err = errno;
  if (bad) {
    remove(of->tmp);
    return pp_error_set(PP_ERR_IO, __FILE__, __LINE__, __func__,
                        "cannot write %s: %s; free disk space or choose another output folder (-o)",
                        of->path, strerror(err ? err : EIO));
  }
  of->tmp[0] = '\0';
  return 0;
}

int pp_output_text(const char *path, const char *text) {
  pp_outfile of;
  PP_CALL(pp_out_open(path, &of));
  fputs(text, of.f);
  PP_CALL(pp_out_commit(&of));
  return 0;
}

int pp_output_mkdir(const char *dir) {
  char buf[1100];
  PP_CHECK(strlen(dir) < sizeof buf && dir[0], PP_ERR_IO, "bad output folder name '%s'", dir);
  snprintf(buf, sizeof buf, "%s", dir);
  for (char *q = buf + 1;; ++q) {
    int end = *q == '\0';
    if (*q == '/' || end) {
      *q = '\0';
      if (mkdir(buf, 0777) != 0 && errno != EEXIST)
        return pp_error_set(PP_ERR_IO, __FILE__, __LINE__, __func__,
                            "cannot create output folder %s: %s; choose another folder with -o",
                            buf, strerror(errno));
      if (end) break;
      *q = '/';
    }
  }
  struct stat st;
  PP_CHECK(stat(dir, &st) == 0 && S_ISDIR(st.st_mode), PP_ERR_IO,
           "output path %s exists and is not a folder; choose another with -o", dir);
  PP_CHECK(access(dir, W_OK) == 0, PP_ERR_IO,
           "output folder %s is not writable; choose another with -o", dir);
  return 0;
}

/* ------------------------------------------------------------------ checkpoints */

static const char CK_MAGIC[16] = "PERIPORO-CKPT";
#define CK_VERSION 1u
#define CK_BOM 0x01020304u
#define CK_NAME 32

static uint64_t fnv1a(uint64_t h, const void *data, size_t n) {
  const unsigned char *b = data;
  for (size_t k = 0; k < n; ++k) h = (h ^ b[k]) * 1099511628211ull;
  return h;
}

typedef struct {
  FILE *f;
  uint64_t h;
} ck_out;

static void ck_put(ck_out *o, const void *data, size_t n) {
  if (n == 0) return;
  fwrite(data, 1, n, o->f);
  o->h = fnv1a(o->h, data, n);
}

int pp_checkpoint_write(const char *path, const char *fingerprint, const pp_state_part *parts,
                        int nparts) {
  pp_outfile of;
  PP_CALL(pp_out_open(path, &of));
  ck_out o = {of.f, 14695981039346656037ull};
  const uint32_t head[3] = {CK_VERSION, CK_BOM, (uint32_t)nparts};
  const uint64_t flen = strlen(fingerprint) + 1;
  ck_put(&o, CK_MAGIC, sizeof CK_MAGIC);
  ck_put(&o, head, sizeof head);
  ck_put(&o, &flen, sizeof flen);
  ck_put(&o, fingerprint, flen);
  for (int k = 0; k < nparts; ++k) {
    char name[CK_NAME] = {0};
    snprintf(name, sizeof name, "%s", parts[k].name);
    const uint64_t bytes = parts[k].bytes;
    ck_put(&o, name, sizeof name);
    ck_put(&o, &bytes, sizeof bytes);
    ck_put(&o, parts[k].data, parts[k].bytes);
  }
  const uint64_t sum = o.h;
  fwrite(&sum, sizeof sum, 1, of.f);
  return pp_out_commit(&of);
}

void pp_checkpoint_free(pp_checkpoint *c) {
  free(c->buf);
  c->buf = NULL;
  c->len = 0;
  c->fingerprint = NULL;
}

static int ck_bad(const char *path, const char *what) {
  return pp_error_set(PP_ERR_INPUT, __FILE__, __LINE__, __func__,
                      "%s:1:1: not a usable checkpoint (%s); restart from an earlier copy or start "
                      "the run again without --restart",
                      path, what);
}

int pp_checkpoint_read(const char *path, pp_checkpoint *c) {
  memset(c, 0, sizeof *c);
  snprintf(c->path, sizeof c->path, "%s", path);
  FILE *f = fopen(path, "rb");
  PP_CHECK(f != NULL, PP_ERR_IO, "cannot read the checkpoint %s: %s; give the results folder of "
           "a run that wrote one (--restart DIR)", path, strerror(errno));
  int rc = 0;
  long len = -1;
  if (fseek(f, 0, SEEK_END) == 0) len = ftell(f);
  if (len < 0 || fseek(f, 0, SEEK_SET) != 0) {
    fclose(f);
    return pp_error_set(PP_ERR_IO, __FILE__, __LINE__, __func__, "cannot read %s: %s", path,
                        strerror(errno));
  }
  const size_t minlen = sizeof CK_MAGIC + 3 * sizeof(uint32_t) + 2 * sizeof(uint64_t);
  if ((size_t)len < minlen) {
    fclose(f);
    return ck_bad(path, "too short");
  }
  rc = pp_alloc((size_t)len, 1, (void **)&c->buf, "checkpoint");
  if (rc == 0 && fread(c->buf, 1, (size_t)len, f) != (size_t)len)
    rc = pp_error_set(PP_ERR_IO, __FILE__, __LINE__, __func__, "cannot read %s: %s", path,
                      strerror(errno));
  fclose(f);
  if (rc < 0) {
    pp_checkpoint_free(c);
    return rc;
  }
  c->len = (size_t)len;
  uint32_t head[3];
  uint64_t flen, sum;
  memcpy(head, c->buf + sizeof CK_MAGIC, sizeof head);
  memcpy(&flen, c->buf + sizeof CK_MAGIC + sizeof head, sizeof flen);
  memcpy(&sum, c->buf + c->len - sizeof sum, sizeof sum);
  const char *why = NULL;
  if (memcmp(c->buf, CK_MAGIC, sizeof CK_MAGIC) != 0) why = "no checkpoint header";
  else if (head[1] != CK_BOM) why = "written on a machine of the other byte order";
  else if (head[0] != CK_VERSION) why = "written by another version of periporo";
  else if (fnv1a(14695981039346656037ull, c->buf, c->len - sizeof sum) != sum)
    why = "the checksum does not match: the file is damaged";
  else if (flen == 0 || flen > c->len - minlen ||
           c->buf[sizeof CK_MAGIC + sizeof head + sizeof flen + flen - 1] != '\0')
    why = "bad fingerprint";
  if (why) {
    pp_checkpoint_free(c);
    return ck_bad(path, why);
  }
  c->fingerprint = (const char *)c->buf + sizeof CK_MAGIC + sizeof head + sizeof flen;
  return 0;
}

const void *pp_checkpoint_find(const pp_checkpoint *c, const char *name, size_t *bytes) {
  if (!c->buf) return NULL;
  uint32_t head[3];
  uint64_t flen;
  memcpy(head, c->buf + sizeof CK_MAGIC, sizeof head);
  memcpy(&flen, c->buf + sizeof CK_MAGIC + sizeof head, sizeof flen);
  size_t at = sizeof CK_MAGIC + sizeof head + sizeof flen + flen;
  const size_t end = c->len - sizeof(uint64_t);
  for (uint32_t k = 0; k < head[2]; ++k) {
    if (at + CK_NAME + sizeof(uint64_t) > end) return NULL;
    uint64_t n;
    memcpy(&n, c->buf + at + CK_NAME, sizeof n);
    const size_t data = at + CK_NAME + sizeof n;
    if (n > end - data) return NULL;
    if (strncmp((const char *)c->buf + at, name, CK_NAME) == 0) {
      if (bytes) *bytes = (size_t)n;
      return c->buf + data;
    }
    at = data + (size_t)n;
  }
  return NULL;
}

int pp_checkpoint_restore(const pp_checkpoint *c, const pp_state_part *parts, int nparts) {
  for (int k = 0; k < nparts; ++k) {
    size_t n = 0;
    const void *d = pp_checkpoint_find(c, parts[k].name, &n);
    if (!d || n != parts[k].bytes)
      return pp_error_set(PP_ERR_INPUT, __FILE__, __LINE__, __func__,
                          "%s:1:1: the checkpoint %s part '%s' (%zu bytes, %zu expected); restart "
                          "with the scene and --set options the run was started with",
                          c->path, d ? "has a different" : "lacks the", parts[k].name, n,
                          parts[k].bytes);
    if (n) memcpy(parts[k].data, d, n);
  }
  return 0;
}

/* ------------------------------------------------------------------ VTU */

/* Appended-data block: UInt64 byte count, then the bytes. */
static void block_header(FILE *f, uint64_t bytes) { fwrite(&bytes, sizeof bytes, 1, f); }

int pp_output_vtu(const char *path, const pp_points *p, const pp_field *fields, int nfields) {
  pp_outfile of;
  PP_CALL(pp_out_open(path, &of));
  FILE *f = of.f;
  const uint64_t n = (uint64_t)p->n;
  uint64_t off = 0;
  fprintf(f,
          "<?xml version=\"1.0\"?>\n"
          "<VTKFile type=\"UnstructuredGrid\" version=\"1.0\" byte_order=\"LittleEndian\" "
          "header_type=\"UInt64\">\n<UnstructuredGrid>\n<Piece NumberOfPoints=\"%llu\" "
          "NumberOfCells=\"%llu\">\n",
          (unsigned long long)n, (unsigned long long)n);
  fprintf(f, "<PointData>\n");
  for (int k = 0; k < nfields; ++k) {
    fprintf(f,
            "<DataArray type=\"Float64\" Name=\"%s\" NumberOfComponents=\"%d\" format=\"appended\" "
            "offset=\"%llu\"/>\n",
            fields[k].name, fields[k].ncomp == 1 ? 1 : 3, (unsigned long long)off);
    off += 8 + n * 8 * (fields[k].ncomp == 1 ? 1u : 3u);
  }
  fprintf(f, "</PointData>\n<Points>\n");
  fprintf(f,
          "<DataArray type=\"Float64\" NumberOfComponents=\"3\" format=\"appended\" "
          "offset=\"%llu\"/>\n</Points>\n",
          (unsigned long long)off);
  off += 8 + n * 24;
  fprintf(f, "<Cells>\n");
  fprintf(f, "<DataArray type=\"Int64\" Name=\"connectivity\" format=\"appended\" offset=\"%llu\"/>\n",
          (unsigned long long)off);
  off += 8 + n * 8;
  fprintf(f, "<DataArray type=\"Int64\" Name=\"offsets\" format=\"appended\" offset=\"%llu\"/>\n",
          (unsigned long long)off);
  off += 8 + n * 8;
  fprintf(f, "<DataArray type=\"UInt8\" Name=\"types\" format=\"appended\" offset=\"%llu\"/>\n",
          (unsigned long long)off);
  fprintf(f, "</Cells>\n</Piece>\n</UnstructuredGrid>\n<AppendedData encoding=\"raw\">\n_");

  /* data blocks, in the order of the offsets above */
  double v3[3];
  for (int k = 0; k < nfields; ++k) {
    int nc = fields[k].ncomp == 1 ? 1 : 3;
    block_header(f, n * 8 * (uint64_t)nc);
    for (uint64_t i = 0; i < n; ++i) {
      for (int c = 0; c < nc; ++c) v3[c] = fields[k].comp[c] ? fields[k].comp[c][i] : 0.0;
      fwrite(v3, sizeof(double), (size_t)nc, f);
    }
  }
  block_header(f, n * 24);
  for (uint64_t i = 0; i < n; ++i) {
    for (int c = 0; c < 3; ++c) v3[c] = c < p->dim ? p->x[c][i] : 0.0;
    fwrite(v3, sizeof(double), 3, f);
  }
  block_header(f, n * 8);
  for (uint64_t i = 0; i < n; ++i) {
    int64_t c = (int64_t)i;
    fwrite(&c, sizeof c, 1, f);
  }
  block_header(f, n * 8);
  for (uint64_t i = 0; i < n; ++i) {
    int64_t c = (int64_t)i + 1;
    fwrite(&c, sizeof c, 1, f);
  }
  block_header(f, n);
  for (uint64_t i = 0; i < n; ++i) fputc(1, f); /* VTK_VERTEX */
  fprintf(f, "\n</AppendedData>\n</VTKFile>\n");
  PP_CALL(pp_out_commit(&of));
  return 0;
}

int pp_output_pvd(const char *path, int n, const double *times, const char *const *files) {
  pp_outfile of;
  PP_CALL(pp_out_open(path, &of));
  fprintf(of.f,
          "<?xml version=\"1.0\"?>\n<VTKFile type=\"Collection\" version=\"1.0\">\n<Collection>\n");
  for (int k = 0; k < n; ++k)
    fprintf(of.f, "<DataSet timestep=\"%.17g\" part=\"0\" file=\"%s\"/>\n", times[k], files[k]);
  fprintf(of.f, "</Collection>\n</VTKFile>\n");
  PP_CALL(pp_out_commit(&of));
  return 0;
}

/* ------------------------------------------------------------------ JSON builder */

static void put(pp_json *j, const char *s, size_t len) {
  if (j->failed) return;
  if (j->len + len + 1 > j->cap) {
    size_t cap = j->cap ? j->cap : 1024;
    while (j->len + len + 1 > cap) cap *= 2;
    char *b = realloc(j->buf, cap);
    if (!b) {
      j->failed = 1;
      return;
    }
    j->buf = b;
    j->cap = cap;
  }
  memcpy(j->buf + j->len, s, len);
  j->len += len;
  j->buf[j->len] = '\0';
}

static void puts_(pp_json *j, const char *s) { put(j, s, strlen(s)); }

static void putf(pp_json *j, const char *fmt, ...) __attribute__((format(printf, 2, 3)));
static void putf(pp_json *j, const char *fmt, ...) {
  char tmp[64];
  va_list ap;
  va_start(ap, fmt);
  int k = vsnprintf(tmp, sizeof tmp, fmt, ap);
  va_end(ap);
  if (k > 0) put(j, tmp, (size_t)k < sizeof tmp ? (size_t)k : sizeof tmp - 1);
}

/* Escaped string body, quotes included. */
static void put_escaped(pp_json *j, const char *s) {
  puts_(j, "\"");
  for (const unsigned char *c = (const unsigned char *)s; c && *c; ++c) {
    if (*c == '"' || *c == '\\') {
      char e[2] = {'\\', (char)*c};
      put(j, e, 2);
    } else if (*c < 0x20) {
      putf(j, "\\u%04x", *c);
    } else {
      put(j, (const char *)c, 1);
    }
  }
  puts_(j, "\"");
}

/* Before any value: right after a key nothing; inside an array a comma between items.
 * need_comma[depth] counts the items of the container at that depth; after_key is the
 * top bit. */
#define AFTER_KEY 0x40000000
static void value_prefix(pp_json *j) {
  int *st = &j->need_comma[j->depth];
  if (*st & AFTER_KEY) {
    *st &= ~AFTER_KEY;
    return;
  }
  if (*st > 0) puts_(j, ", ");
  ++*st;
}

void pp_json_begin(pp_json *j) {
  memset(j, 0, sizeof *j);
  puts_(j, "{");
  j->depth = 1;
}

void pp_json_key(pp_json *j, const char *key) {
  int *st = &j->need_comma[j->depth];
  if (*st > 0) puts_(j, ",");
  ++*st;
  puts_(j, "\n");
  for (int d = 0; d < j->depth; ++d) puts_(j, "  ");
  put_escaped(j, key);
  puts_(j, ": ");
  *st |= AFTER_KEY;
}

static void open_(pp_json *j, const char *br) {
  value_prefix(j);
  puts_(j, br);
  if (j->depth < 31) j->depth++;
  j->need_comma[j->depth] = 0;
}

void pp_json_object(pp_json *j) { open_(j, "{"); }
void pp_json_array(pp_json *j) { open_(j, "["); }

void pp_json_close(pp_json *j, char bracket) {
  if (bracket == '}' && j->need_comma[j->depth] > 0) {
    puts_(j, "\n");
    for (int d = 0; d < j->depth - 1; ++d) puts_(j, "  ");
  }
  if (j->depth > 0) j->depth--;
  put(j, &bracket, 1);
}

void pp_json_num(pp_json *j, double v) {
  value_prefix(j);
  if (isfinite(v)) putf(j, "%.17g", v);
  else puts_(j, "null");
}

void pp_json_int(pp_json *j, long long v) {
  value_prefix(j);
  putf(j, "%lld", v);
}

void pp_json_bool(pp_json *j, int v) {
  value_prefix(j);
  puts_(j, v ? "true" : "false");
}

void pp_json_raw(pp_json *j, const char *text) {
  value_prefix(j);
  puts_(j, text);
}

void pp_json_str(pp_json *j, const char *s) {
  value_prefix(j);
  put_escaped(j, s ? s : "");
}

const char *pp_json_end(pp_json *j) {
  while (j->depth > 0) pp_json_close(j, '}');
  puts_(j, "\n");
  return j->failed ? NULL : j->buf;
}

void pp_json_free(pp_json *j) {
  free(j->buf);
  memset(j, 0, sizeof *j);
}
