/* SPDX-License-Identifier: MIT */
/* velum/scene.h: a validated, typed job spec (docs/job-spec.md).
 *
 * vl_scene_parse() turns JSON text into a scene: it rejects duplicate keys, checks the whole spec
 * against the embedded JSON Schema (solver/scene/job-spec.schema.json), fills in the defaults,
 * runs the cross-field checks that a schema cannot express, and reports every problem at once as
 * JSON Pointer + message. The server and velum-solve call the same function, so a spec that
 * passes here never fails later for a reason validation could see. */
#ifndef VELUM_SCENE_H
#define VELUM_SCENE_H

#include <jansson.h>
#include <stddef.h>

#include "velum/common.h"
#include "velum/problems.h"
#include "velum/region.h"

/* Named limits (checked at validation; every size derived from a spec is bounded by them). */
#define VL_MAX_LAYERS 16
#define VL_MAX_LOADS 16
#define VL_MAX_BCS 32
#define VL_MAX_NOTCHES 64
#define VL_MAX_TEMP_EDGES 8 /* temperature.edges of a conduction field */
#define VL_MAX_FRAMES 1000
#define VL_MAX_CELLS_PER_DIM 8192
#define VL_MAX_NODES 50000000L
#define VL_MAX_STUDY_VALUES 16
#define VL_SPEC_MAX_BYTES (1u << 20)
#define VL_SPEC_MAX_DEPTH 32
#define VL_MESH_PATH_MAX 4096 /* folders of a mesh source (struct vl_mesh_source) */

/* Models, registered in velum/model.h. The constants name the models other modules must
 * recognise; any other registered model is numbered after VL_MODEL_PERIDYNAMIC. VL_MODEL_NONE: no
 * such model (and, in a registry entry, no constant). */
enum vl_model { VL_MODEL_NONE = -1, VL_MODEL_MEMBRANE, VL_MODEL_PERIDYNAMIC };
enum vl_shape { VL_SHAPE_RECTANGLE, VL_SHAPE_DISK, VL_SHAPE_ANNULUS, VL_SHAPE_REGION,
                VL_SHAPE_MESH };
/* Edges (node sets of the boundary). VL_EDGE_CORNERS (membrane rectangles) is the four corner
 * nodes, for corner-tensioned sheets; a Velum extension of contract 3. */
enum vl_edge { VL_EDGE_LEFT, VL_EDGE_RIGHT, VL_EDGE_BOTTOM, VL_EDGE_TOP, VL_EDGE_OUTER,
               VL_EDGE_INNER, VL_EDGE_ALL, VL_EDGE_CORNERS, VL_EDGE_COUNT };

struct vl_mesh_shape; /* velum/mesh_shape.h */

struct vl_notch {
    double from[2], to[2];
};

struct vl_geometry {
    enum vl_shape shape;
    double width, height;             /* rectangle */
    double radius;                    /* disk */
    double inner_radius, outer_radius; /* annulus */
    int cells[2];                     /* membrane: [n1, n2] */
    double spacing;                   /* peridynamic lattice spacing */
    int splits;                       /* mesh, membrane: splits of every cell into four */
    int n_notches;
    struct vl_notch notches[VL_MAX_NOTCHES];
    struct vl_region region;          /* region: outline, holes, sizes (velum/region.h) */
    struct vl_mesh_shape *mesh;       /* mesh: the imported mesh (velum/mesh_shape.h); owned by
                                         the scene, NULL for every other shape */
};

/* Membrane constitutive laws (physics.md 1.3), registered in velum/law.h. The constants name
 * the laws other modules must recognise (exact references); any other registered law is numbered
 * after VL_LAW_LAMINATE. VL_LAW_NONE: no such law (and, in a registry entry, no constant). */
enum vl_law { VL_LAW_NONE = -1, VL_LAW_NEO_HOOKEAN, VL_LAW_MOONEY_RIVLIN, VL_LAW_SVK,
              VL_LAW_ENTROPIC, VL_LAW_LAMINATE };

/* One lamina: a single-layer law with its own thickness and thermal data. Moduli are 3-D
 * (per unit volume); the membrane resultant multiplies by thickness. */
