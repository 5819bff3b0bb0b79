# SPDX-License-Identifier: MIT
# Spectral ruleset for docs/openapi.json (tests/api/test_openapi.sh lints the document velumd
# serves with it and wants 0 errors and 0 warnings). Every rule of Spectral's OpenAPI set is on,
# including the ones that are off by default, except the one below.
extends: [["spectral:oas", all]]
rules:
  # Contact must have name, url and e-mail: the project publishes no e-mail address (issues go
  # to its tracker, which the url names), and inventing one would be worse than none.
  contact-properties: off
