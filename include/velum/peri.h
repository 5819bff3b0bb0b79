/* SPDX-License-Identifier: MIT */
/* velum/peri.h: the bond-based peridynamic membrane (physics.md section 5; docs/peridynamics.md).
 *
 * A plan is built once from a scene: the lattice (nodes, nodal areas, masses), the bond families
 * in CSR form (structure of arrays: neighbour index and length class; the classes hold the
 * reciprocal reference length and partial-area factor), the bond law and the one bond kernel
 * that law needs (chosen once, a function pointer), the loads, the boundary node sets and the
 * impactor. A state holds what changes in time: node positions and velocities, the per-bond
 * history arrays the law needs (and only those), and the impactor. The velum-solve entry points
 * (vl_peri_run, vl_peri_validate) are declared in run.h.
 *
 * Units are SI. Node forces are newtons; the node mass is rho h A. */
#ifndef VELUM_PERI_H
#define VELUM_PERI_H

#include <stddef.h>
#include <stdint.h>

#include "velum/common.h"
#include "velum/scene.h"

/* Named limits. */
#define VL_PERI_MAX_BYTES (24.0 * 1024.0 * 1024.0 * 1024.0) /* memory estimate ceiling */
#define VL_PERI_MAX_STEPS 2000000000L                        /* end_time / dt ceiling */
#define VL_PERI_MAX_BONDS_PER_NODE 100000L                   /* horizon / spacing ceiling */
#define VL_PERI_CHUNK 1024 /* nodes per unit of parallel work (fixed: sums do not depend on threads) */

/* Features of a plan (bit flags); the bond kernel is specialised on them. */
enum vl_peri_feature {
    VL_PERI_FRACTURE = 1u << 0, /* per-bond alive flags, damage field */
    VL_PERI_VISCO = 1u << 1,    /* standard linear solid bonds: per-bond d = s - s_b */
    VL_PERI_PLASTIC = 1u << 2,  /* return-mapping bonds: per-bond s_p, kappa */
    VL_PERI_THERMAL = 1u << 3,  /* per-node temperature, thermal bond stretch */
    VL_PERI_PRESSURE = 1u << 4, /* follower pressure (least-squares F per node) */
    VL_PERI_IMPACTOR = 1u << 5, /* rigid sphere with penalty contact */
    VL_PERI_BENDING = 1u << 6   /* bond-pair bending (velum/peri_bending.h) */
};

struct vl_peri_state;
struct vl_peri_plan;
struct vl_peri_fast; /* bonds.c: the regular-lattice pattern family and block map */
struct vl_peri_bond_law; /* a bond law's registry entry (solver/peri/bond_law.h) */

/* One bond kernel: adds the bond forces of every node to st->f (overwriting it: f is set, not
 * accumulated), advances the bond history by dt (dt = 0: evaluate without advancing time), and
 * returns the energy dissipated in this call (viscous, plastic, fracture), in joules. energy not
 * NULL: also sets *energy to the stored bond energy after the call (bonds broken in it excluded,
 * history advanced), bitwise the bond part of vl_peri_strain_energy at these positions; the
 * elastic kernels sum it in the force pass itself. */
typedef double (*vl_peri_kernel)(const struct vl_peri_plan *p, struct vl_peri_state *st,
                                 double dt, double *energy);

/* A load acting on the sheet (pressure, traction, gravity); the impactor is separate. */
struct vl_peri_load {
    enum vl_load_type type;
    double ramp;     /* seconds; 0 = applied in full from t = 0 */
    double pressure; /* pressure: pascals (follower, per current area) */
    double g[3];     /* gravity: acceleration */
    size_t n_nodes;  /* traction: loaded nodes and their full-load force (N, x y z each) */
    int32_t *nodes;  /* owned */
    double *force;   /* owned, 3 * n_nodes */
};

/* A prescribed boundary condition (fixed, displace, rotate, stretch, velocity). */
struct vl_peri_bc {
    enum vl_bc_type type;
    double value[3];
    double angle;
    double period; /* velocity: 0 constant, > 0 harmonic of this period (s) */
};

struct vl_peri_impactor {
    double radius, mass, k_contact; /* k_contact: penalty stiffness per node, N/m */
};

