/* SPDX-License-Identifier: MIT */
/* velum/version.h: the one place the release version is written.
 *
 * velumd --version, velum-solve --version, GET /v1/service-info, result.h5's velum_version
 * attribute, report.json's velum_version, `make dist`'s tarball name and CITATION.cff all take it
 * from here (tests/specs/test_release.sh checks that they agree). Semantic versioning: the REST
 * API's v1 and the job-spec and result layouts change only by additions within a major version. */
#ifndef VELUM_VERSION_H
#define VELUM_VERSION_H

#define VL_VERSION "0.1.0"

#endif