struct vl_layer {
    enum vl_law law;           /* never VL_LAW_LAMINATE */
    double shear_modulus;      /* neo_hookean, entropic (at reference_temperature) */
    double c1, c2;             /* mooney_rivlin */
    double young, poisson;     /* saint_venant_kirchhoff */
    double thickness;
    double density;
    double expansion;          /* linear CTE alpha, 1/K */
    double reference_temperature;
    double conductivity;       /* thermal conductivity k, W/(m K) (conduction fields; default 0) */
};

struct vl_mem_material {
    enum vl_law law;  /* VL_LAW_LAMINATE when layers came from "layers" */
    int wrinkling;    /* 1: relaxed energy (taut/wrinkled/slack); 0: plain energy */
    int n_layers;     /* 1 for a single-layer law */
    struct vl_layer layers[VL_MAX_LAYERS];
};

struct vl_peri_material {
    double young, density, thickness;
    double horizon;            /* metres, resolved from horizon or horizon_factor * spacing */
    double horizon_factor;
    int has_critical_stretch, has_fracture_energy;
    double critical_stretch;   /* resolved from fracture_energy when that is given */
    double fracture_energy;
    int has_viscoelastic;
    double relaxed_fraction, relaxation_time;
    int has_plastic;
    double yield_stretch, hardening;
    double expansion, reference_temperature;
    double conductivity; /* W/(m K) (conduction fields; default 0) */
    int bending;             /* bond-pair bending (docs/bending.md; default 0) */
    double bending_modulus;  /* D, N m; 0 = E h^3 / (12 (1 - nu^2)) at nu = 1/3 */
};

enum vl_temp_type { VL_TEMP_NONE, VL_TEMP_UNIFORM, VL_TEMP_LINEAR, VL_TEMP_RADIAL,
                    VL_TEMP_GAUSSIAN, VL_TEMP_CONDUCTION };

/* One thermal edge condition of a conduction field: a fixed temperature (K) or a fixed heat
 * flux into the sheet per unit edge length (W/m); unlisted edges are insulated. */
struct vl_temp_edge {
    enum vl_edge edge;
    int segment;  /* region: 1 + index of the named segment, mesh: 1 + index of the physical
                     group, 0 = all (edge is then unused), -1 = a name the shape does not have */
    int is_flux;  /* 0: fixed temperature, 1: fixed flux */
    double value; /* K or W/m */
};

struct vl_temperature {
    enum vl_temp_type type;
    double value;        /* uniform; linear: value at the origin */
    double gradient[2];  /* linear */
    double inner, outer; /* radial: temperatures at the inner and outer radius */
    double ambient, peak, center[2], width; /* gaussian; conduction: ambient = sink temperature */
    /* conduction (solved by velum/thermal.h): heat source per area (W/m^2), sunlight flux on the
     * front face (W/m^2) at sun_angle (degrees from the normal) and its absorptivity,
     * emissivities of the two faces, the Newton tolerance (relative residual) and the edge
     * conditions */
    double source, solar_flux, sun_angle, absorptivity, emissivity_front, emissivity_back,
        tolerance;
    int n_edges;
    struct vl_temp_edge edges[VL_MAX_TEMP_EDGES];
};

enum vl_load_type { VL_LOAD_PRESSURE, VL_LOAD_TRACTION, VL_LOAD_GRAVITY, VL_LOAD_IMPACTOR,
                     VL_LOAD_POINT };

struct vl_load {
    enum vl_load_type type;
    double value;        /* pressure */
    double vec[3];       /* traction value, gravity value */
    int has_normal;      /* traction given as "normal": t */
    double normal;
    enum vl_edge edge;   /* traction */
    int segment;         /* traction on a region: 1 + index of the named segment, 0 = all */
    double radius, mass, position[3], velocity[3]; /* impactor */
    double ramp;         /* 0 = none; seconds (peridynamic) or fraction of the load steps */
    double point[2];     /* point: the force vec (N) acts on the node nearest point ... */
    double tolerance;    /* ... which must lie within tolerance (m; velum/conditions.h) */
};

enum vl_bc_type { VL_BC_FIXED, VL_BC_DISPLACE, VL_BC_ROTATE, VL_BC_STRETCH, VL_BC_VELOCITY };

