/* SPDX-License-Identifier: MIT */
/* peri/bonds_generic.h: the parameters of bonds_simd.h that the AVX2 and the baseline
 * instantiations share (plain multiply-adds, correctly rounded sqrt and division, generic lane
 * loops), included by bonds.c after it has defined ISA(name) and VSQRT; then bonds_simd.h, which
 * undefines them all. Not a public header and not compiled alone. */
#define VFMA(a, b, c) ((a) * (b) + (c))
#define VFMS(a, b, c) ((a) * (b) - (c))
#define VFNMA(a, b, c) ((c) - (a) * (b))
#define VMAX(a, b) vsel((a) > (b), (a), (b))
#define VANY(m) vany_generic(m)
#define VBITS(m) vbits_generic(m)
#define VGATHER(x, idx) vgather_generic(x, idx)
#define VMLOAD(a, nv) vmload_generic(a, nv)
#define VMSTORE(a, nv, v) vmstore_generic(a, nv, v)
#define VSTORE_AOS(f, x, y, z) vstore_aos_generic(f, x, y, z)
#define VNODE 0
#define VPRESS_FUSED 0
#define VRSQRT(x, r_, ir_)                                                                      \
    do {                                                                                        \
        (r_) = VSQRT(x);                                                                        \
        (ir_) = 1.0 / (r_);                                                                     \
    } while (0)
#define VRSQRT_INV(x) (1.0 / VSQRT(x))
#define VNORM(x) VSQRT(x)
#include "bonds_simd.h" /* undefines the parameters above */
