/* SPDX-License-Identifier: MIT */
/* srv_proc.c: fork/exec plumbing of the executors (see srv_proc.h). */
#include "srv_proc.h"

#include <fcntl.h>
#include <signal.h>
#include <string.h>
#include <sys/syscall.h>
#include <unistd.h>

static void say(const char *s)
{
    ssize_t r = write(2, s, strlen(s));
    (void)r;
}

void srv_child_fail(const char *why)
{
    say("velumd: cannot ");
    say(why);
    say("\n");
    _exit(127);
}

static void fail_for(const char *why, const char *what) __attribute__((noreturn));
static void fail_for(const char *why, const char *what)
{
    say("velumd: cannot ");
    say(why);
    say(what);
    say("\n");
    _exit(127);
}

void srv_child_reset(void)
{
    setpgid(0, 0);
    sigset_t none;
    sigemptyset(&none);
    sigprocmask(SIG_SETMASK, &none, NULL);
    signal(SIGPIPE, SIG_DFL);
    signal(SIGTERM, SIG_DFL);
    signal(SIGINT, SIG_DFL);
    signal(SIGHUP, SIG_DFL);
    signal(SIGCHLD, SIG_DFL);
}

void srv_child_exec(const int *fds, int n, const char *dir, char *const argv[],
                    char *const envp[], const char *what)
{
    for (int i = 0; i < n; i++) {
        if (dup2(fds[i], i) < 0)
            fail_for("set up the file descriptors of ", what);
    }
#ifdef SYS_close_range
    if (syscall(SYS_close_range, (unsigned)n, ~0u, 0u) != 0)
#endif
    {
        for (int fd = n; fd < 4096; fd++)
            close(fd);
    }
    if (dir != NULL && chdir(dir) != 0)
        fail_for("enter the job folder of ", what);
    execve(argv[0], argv, envp);
    fail_for("execute ", what);
}

int srv_fd_lift(int fd, int floor)
{
    if (fd < 0 || fd >= floor)
        return fd;
    int n = fcntl(fd, F_DUPFD_CLOEXEC, floor);
    close(fd);
    return n;
}

void srv_fd_nonblock(int fd)
{
    int fl = fcntl(fd, F_GETFL);
    if (fl >= 0)
        fcntl(fd, F_SETFL, fl | O_NONBLOCK);
}