struct vl_peri_plan {
    /* lattice */
    size_t n;          /* nodes */
    double *X;         /* n x 2 reference coordinates; owned */
    double *area;      /* n nodal areas; owned */
    double *mass;      /* n: density * thickness * area; owned */
    double mass_uniform; /* the node mass when every node has the same one (lattices), else 0 */
    double spacing, horizon, thickness, density, young;
    /* bonds (directed CSR: every bond is stored from both ends, force on the owner only) */
    size_t nb;         /* directed bonds */
    size_t *off;       /* n + 1 offsets into the bond arrays; owned */
    int32_t *nbr;      /* nb neighbour node indices; owned */
    /* Reference length and partial-area factor of a bond: every node lies on one square
     * lattice, so both depend only on the bond's integer offset, through di^2 + dj^2. A bond
     * stores the index of its length class (1 byte, 2 with more than 256 classes, which takes a
     * horizon above about 20 spacings), the classes their 1/|xi| and beta. Read them with
     * vl_peri_bond_inv_len and vl_peri_bond_beta. */
    uint8_t *bond_class;     /* nb, when n_class <= 256 (else NULL); owned */
    uint16_t *bond_class16;  /* nb, when n_class > 256 (else NULL); owned */
    size_t n_class;
    double *class_inv_len;   /* n_class: 1 / |xi|; owned */
    float *class_beta;       /* n_class: partial-area factors in (0, 1]; owned */
    size_t removed_by_notches; /* directed bonds that notches removed (not stored) */
    /* bond law */
    unsigned features; /* enum vl_peri_feature */
    double c;          /* micromodulus 9E / (pi h delta^3), N/m^6 */
    double s0;         /* critical stretch (VL_PERI_FRACTURE) */
    double c_inf, c_1, tau; /* SLS: long-term and transient micromoduli, relaxation time */
    double f_y0, H;    /* plastic: yield force density c * yield_stretch, hardening modulus */
    const struct vl_peri_bond_law *law; /* its registry entry (solver/peri/bond_law.h) */
    double law_coef[4]; /* a law of the generic kernel: its coefficients (its setup's) */
    double *theta;     /* n node temperatures, kelvin (only when the scene has a temperature) */
    double alpha, theta0;
    vl_peri_kernel kernel;
    const char *kernel_name;
    struct vl_peri_fast *fast; /* regular blocks of the kernels, or NULL; owned */
    /* loads and boundaries */
    int n_loads;
    struct vl_peri_load loads[VL_MAX_LOADS];
    double *Kinv;      /* n x 3: inverse reference shape tensor (xx, xy, yy) for pressure; owned */
    int n_bcs;
    struct vl_peri_bc bcs[VL_MAX_BCS];
    int8_t *bc_of;     /* n: index into bcs, or -1 for a free node; owned */
    int8_t *bc_c;      /* 3n: the condition of each component, -1 free; only with partial
                          conditions (velum/conditions.h), NULL: bc_of holds all three; owned */
    struct vl_peri_impactor imp;
    /* initial state */
    double init_stretch[2], init_velocity[3], perturbation;
    enum vl_shape shape;
    double size[2];    /* rectangle width, height; disk radius; annulus inner, outer */
    double origin[2];  /* lattice offset (rectangles: centring of the node rows) */
    const struct vl_region *region; /* region shapes: the scene's outline (borrowed: the scene
                                       outlives its plan); NULL for the built-in shapes */
    const struct vl_mesh_shape *mesh; /* mesh shapes: the imported mesh (borrowed as region);
                                         NULL for every other shape */
    double damping;    /* mass-proportional damping rate zeta (1/s); 0 = none */
    int threads;
    struct vl_peri_bend *bend; /* bending pairs (VL_PERI_BENDING only, else NULL); owned */
};

