/* SPDX-License-Identifier: MIT */
/* peri/bond_law.c: the bond law registry (bond_law.h): the table the Makefile collects from the
 * solver/peri/bondlaw_*.c files, and the law a material asks for. */

#include "bond_law.h"

#include "velum/common.h"

#include <string.h>

#define VL_BOND_LAW(e) extern const struct vl_peri_bond_law e;
#include "bondlaw_table.h"
#undef VL_BOND_LAW
#define VL_BOND_LAW(e) &e,
static const struct vl_peri_bond_law *const laws[] = {
#include "bondlaw_table.h"
};
#undef VL_BOND_LAW
#define N_LAWS (sizeof laws / sizeof laws[0])

const struct vl_peri_bond_law *const *vl_peri_bond_laws(size_t *n)
{
    *n = N_LAWS;
    return laws;
}

int vl_peri_bond_law_select(const struct vl_scene *s, const struct vl_peri_bond_law **out,
                            struct vl_error *err)
{
    const json_t *mat = json_object_get(s->spec, "material");
    const struct vl_peri_bond_law *dflt = NULL, *asked = NULL;
    for (size_t k = 0; k < N_LAWS; k++) {
        if (laws[k]->member == NULL) {
            dflt = laws[k];
            continue;
        }
        if (laws[k]->asked != NULL ? !laws[k]->asked(s)
                                   : json_object_get(mat, laws[k]->member) == NULL)
            continue;
        if (asked != NULL)
            return VL_FAIL(err, VL_ESPEC, "the bond laws %s and %s cannot be combined in one material",
                           asked->member, laws[k]->member);
        asked = laws[k];
    }
    *out = asked != NULL ? asked : dflt;
    if (*out == NULL)
        return VL_FAIL(err, VL_EINTERNAL, "no default bond law is registered");
    return VL_OK;
}
