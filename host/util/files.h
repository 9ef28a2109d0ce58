/* The one writer of output files (results, pictures, checkpoints). */
#ifndef POLMC_FILES_H
#define POLMC_FILES_H

#include <stddef.h>

/* Writes text to an output path; 0 on success, else a message in err.
 * "-" is standard output; a path that exists and is not a regular file (a
 * device, a FIFO, a symlink to one) is written in place; otherwise the file
 * (a symlink's resolved target, so that the link stays a link) is replaced
 * atomically: written to FILE.tmp next to it, flushed, renamed onto it, and the directory
 * flushed. */
int polmc_write_file_atomic(const char *path, const char *text, char *err, size_t errlen);
/* The same for len bytes of data (a PNG). */
int polmc_write_bytes_atomic(const char *path, const void *data, size_t len, char *err,
                             size_t errlen);

/* Before a run: can path be written as above?  Its missing folders are
 * created (every output alike, as --plot makes its folder).  0, or −1 with
 * a message. */
int polmc_check_output_path(const char *path, char *err, size_t errlen);

/* mkdir -p dir; −1 with "WHAT: cannot create DIR: reason". */
int polmc_make_dirs(const char *dir, const char *what, char *err, size_t errlen);

/* Whether two output paths name one file: the same file where both exist
 * (also through a symlink or a hard link), else the same path once their
 * folders are resolved (./F and F, a symlinked folder).  "-" is no file. */
int polmc_files_same(const char *a, const char *b);

#endif
