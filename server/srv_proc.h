/* SPDX-License-Identifier: MIT */
/* srv_proc.h: the fork/exec plumbing the executors share: the local workers (velum-solve,
 * srv_supervisor.c) and the Slurm commands (srv_slurm.c). Between fork and execve a child of
 * this multithreaded daemon may only make async-signal-safe calls; these functions make only
 * such calls. */
#ifndef VELUM_SRV_PROC_H
#define VELUM_SRV_PROC_H

/* In a forked child: a process group of its own (so that a kill of -pid reaches whatever it
 * forks), an empty signal mask and the default action for SIGPIPE, SIGTERM, SIGINT, SIGHUP and
 * SIGCHLD. */
void srv_child_reset(void);

/* In a forked child: dup2(fds[i], i) for i < n, closes every descriptor from n up, enters dir
 * (NULL: stays) and execs argv[0] (an absolute path) with envp. Never returns: on a failure it
 * writes "velumd: cannot ... WHAT" to descriptor 2 and exits 127. */
void srv_child_exec(const int *fds, int n, const char *dir, char *const argv[],
                    char *const envp[], const char *what) __attribute__((noreturn));

/* In a forked child: writes "velumd: cannot WHY\n" to descriptor 2 and exits 127. */
void srv_child_fail(const char *why) __attribute__((noreturn));

/* fd moved to a descriptor >= floor (close-on-exec; the old one closed), so that dup2 onto
 * 0..floor-1 in a child cannot overwrite another of its sources; -1 on failure (fd closed). */
int srv_fd_lift(int fd, int floor);
void srv_fd_nonblock(int fd);

#endif