struct vl_bc {
    enum vl_edge edge;
    int segment;     /* region: 1 + index of the named segment, 0 = all (edge is then unused) */
    enum vl_bc_type type;
    double value[3]; /* displace, velocity: 3 entries; stretch: 2 */
    double angle;    /* rotate */
    double depth;    /* peridynamic: nodes within depth of the edge; 0 = the edge row */
    double period;   /* velocity edges: 0 = constant velocity; > 0 = harmonic motion
                        u = v (T / 2 pi) sin(2 pi t / T), a cyclic stretch of period T */
    int clamped;     /* "clamped" (peridynamic with bending): held like a fixed edge (type is
                        VL_BC_FIXED); the clamp line lies `depth` inside the edge and the
                        bending pairs see the plate's mirror image beyond it (docs/bending.md) */
    /* Where the condition acts and on what (velum/conditions.h resolves it on a grid or lattice;
     * docs/job-spec.md "Boundary"): */
    unsigned components; /* prescribed components, bit c for x, y, z; 7 (all) by default, and 0
                            reads as 7 (vl_cond_components) */
    int has_range;       /* from/to: only the part of the edge between range[0] and range[1] */
    double range[2];     /* rectangle: the coordinate along the edge (m); disk, annulus: the polar
                            angle (degrees), counter-clockwise from range[0] to range[1] */
    int at_point;        /* a point condition: the node nearest point, within tolerance (m) */
    double point[2], tolerance;
};

struct vl_initial {
    double stretch[2]; /* default [1, 1] */
    double perturbation;
    double velocity[3];
    double curvature;  /* peridynamic: roll the sheet to a cylinder of this curvature, 1/m */
};

enum vl_damping { VL_DAMP_KINETIC, VL_DAMP_VISCOUS };

struct vl_solver {
    enum vl_damping damping;
    double tolerance;
    long max_steps;
    int load_steps;
    double end_time;
    int dt_auto;
    double dt;
    double safety;
    int threads;
    double timeout; /* 0 = none */
    int sequencing; /* membrane: grid sequencing of the first load step (default 1) */
    int directional_masses; /* membrane: normal/tangent fictitious masses (default 1) */
    int nonlinear_cg; /* membrane: method "nonlinear_cg" (default 0: dynamic relaxation) */
    double damping_rate; /* peridynamic: mass-proportional damping zeta, 1/s (default 0) */
    double checkpoint_interval; /* seconds of wall time between checkpoints; 0 = none */
};

/* Output fields (bit flags): the constants of the fields other modules name. The output-field
 * registry (velum/fields.h) is the list of fields; it gives a field without a constant a bit of
 * its own (vl_field_bit_at). */
enum vl_field {
    VL_FIELD_POSITION = 1 << 0,
    VL_FIELD_DISPLACEMENT = 1 << 1,
    VL_FIELD_VELOCITY = 1 << 2,
    VL_FIELD_STATE = 1 << 3,
    VL_FIELD_TENSION = 1 << 4,
    VL_FIELD_STRETCH = 1 << 5,
    VL_FIELD_TEMPERATURE = 1 << 6,
    VL_FIELD_DAMAGE = 1 << 7,
    VL_FIELD_PLASTIC_STRETCH = 1 << 8
};

struct vl_output {
    unsigned fields; /* after defaults: what was asked, or what the scene has */
    int frames;
};

enum vl_reference { VL_REF_NONE, VL_REF_UNIAXIAL, VL_REF_EQUIBIAXIAL, VL_REF_LAME_ANNULUS,
                    VL_REF_HENCKY, VL_REF_SPHERICAL_BALLOON, VL_REF_THERMAL_SLACK,
                    VL_REF_WAVE_SPEED, VL_REF_GRIFFITH, VL_REF_HENCKY_SVK,
                    VL_REF_INFLATED_DISK };

