/* SPDX-License-Identifier: MIT */
/* velum.h: the public interface of the Velum solver library (libvelum.a; docs/api.md for the
 * service, docs/job-spec.md for the spec, docs/results.md for what a run writes).
 *
 * A program reads a job spec, validates it, asks how much memory its run needs, runs it into an
 * output folder and reads the outcome, through two opaque handles: velum_spec (a parsed spec,
 * valid or not, with its problem list) and velum_status (the outcome of one run). Every handle
 * is owned by the caller and freed with its _free function, which accepts NULL. Nothing here
 * prints; strings returned are owned by the handle and live as long as it does.
 *
 * Link with: libvelum.a, jansson, HDF5 (serial), OpenMP, libm. */
#ifndef VELUM_H
#define VELUM_H

#include <signal.h>
#include <stddef.h>

#ifdef __cplusplus
extern "C" {
#endif

/* Status codes; they equal velum-solve's exit status for the same outcome (ENOMEM exits 4). */
enum velum_code {
    VELUM_OK = 0,        /* valid; a run finished (converged or completed) */
    VELUM_ESPEC = 2,     /* invalid spec: see its problems */
    VELUM_ENUMERIC = 3,  /* diverged, not converged or timed out: see the termination */
    VELUM_EIO = 4,       /* a file or system error */
    VELUM_ECANCELED = 5, /* stopped by velum_run_options.cancel */
    VELUM_ENOMEM = 6,    /* out of memory */
    VELUM_EINTERNAL = 7  /* a broken invariant: a bug */
};

typedef struct velum_spec velum_spec;
typedef struct velum_status velum_status;

/* Parses and validates len bytes of JSON text. Returns a new handle (NULL only when out of
 * memory) whose velum_spec_code says whether the spec is valid: VELUM_OK, VELUM_ESPEC with
 * every problem listed, or another code with velum_spec_error. */
velum_spec *velum_spec_parse(const char *text, size_t len);
int velum_spec_code(const velum_spec *spec);
const char *velum_spec_error(const velum_spec *spec); /* "" when none */
void velum_spec_free(velum_spec *spec);

/* The problems of an invalid spec: JSON Pointer of the member at fault ("" for the whole
 * document) and message, i in [0, count). */
size_t velum_spec_problem_count(const velum_spec *spec);
const char *velum_spec_problem_pointer(const velum_spec *spec, size_t i);
const char *velum_spec_problem_message(const velum_spec *spec, size_t i);

/* Of a valid spec (NULL / 0 otherwise): its model ("membrane", "peridynamic"), its name, the
 * normalized spec with every default filled in (JSON text), and the bytes of address space its
 * run needs, with the JSON Pointer of the member that sizes it. */
const char *velum_spec_model(const velum_spec *spec);
const char *velum_spec_name(const velum_spec *spec);
const char *velum_spec_normalized(const velum_spec *spec);
double velum_spec_memory_estimate(const velum_spec *spec, const char **pointer);

struct velum_run_options {
    int threads;                  /* <= 0: the spec's solver.threads (or 1) */
    int quiet;                    /* 0: the log goes to stderr as well as to log.txt */
    int progress_fd;              /* -1: none; else progress lines (docs/api.md) go there */
    volatile sig_atomic_t *cancel; /* NULL, or a flag that stops the run once nonzero */
};

/* Runs a valid spec into out_dir (created if missing), as velum-solve does: result.h5,
 * result.xdmf, preview.svg, log.txt, history.csv and report.json (docs/results.md); a spec with
 * a study runs every variant. opts may be NULL (defaults). Returns the outcome (NULL only when
 * out of memory); read it with the functions below. */
velum_status *velum_run(const velum_spec *spec, const char *out_dir,
                        const struct velum_run_options *opts);
int velum_status_code(const velum_status *st);
const char *velum_status_termination(const velum_status *st); /* report's reason, "" if none */
const char *velum_status_message(const velum_status *st);     /* error message, "" if none */
const char *velum_status_report(const velum_status *st);      /* report.json's text */
void velum_status_free(velum_status *st);

/* The library version, e.g. "0.1.0". */
const char *velum_version(void);

#ifdef __cplusplus
}
#endif

#endif
