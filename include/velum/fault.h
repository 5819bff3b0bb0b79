/* SPDX-License-Identifier: MIT */
/* velum/fault.h: fault injection at numbered sites, as SQLite's sqlite3FaultSim.
 *
 * Each site is a kind of call that can fail in the field (an allocation, an HDF5 file create,
 * write or close, a file write, fsync or rename, an SQLite prepare, step or commit). The code at a site asks vl_fault_sim(site)
 * first and, when it answers nonzero, behaves as if the call had failed (errno set for the
 * system calls). Every call is counted, so a test can first count the calls of a normal run and
 * then fail the k-th one for each k. Disarmed (the default) a site only counts. */
#ifndef VELUM_FAULT_H
#define VELUM_FAULT_H

enum vl_fault_site {
    VL_FAULT_ALLOC = 1,      /* vl_calloc, vl_malloc_array */
    VL_FAULT_H5_CREATE = 2,  /* H5Fcreate of result.h5 */
    VL_FAULT_H5_WRITE = 3,   /* H5Dwrite of a dataset, a frame or the history table */
    VL_FAULT_H5_CLOSE = 4,   /* H5Fflush / H5Fclose when result.h5 is published */
    VL_FAULT_FILE_WRITE = 5, /* write() of an atomically written file */
    VL_FAULT_FILE_FSYNC = 6, /* fsync() of such a file, of result.h5 or of their directory */
    VL_FAULT_FILE_RENAME = 7, /* rename() of a temporary onto its final name */
    VL_FAULT_SQLITE_PREPARE = 8, /* sqlite3_prepare of a statement of velumd's job store */
    VL_FAULT_SQLITE_STEP = 9,    /* sqlite3_step of such a statement (fails as SQLITE_IOERR) */
    VL_FAULT_SQLITE_COMMIT = 10, /* COMMIT of the job store's writer (the fsync of a group) */
    VL_FAULT_H5_DIRECT = 11      /* a frame's direct chunk write (H5Dwrite_chunk) being possible:
                                  * armed, the frame goes through H5Dwrite instead, the path of
                                  * a dataset with a filter, other chunks or a file type other
                                  * than memory's (a path taken, not a failure) */
};
#define VL_FAULT_SITES 12 /* sites are 1 .. VL_FAULT_SITES - 1 */

/* Counts a call at site; nonzero when this call is to fail (the armed call and every later one
 * at that site, as a full disk or exhausted memory stays so). Thread-safe. */
int vl_fault_sim(enum vl_fault_site site);

/* Arms site so that its k-th call from now on fails, and every one after (k = 0 disarms), and
 * restarts its count. Not to be called while other threads run sites. */
void vl_fault_arm(enum vl_fault_site site, long k);

/* Calls counted at site since it was last armed (or since the start). */
long vl_fault_calls(enum vl_fault_site site);

/* The site's name ("alloc", "h5_create", "h5_write", "h5_close", "file_write", "file_fsync",
 * "file_rename", "sqlite_prepare", "sqlite_step", "sqlite_commit", "h5_direct"); NULL for no
 * site. vl_fault_site_named gives the site of a name, 0 for none. */
const char *vl_fault_name(int site);
int vl_fault_site_named(const char *name);

/* Reads "SITE:K" (for example "h5_write:3"), or several of them separated by commas
 * ("h5_direct:1,h5_write:3"), and arms those sites; returns 0, or -1 (nothing armed) when an
 * item names no site or its K is not a positive integer. */
int vl_fault_arm_text(const char *text);

#endif