struct vl_peri_state {
    size_t n, nb;
    double t;
    double *y, *v, *f; /* n x 3 each; owned. f: the forces of the last evaluation, except
                          gravity where it is the only load on a lattice (dynamics.c adds that
                          body force a m g itself as it reads f) */
    double *work;      /* kernel scratch: positions as x[n], y[n], z[n], then two sums per chunk
                          of VL_PERI_CHUNK nodes (every chunk's first, then every chunk's
                          second; after the kernel, the bending pass's energy takes the
                          first); owned */
    uint8_t *alive;    /* nb (fracture only); cleared by the kernels alone (a bond breaks for
                          good): code that clears a flag itself calls vl_peri_alive_changed */
    uint8_t *intact;   /* elastic fracture with regular blocks: n; at a block's first new node (the
                          block map), 1 while every bond of the block's new nodes is alive: the
                          elastic kernels test it instead of the block's flags */
    double *d;            /* nb (viscoelastic only): d = s - s_b; history order: vl_peri_history_map */
    double *y_prev;       /* viscoelastic only, the size of work: the positions (x[n], y[n], z[n])
                             of the last force evaluation, from which the kernels recompute each
                             bond's previous stretch; it trades places with work after each one */
    double *s_p, *kappa;  /* nb each (plastic only); history order: vl_peri_history_map */
    double *h;            /* a law of the generic kernel with history: nb x its doubles per
                             bond, bond k's at h + k x that (CSR order); else NULL */
    uint64_t *yielded;    /* plastic with regular blocks: vl_peri_yield_words(plan) words; bit k % 64
                             of word kw i + k / 64 is set once bond k of the block whose new nodes
                             start at node i may have yielded (clear: its s_p and kappa are 0 and the block kernel
                             reads none); else NULL */
    double imp_x[3], imp_v[3], imp_f[3]; /* impactor centre, velocity, force on it */
    double external_work, dissipated; /* accumulated, joules */
    double contact_energy;            /* penalty energy of the last force evaluation */
    double bend_energy; /* bending energy at the end of the last vl_peri_step_deferred_energy
                           (its force pass's sum, bitwise vl_peri_bend_energy's); 0 without */
    double kinetic;   /* kinetic energy after the last vl_peri_step (vl_peri_kinetic_energy's sum,
                         made in the second half kick); set by vl_peri_state_new */
    double *press_n;  /* follower pressure with a kernel that makes it (pressure.h): n x 3, each
                         node's F e1 x F e2 at the last force evaluation (press_k 0) or its
                         pressure force 0 + p A_i (F e1 x F e2) (press_k 1, 2); borrowed, else
                         NULL */
    double press_p;   /* press_k 1, 2: the ramped pressure of this force evaluation */
    int press_k;      /* what the kernel does with each node's F e1 x F e2 (pressure.h): 0 keeps
                         it; 1 stores the pressure force instead; 2 also adds it into f */
    int work_current; /* 1 while work's position copy is the one vl_peri_step's drift just wrote
                         (the force kernel then skips the copy); only vl_peri_step sets it */
};

/* Length class, 1 / |xi| and partial-area factor of directed bond k. */
static inline size_t vl_peri_bond_class(const struct vl_peri_plan *p, size_t k)
{
    return p->bond_class != NULL ? (size_t)p->bond_class[k] : (size_t)p->bond_class16[k];
}
static inline double vl_peri_bond_inv_len(const struct vl_peri_plan *p, size_t k)
{
    return p->class_inv_len[vl_peri_bond_class(p, k)];
}
static inline double vl_peri_bond_beta(const struct vl_peri_plan *p, size_t k)
{
    return (double)p->class_beta[vl_peri_bond_class(p, k)];
}

/* Builds the plan of a peridynamic scene (lattice, bonds, law, loads, boundaries). On success
 * *out owns a new plan (free with vl_peri_plan_free). Fails with VL_ESPEC when the scene makes
 * no lattice (no nodes), VL_ENOMEM when memory runs out. `threads` is used by the kernels. */
int vl_peri_plan_new(const struct vl_scene *s, int threads, struct vl_peri_plan **out,
                     struct vl_error *err);
void vl_peri_plan_free(struct vl_peri_plan *p); /* NULL allowed */

/* The chunks [first, *end) of VL_PERI_CHUNK nodes (first returned) that the calling thread of
 * the current parallel region works on: one contiguous run per thread, the runs in thread order, split where the
 * directed bonds before a chunk come nearest an equal share per thread (the bond loop is most of
 * a chunk's work). Every chunk loop of a step uses it, so each thread finds the y and f of its
 * chunks in its own cache; results never depend on it (sums are per chunk, in chunk order).
 * Outside a parallel region (or without OpenMP): every chunk. */
size_t vl_peri_thread_chunks(const struct vl_peri_plan *p, size_t *end);
/* The nodes [first, *end) of those chunks (first returned): passes that go node by node, not
 * chunk by chunk (bending, follower pressure), take the same nodes as the chunk loops. */
size_t vl_peri_thread_nodes(const struct vl_peri_plan *p, size_t *end);

/* Chunk claims for a chunk loop whose threads may not all run at once (a core shared with other
 * work, a thread woken late): each thread takes the chunks of its own vl_peri_thread_chunks run
 * in order, then the chunks that the other runs' threads have not reached yet, so the loop ends
 * when the work is done, not when the slowest thread is. Only for loops whose chunks are
 * independent (each writes its own nodes and its own chunk result): the results do not depend
 * on which thread takes a chunk. vl_peri_claims_init before the parallel region (the claims are
 * shared by it); in it, `for (size_t k = 0, c; (c = vl_peri_claim(cl, &k)) != VL_PERI_NO_CHUNK;)`
 * with k the thread's own. Any team size is served (a thread goes through every run). */
