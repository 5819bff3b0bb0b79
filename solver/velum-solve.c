/* SPDX-License-Identifier: MIT */
/* velum-solve: runs one Velum job without the daemon (docs/man/velum-solve.1).
 *
 *   velum-solve SPEC.json --out DIR [--progress-fd N | --progress-file PATH] [--threads N]
 *               [--job-id ID] [--quiet] [--resume]
 *   velum-solve --validate SPEC.json
 *   velum-solve --version
 *
 * --progress-file appends the same JSON lines that --progress-fd writes to PATH (created if
 * missing, one write per line with O_APPEND): a pipe does not cross machines, a file on
 * shared storage does (velumd's Slurm executor reads it).
 *
 * Exit status: 0 finished (converged or completed), 2 invalid spec, 3 diverged / not converged /
 * timed out, 4 I/O error, 5 canceled by SIGTERM or SIGINT (report.json is still written). */
#include <errno.h>
#include <fcntl.h>
#include <signal.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <unistd.h>

#include "velum/common.h"
#include "velum/fault.h"
#include "velum/job.h"
#include "velum/output.h"
#include "velum/scene.h"

static volatile sig_atomic_t g_cancel; /* the one global: set by the signal handler */

static void on_signal(int sig)
{
    (void)sig;
    g_cancel = 1;
}

/* Prints "velum-solve: MESSAGE (at f:12 <- g:40 <- main:88)": the trace says where the failure
 * was raised and which calls it passed through (VL_CHECK frames). */
static void print_error(const struct vl_error *err)
{
    char trace[VL_ERR_FRAMES * 48];
    vl_error_trace(err, trace, sizeof trace);
    if (trace[0] != '\0')
        fprintf(stderr, "velum-solve: %s (at %s)\n", err->msg, trace);
    else
        fprintf(stderr, "velum-solve: %s\n", err->msg);
}

/* The folder of the spec's path ("." for a bare name), truncated to len. */
static void spec_folder(const char *path, char *dir, size_t len)
{
    const char *slash = strrchr(path, '/');
    if (slash == NULL)
        snprintf(dir, len, ".");
    else if (slash == path)
        snprintf(dir, len, "/");
    else
        snprintf(dir, len, "%.*s", (int)(slash - path), path);
}

static void usage(void)
{
    fprintf(stderr,
            "usage: velum-solve SPEC.json --out DIR [--progress-fd N | --progress-file PATH]\n"
            "                   [--threads N] [--job-id ID] [--quiet] [--resume]\n"
            "       velum-solve --validate SPEC.json\n"
            "       velum-solve --version\n");
}

/* Reads a whole file (at most VL_SPEC_MAX_BYTES + 1 bytes, so oversize is detectable). */
static int read_file(const char *path, char **out, size_t *len, struct vl_error *err)
{
    FILE *f = fopen(path, "rb");
    if (f == NULL)
        return VL_FAIL(err, VL_EIO, "cannot open %s: %s", path, strerror(errno));
    size_t cap = VL_SPEC_MAX_BYTES + 2;
    char *buf = malloc(cap);
    if (buf == NULL) {
        fclose(f);
        return VL_FAIL(err, VL_ENOMEM, "out of memory");
    }
    size_t n = fread(buf, 1, cap - 1, f);
    int bad = ferror(f);
    fclose(f);
    if (bad) {
        free(buf);
        return VL_FAIL(err, VL_EIO, "cannot read %s", path);
    }
    buf[n] = '\0';
    *out = buf;
    *len = n;
    return VL_OK;
}

static int exit_code(int rc)
{
    switch (rc) {
    case VL_OK:
        return 0;
    case VL_ESPEC:
        return 2;
    case VL_ENUMERIC:
        return 3;
    case VL_ECANCELED:
        return 5;
    default:
        return 4;
    }
}

static int print_problems(const char *path, struct vl_problems *probs)
{
    fprintf(stderr, "velum-solve: %s: invalid spec (%zu problem%s):\n", path, probs->n,
            probs->n == 1 ? "" : "s");
    vl_problems_print(probs, stderr);
    return 2;
}

