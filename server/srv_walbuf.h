/* SPDX-License-Identifier: MIT */
/* srv_walbuf.h: the job database's VFS, which writes a transaction's WAL frames out in one
 * write call instead of two per page.
 *
 * SQLite writes each WAL frame as two pwrite calls (its 24-byte header, then the page), so a
 * group commit of n pages made 2n system calls before its fsync. This VFS (the default one
 * otherwise) gathers the consecutive writes to a WAL file and writes them out in one call
 * before anything else is done with that file: before the sync of every COMMIT, so what the
 * fsync makes durable is unchanged, and before any read, so SQLite reads what it wrote.
 * It relies on that sync: a connection opened through it must run with synchronous=FULL (or
 * EXTRA), as the job store's writer does. With NORMAL a WAL commit is not synced, and readers
 * on other connections could be told of frames still in the buffer. */
#ifndef SRV_WALBUF_H
#define SRV_WALBUF_H

#include <sqlite3.h>

#define SRV_WALBUF_VFS "velum-walbuf"

/* Registers the VFS once (not as the default) and returns its name for sqlite3_open_v2, or
 * NULL when the default VFS cannot carry it (then open with the default). */
const char *srv_walbuf_vfs(void);

/* Process-wide counts: WAL writes SQLite made, and writes that went to the kernel. */
void srv_walbuf_counts(unsigned long long *writes, unsigned long long *runs);

#endif
