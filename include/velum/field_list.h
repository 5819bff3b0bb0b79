/* SPDX-License-Identifier: MIT */
/* velum/field_list.h: the output fields by name, as the spec reader asks for them.
 *
 * The one list of fields is the output-field registry (velum/fields.h, solver/output/fields.c):
 * the spec reader takes output.fields' names, their bits, which fields every scene has and the
 * message for a field a scene lacks from it, so a field is its registry entry plus the schema and
 * a line of docs/results.md (docs/dev/changes.md "Add an output field"). These lookups read only
 * the table (no HDF5): velumd's library links them. */
#ifndef VELUM_FIELD_LIST_H
#define VELUM_FIELD_LIST_H

#include <stddef.h>

/* The bit of registry entry i (0 for i at or past the end), in registry order. An entry with a
 * constant of enum vl_field (velum/scene.h) has that bit; an entry without one is given the k-th
 * bit no constant uses, k counting such entries in table order. */
unsigned vl_field_bit_at(size_t i);
/* The bit of an output.fields name (0 for none) and the name of a bit ("?" for none). */
unsigned vl_field_lookup(const char *name);
const char *vl_field_name(unsigned bit);
/* The fields every scene can write, and those of them in the default output.fields. */
unsigned vl_fields_every(void);
unsigned vl_fields_default(void);
/* Why a scene that does not have the field of bit lacks it (static storage). */
const char *vl_field_missing(unsigned bit);

#endif