/* Fault injection for tests (velum/fault.h): VELUM_FAULT=SITE:K fails the K-th call at SITE and
 * every later one; VELUM_FAULT_COUNTS=PATH writes "SITE CALLS" lines for every site at exit. */
static const char *g_fault_counts; /* VELUM_FAULT_COUNTS, read once in main */

static void write_fault_counts(void)
{
    FILE *f = fopen(g_fault_counts, "w");
    if (f == NULL)
        return;
    for (int site = 1; site < VL_FAULT_SITES; site++)
        fprintf(f, "%s %ld\n", vl_fault_name(site), vl_fault_calls((enum vl_fault_site)site));
    fclose(f);
}

static int faults_from_env(void)
{
    const char *arm = getenv("VELUM_FAULT");
    if (arm != NULL && arm[0] != '\0' && vl_fault_arm_text(arm) != 0) {
        fprintf(stderr, "velum-solve: VELUM_FAULT=%s is not SITE:K[,SITE:K...] (K >= 1)\n", arm);
        return -1;
    }
    g_fault_counts = getenv("VELUM_FAULT_COUNTS");
    if (g_fault_counts != NULL && g_fault_counts[0] != '\0')
        atexit(write_fault_counts);
    return 0;
}

/* The command line. */
struct opts {
    const char *spec_path, *out_dir, *job_id, *progress_file;
    int validate, progress_fd, threads, quiet, resume;
};

/* Reads the options into o; returns -1 to go on, or the exit status (0 after --help or
 * --version, 2 after a usage error, 4 for a progress descriptor that is not open). */
static int parse_args(int argc, char **argv, struct opts *o)
{
    *o = (struct opts){.job_id = "", .progress_fd = -1};
    for (int i = 1; i < argc; i++) {
        const char *a = argv[i];
        if (strcmp(a, "--validate") == 0) {
            o->validate = 1;
        } else if (strcmp(a, "--out") == 0 && i + 1 < argc) {
            o->out_dir = argv[++i];
        } else if (strcmp(a, "--progress-fd") == 0 && i + 1 < argc) {
            o->progress_fd = atoi(argv[++i]);
        } else if (strcmp(a, "--progress-file") == 0 && i + 1 < argc) {
            o->progress_file = argv[++i];
        } else if (strcmp(a, "--threads") == 0 && i + 1 < argc) {
            o->threads = atoi(argv[++i]);
        } else if (strcmp(a, "--job-id") == 0 && i + 1 < argc) {
            o->job_id = argv[++i];
        } else if (strcmp(a, "--resume") == 0) {
            o->resume = 1;
        } else if (strcmp(a, "--quiet") == 0) {
            o->quiet = 1;
        } else if (strcmp(a, "--help") == 0 || strcmp(a, "-h") == 0) {
            usage();
            return 0;
        } else if (strcmp(a, "--version") == 0) {
            printf("velum-solve %s\n", VL_VERSION);
            return 0;
        } else if (a[0] == '-' && a[1] != '\0') {
            fprintf(stderr, "velum-solve: unknown option %s\n", a);
            usage();
            return 2;
        } else if (o->spec_path == NULL) {
            o->spec_path = a;
        } else {
            usage();
            return 2;
        }
    }
    if (o->spec_path == NULL || (!o->validate && o->out_dir == NULL)) {
        usage();
        return 2;
    }
    if (o->progress_file != NULL && o->progress_fd >= 0) {
        fprintf(stderr, "velum-solve: --progress-fd and --progress-file exclude each other\n");
        usage();
        return 2;
    }
    if (o->progress_fd >= 0 && fcntl(o->progress_fd, F_GETFD) < 0) {
        fprintf(stderr, "velum-solve: --progress-fd %d is not open\n", o->progress_fd);
        return 4;
    }
    return -1;
}

