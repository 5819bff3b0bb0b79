/* SPDX-License-Identifier: MIT */
/* velum/checkpoint.h: the checkpoint file of a run (docs/results.md, "Checkpoints"): named
 * sections of bytes, written atomically to DIR/checkpoint.bin, with the hash of the normalized
 * spec that made them and a checksum over everything.
 *
 * Layout (little-endian as the host writes it; a checkpoint is read back by the same build on
 * the same kind of machine): the magic "VELUMCK1", the spec hash (u64), the section count
 * (u64); per section its name (32 bytes, NUL padded), its size (u64) and its bytes; then the
 * FNV-1a checksum (u64) of all that precedes it. A reader refuses a file that is short, long,
 * of another magic, another spec or whose checksum does not match: a truncated or corrupt
 * checkpoint is never used. */
#ifndef VELUM_CHECKPOINT_H
#define VELUM_CHECKPOINT_H

#include <stddef.h>
#include <stdint.h>

#include "velum/common.h"
#include "velum/scene.h"

#define VL_CKPT_FILE "checkpoint.bin"
#define VL_CKPT_NAME_MAX 32

struct vl_ckpt; /* a checkpoint being written or one read back (opaque) */

/* The hash of a scene's normalized spec (its compact, key-sorted JSON text). */
uint64_t vl_ckpt_spec_hash(const struct vl_scene *s);

/* A new, empty checkpoint for spec hash `hash`. NULL when out of memory. */
struct vl_ckpt *vl_ckpt_new(uint64_t hash);
void vl_ckpt_free(struct vl_ckpt *c); /* NULL allowed */
/* Appends a section (copies size bytes of data). */
int vl_ckpt_put(struct vl_ckpt *c, const char *name, const void *data, size_t size,
                struct vl_error *err);
/* Writes DIR/checkpoint.bin atomically (temporary, fsync, rename). */
int vl_ckpt_write(const struct vl_ckpt *c, const char *dir, struct vl_error *err);

/* Reads DIR/checkpoint.bin and checks it (magic, sizes, checksum, spec hash). VL_OK and *out
 * when it can be used; VL_ESPEC with the reason in err when there is none or it is refused (the
 * caller logs it and starts over); VL_ENOMEM. */
int vl_ckpt_read(const char *dir, uint64_t hash, struct vl_ckpt **out, struct vl_error *err);
/* Copies section `name` into data, which must be exactly size bytes: VL_ESPEC when the section
 * is missing or has another size. */
int vl_ckpt_get(const struct vl_ckpt *c, const char *name, void *data, size_t size,
                struct vl_error *err);
/* The size of section name (0 when it is absent). */
size_t vl_ckpt_size(const struct vl_ckpt *c, const char *name);
/* Removes DIR/checkpoint.bin (after a run that finished); a missing file is fine. */
void vl_ckpt_remove(const char *dir);

#endif
