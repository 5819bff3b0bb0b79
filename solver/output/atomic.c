/* SPDX-License-Identifier: MIT */
/* output/atomic.c: JSON result files (report.json) written all-or-nothing through
 * vl_file_write_atomic (util/files.c, velum/files.h). */

#include "velum/common.h"
#include "velum/output.h"
#include "velum/output_extra.h"

#include <stdlib.h>

int vl_json_write_atomic(const char *dir, const char *name, const json_t *j,
                         struct vl_error *err)
{
    int rc = VL_OK;
    char *text = NULL;

    if (j == NULL)
        VL_FAIL_GOTO(err, VL_EINTERNAL, "vl_json_write_atomic: no JSON value for %s",
                     name != NULL ? name : "(null)");
    /* UTF-8 is kept as it is (no JSON_ENSURE_ASCII); 17 digits make every double round-trip.
     * json_dumpb into our own buffer: jansson's allocator may not be free(). */
    size_t flags = JSON_INDENT(1) | JSON_REAL_PRECISION(17) | JSON_ENCODE_ANY;
    size_t len = json_dumpb(j, NULL, 0, flags);
    if (len == 0)
        VL_FAIL_GOTO(err, VL_EINTERNAL, "cannot encode %s as JSON", name != NULL ? name : "(null)");
    text = malloc(len + 1);
    if (text == NULL)
        VL_FAIL_GOTO(err, VL_ENOMEM, "out of memory encoding %s", name != NULL ? name : "(null)");
    if (json_dumpb(j, text, len, flags) != len)
        VL_FAIL_GOTO(err, VL_EINTERNAL, "JSON encoding of %s changed size", name != NULL ? name : "(null)");
    text[len] = '\n';
    VL_CHECK(vl_file_write_atomic(dir, name, text, len + 1, err));
cleanup:
    free(text);
    return rc;
}