struct vl_scene {
    json_t *spec; /* the normalized spec (defaults filled in); owned */
    enum vl_model model;
    char name[256];
    struct vl_geometry geom;
    struct vl_mem_material mat;   /* membrane */
    struct vl_peri_material pmat; /* peridynamic */
    struct vl_temperature temp;
    int n_loads;
    struct vl_load loads[VL_MAX_LOADS];
    int n_bcs;
    struct vl_bc bcs[VL_MAX_BCS];
    struct vl_initial initial;
    struct vl_solver solver;
    struct vl_output output;
    enum vl_reference reference;
    int has_study;
    char study_parameter[256];
    json_t *study_values; /* borrowed from spec */
    /* shape mesh: the source its mesh was read from (copies of struct vl_mesh_source's paths,
     * "" for none), so that a study's variants read the same mesh (vl_scene_variant_parse) */
    char mesh_dir[VL_MESH_PATH_MAX], mesh_store[VL_MESH_PATH_MAX];
    int mesh_has_source;
    size_t mesh_max_bytes;
};

/* Parses and validates a spec. On success (VL_OK) *out owns a new scene (free with
 * vl_scene_free). On an invalid spec returns VL_ESPEC with every problem in probs (which the
 * caller initialised and frees). Other codes (VL_ENOMEM) are reported through err. */
int vl_scene_parse(const char *text, size_t len, struct vl_scene **out,
                   struct vl_problems *probs, struct vl_error *err);
/* Same from an already parsed document (borrowed; the scene keeps its own normalized copy). */
int vl_scene_from_json(const json_t *doc, struct vl_scene **out, struct vl_problems *probs,
                       struct vl_error *err);
void vl_scene_free(struct vl_scene *s);

/* Where the `mesh` shape's file and sha256 references are looked up (docs/job-spec.md,
 * "Imported meshes"). Without a source (vl_scene_parse) only inline meshes are read. */
struct vl_mesh_source {
    const char *dir;       /* "file" is relative to this folder (the spec's); NULL: "file" is
                              refused (a service reads no paths of its clients) */
    const char *store;     /* "sha256": the file <store>/<sha256>.msh; NULL: refused */
    size_t max_bytes;      /* largest mesh file read (0: VL_MESH_MAX_BYTES) */
};
#define VL_MESH_MAX_BYTES (256u << 20)
/* A study variant of parent (the spec variant, borrowed), parsed with the mesh source parent was
 * parsed with; as vl_scene_from_json otherwise. */
int vl_scene_variant_parse(const struct vl_scene *parent, const json_t *variant,
                           struct vl_scene **out, struct vl_problems *probs,
                           struct vl_error *err);
/* vl_scene_parse with a mesh source (borrowed; NULL as vl_scene_parse). */
int vl_scene_parse_source(const char *text, size_t len, const struct vl_mesh_source *src,
                          struct vl_scene **out, struct vl_problems *probs,
                          struct vl_error *err);

/* Reference area of the sheet's shape (m^2), notches not subtracted. */
double vl_geometry_area(const struct vl_geometry *g);

/* The embedded JSON Schema text (static storage, NUL-terminated). */
const char *vl_scene_schema_text(void);

/* Applies a study value: returns a new spec (caller owns) equal to spec with the dotted path set
 * to value and "study" removed, or NULL on a bad path. */
json_t *vl_scene_study_variant(const json_t *spec, const char *dotted, const json_t *value);

/* Names, for reports and messages. */
const char *vl_edge_name(enum vl_edge e);
const char *vl_reference_name(enum vl_reference r);
/* A law's spec name ("laminate" for VL_LAW_LAMINATE, "?" for none) and the id of a name
 * (VL_LAW_NONE when no law has it; "laminate" is a composition, not a law: VL_LAW_NONE). Both are
 * answered by the law registry (solver/material/law_registry.c). */
const char *vl_law_name(enum vl_law l);
enum vl_law vl_law_lookup(const char *name);
/* Name of what boundary condition b holds: its edge, or on a region its segment (or "all").
 * Static or scene storage. */
const char *vl_scene_bc_edge_name(const struct vl_scene *s, int b);

/* The built-in shape s is or stands for: its own, or for a region that is one full circle about
 * the origin (two: with one hole about it) VL_SHAPE_DISK (VL_SHAPE_ANNULUS), else
 * VL_SHAPE_REGION. The references of those shapes check such a region as they do the grid. */
enum vl_shape vl_scene_axisym_shape(const struct vl_scene *s);

/* Temperature of the scene at reference point X (kelvin). With VL_TEMP_NONE returns `fallback`
 * (the reference temperature of the material). */
double vl_scene_temperature_at(const struct vl_scene *s, const double X[2], double fallback);

#endif