/* SIGTERM and SIGINT cancel the run (g_cancel); SIGPIPE and SIGXFSZ become write errors. */
static void install_signals(void)
{
    struct sigaction sa;
    memset(&sa, 0, sizeof sa);
    sa.sa_handler = on_signal;
    sigemptyset(&sa.sa_mask);
    sigaction(SIGTERM, &sa, NULL);
    sigaction(SIGINT, &sa, NULL);
    signal(SIGPIPE, SIG_IGN);
    signal(SIGXFSZ, SIG_IGN); /* a file-size limit must give exit 4, not a core dump */
}

int main(int argc, char **argv)
{
    double t0 = vl_wall_seconds();
    if (faults_from_env() != 0)
        return 2;
    struct opts o;
    int code = parse_args(argc, argv, &o);
    if (code >= 0)
        return code;
    const char *spec_path = o.spec_path, *out_dir = o.out_dir;
    int progress_fd = o.progress_fd, threads = o.threads;
    struct vl_error err = {0};
    char *text = NULL;
    size_t len = 0;
    if (read_file(spec_path, &text, &len, &err) != VL_OK) {
        print_error(&err);
        return 4;
    }
    struct vl_problems probs;
    vl_problems_init(&probs);
    struct vl_scene *sc = NULL;
    /* an imported mesh: "file" relative to the spec's folder, "sha256" from meshes/ there
     * (the layout of a service's job folder) */
    char dir[4096], store[4096 + 8];
    spec_folder(spec_path, dir, sizeof dir);
    snprintf(store, sizeof store, "%s/meshes", dir);
    struct vl_mesh_source src = {dir, store, 0};
    int rc = vl_scene_parse_source(text, len, &src, &sc, &probs, &err);
    free(text);
    if (rc == VL_ESPEC) {
        code = print_problems(spec_path, &probs);
        vl_problems_free(&probs);
        return code;
    }
    vl_problems_free(&probs);
    if (rc != VL_OK) {
        print_error(&err);
        return 4;
    }
    if (o.validate) {
        char *s = json_dumps(sc->spec, JSON_INDENT(2) | JSON_REAL_PRECISION(17));
        if (s != NULL)
            printf("%s\n", s);
        free(s);
        vl_scene_free(sc);
        return 0;
    }
    if (threads <= 0)
        threads = sc->solver.threads > 0 ? sc->solver.threads : 1;
    if (o.progress_file != NULL) {
        /* Closed by the exit; every line is one write() at the end of the file. */
        progress_fd = open(o.progress_file, O_WRONLY | O_CREAT | O_APPEND | O_CLOEXEC, 0644);
        if (progress_fd < 0) {
            fprintf(stderr, "velum-solve: cannot open --progress-file %s: %s\n", o.progress_file,
                    strerror(errno));
            vl_scene_free(sc);
            return 4;
        }
    }
    install_signals();
    json_t *report = json_object();
    struct vl_job_opts jo = {.out_dir = out_dir, .job_id = o.job_id, .progress_fd = progress_fd,
                             .threads = threads, .quiet = o.quiet, .resume = o.resume,
                             .t0 = t0, .cancel = &g_cancel};
    rc = vl_job_run(sc, &jo, report, &err);
    if (rc != VL_OK && rc != VL_ENUMERIC && rc != VL_ECANCELED)
        print_error(&err);
    struct vl_error werr = {0};
    if (access(out_dir, W_OK) == 0 && vl_json_write_atomic(out_dir, "report.json", report, &werr) != VL_OK) {
        print_error(&werr);
        if (rc == VL_OK)
            rc = VL_EIO;
    }
    json_decref(report);
    vl_scene_free(sc);
    if (rc == VL_EIO) {
        /* HDF5 1.10 keeps a file whose close failed (a full disk) in its table and crashes
         * closing it again in its atexit handler; everything of ours is already released and
         * the temporary removed, so leave without running library destructors. */
        fflush(NULL);
        _exit(exit_code(rc));
    }
    return exit_code(rc);
}