#define VL_PERI_CLAIM_RUNS 64 /* runs of claims (plans with more threads share them) */
#define VL_PERI_NO_CHUNK ((size_t)-1)
struct vl_peri_claims {
    struct {
        _Alignas(64) size_t next; /* a cache line per run: its thread claims without sharing */
        size_t end;
    } run[VL_PERI_CLAIM_RUNS];
    size_t nr;
};
void vl_peri_claims_init(const struct vl_peri_plan *p, struct vl_peri_claims *cl);
size_t vl_peri_claim(struct vl_peri_claims *cl, size_t *k);

/* Nodes of an edge: a node belongs to `edge` when its distance to that edge of the reference
 * shape is below max(depth, spacing). Sets mask[i] = 1 for those nodes (mask: n bytes, not
 * cleared first) and returns how many it set. */
size_t vl_peri_edge_mask(const struct vl_peri_plan *p, enum vl_edge edge, double depth,
                         uint8_t *mask);

/* The nodes' bounding box in the reference: lo = (least x, least y), hi = (largest x, largest y)
 * (HUGE_VAL and -HUGE_VAL without nodes). */
void vl_peri_plan_bbox(const struct vl_peri_plan *p, double lo[2], double hi[2]);

/* The bond kernel specialised for a feature set (only the law bits matter: fracture, visco,
 * plastic, thermal); *name gets a static description. */
vl_peri_kernel vl_peri_kernel_select(unsigned features, const char **name);

/* The regular blocks of the bond kernels (bonds.c): runs of nodes whose families are one pattern
 * shifted (same offsets, lengths and factors: the interior family, or the family of a lattice row
 * cut by an edge) run VB = 8 at a time in vector lanes without reading their bond arrays. *out = NULL when the plan has none (fewer than 8 nodes, unequal
 * areas); fails only with VL_ENOMEM. Built by vl_peri_plan_new; vl_peri_plan_free frees it. */
int vl_peri_fast_new(const struct vl_peri_plan *p, struct vl_peri_fast **out);
void vl_peri_fast_free(struct vl_peri_fast *fs); /* NULL allowed */
size_t vl_peri_fast_bytes(const struct vl_peri_fast *fs); /* its memory (0 for NULL) */
/* Recomputes st->intact from st->alive (after code other than the kernels cleared flags). */
void vl_peri_alive_changed(const struct vl_peri_plan *p, struct vl_peri_state *st);

/* Words of the plastic block kernels' yield summary (st->yielded): kw words of 64 bits per node,
 * kw = ceil(the largest pattern's bonds / 64), used at each block's first new node; 0 when the
 * plan has no regular blocks. */
size_t vl_peri_yield_words(const struct vl_peri_plan *p);

/* Where node i's per-bond history lives (st->d, s_p, kappa): its k-th bond (k from 0, in
 * the order of its CSR family off[i] .. off[i+1]) at base + stride k. Nodes of no regular block
 * have their CSR range (base off[i], stride 1). The new nodes of a block share the block's CSR
 * range, block-ordered so that bond k of all of them is contiguous: stride = their count. */
void vl_peri_history_map(const struct vl_peri_plan *p, size_t i, size_t *base, size_t *stride);

/* Stable time step of velocity Verlet for this plan (physics.md 5.5):
 * min over nodes of sqrt(2 m_i / (K_i + k_contact)), K_i = h^2 A_i c sum_j A_j beta_ij / |xi_ij|,
 * and the impactor's own bound when there is one. */
double vl_peri_dt_stable(const struct vl_peri_plan *p);

/* The same bound computed from the scene alone, without building the lattice (for validation):
 * it uses the lattice sum of an interior node, which is the largest. */
double vl_peri_dt_stable_estimate(const struct vl_scene *s);

/* Lattice sums of an interior node for horizon factor m = delta / spacing (partial-area factors
 * included): *bonds = number of bonds, *sum_len = sum beta |xi| / spacing, *sum_inv = sum beta
 * spacing / |xi|. */
void vl_peri_lattice_sums(double m, long *bonds, double *sum_len, double *sum_inv);

/* Partial-area factor of a bond of reference length len (physics.md 5.1): 1 up to
 * delta - spacing/2, linear to 0 at delta + spacing/2. */
double vl_peri_beta(double len, double horizon, double spacing);

/* Allocates the state of a plan and sets the initial condition (initial stretch, perturbation,
 * velocity, prescribed edges at t = 0, impactor), then evaluates the forces at t = 0. */
int vl_peri_state_new(const struct vl_peri_plan *p, const struct vl_scene *s,
                      struct vl_peri_state **out, struct vl_error *err);
void vl_peri_state_free(struct vl_peri_state *st); /* NULL allowed */

/* Bytes of the state's external-force record and step displacement (6 n doubles), allocated only
 * when loads or prescribed edges do work; 0 otherwise. */
size_t vl_peri_state_scratch_bytes(const struct vl_peri_plan *p, const struct vl_peri_state *st);

/* Evaluates every force at the state's positions and time (bonds through p->kernel, loads,
 * contact), advancing the bond history by dt (0 = none). Returns the energy dissipated. */
double vl_peri_forces(const struct vl_peri_plan *p, struct vl_peri_state *st, double dt);

/* One velocity-Verlet step of size dt (physics.md 5.5), with prescribed edges, external work and
 * dissipation accounted. */
void vl_peri_step(const struct vl_peri_plan *p, struct vl_peri_state *st, double dt);

/* The same step, leaving its second half kick (v += dt/2m f) pending: the next deferred step
 * applies it in its first pass over the nodes (one pass less per step, bitwise the same
 * velocities), vl_peri_sync applies it now. While a kick is pending, st->v (and the impactor's
 * velocity) lag by that half kick: sync before reading them. Returns 1 when it applied a
 * pending kick, and then st->kinetic is the kinetic energy at the end of the previous step.
 * The step's external work, too, is added to st->external_work by the next deferred step (in
 * its first pass) or by vl_peri_sync: after this call st->external_work is the work at the end
 * of the previous step (the same sums, added in the same order). */
int vl_peri_step_deferred(const struct vl_peri_plan *p, struct vl_peri_state *st, double dt);
/* vl_peri_step_deferred, which also sets *stored to the stored energy at the step's end (the
 * force evaluation's own sum): bitwise what vl_peri_strain_energy would return after it; and
 * st->bend_energy to vl_peri_bend_energy's value there. For the steps that precede an energy
 * sample (velum-solve's history). */
int vl_peri_step_deferred_energy(const struct vl_peri_plan *p, struct vl_peri_state *st,
                                 double dt, double *stored);
void vl_peri_sync(const struct vl_peri_plan *p, struct vl_peri_state *st); /* then st->kinetic */
/* The force on every node that st->f leaves out (gravity fused as a body force, see st->f):
 * out = a m g of the last evaluation, or 0 when st->f holds every force. A node's total force is
 * st->f + out (what reactions and momentum sums need). */
void vl_peri_body_force(const struct vl_peri_state *st, double out[3]);

/* Energies of the current state (joules): kinetic (sheet + impactor) and stored (bond strain
 * energy + contact penalty). */
double vl_peri_kinetic_energy(const struct vl_peri_plan *p, const struct vl_peri_state *st);
double vl_peri_strain_energy(const struct vl_peri_plan *p, const struct vl_peri_state *st);

/* Per-node fields: damage (fraction of the node's bonds, weighted by A_j beta, broken during the
 * run) and mean plastic bond stretch. out: n doubles. */
void vl_peri_damage(const struct vl_peri_plan *p, const struct vl_peri_state *st, double *out);
void vl_peri_plastic_field(const struct vl_peri_plan *p, const struct vl_peri_state *st,
                           double *out);
/* Fraction of the directed bonds broken during the run (0 without fracture). */
double vl_peri_broken_fraction(const struct vl_peri_plan *p, const struct vl_peri_state *st);

/* Standard linear solid update of one bond (physics.md 5.3), exact for a stretch linear in time
 * over the step: d_new = d e^{-dt/tau} + (tau/dt)(s_new - s_old)(1 - e^{-dt/tau}); dt = 0 gives
 * d + s_new - s_old (the instantaneous response). Returns d_new = s - s_b. */
double vl_peri_sls_update(double d, double s_old, double s_new, double dt, double tau);

/* Rate-independent return mapping of one bond with linear isotropic hardening (physics.md 5.4):
 * trial force c (s - s_p), yield f_y0 + H kappa. Updates *s_p and *kappa; returns the bond force
 * density per unit micromodulus-stretch, c (s - s_p). */
double vl_peri_plastic_update(double s, double c, double f_y0, double H, double *s_p,
                              double *kappa);

#endif
