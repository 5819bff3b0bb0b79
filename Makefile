# SPDX-License-Identifier: MIT
# Velum build. `make` builds libvelum.a, velum-solve and velumd into build/.
# Sources are picked up by wildcard: a new module is a new .c under solver/<module>/ or server/.

PREFIX   ?= /usr/local
DESTDIR  ?=
BUILD    ?= build
CC       ?= cc
# The package flags below are computed when make reads this file, so the targets that install
# packages (run, test, check, fuzz, bench, accuracy) first run config/deps.sh and then build in a
# fresh $(MAKE), which reads them again with the packages in place: each works as the very first
# command on a fresh Debian 12. Which packages each installs: config/packages/*.txt.
# Debian ships serial and MPI builds of HDF5; velum is serial (installing python3-dolfin switches
# the plain hdf5.pc to the MPI build), so ask for the serial one by name where it exists.
HDF5_PC  := $(shell pkg-config --exists hdf5-serial 2>/dev/null && echo hdf5-serial || echo hdf5)
PKGS_LIB := jansson $(HDF5_PC)
PKGS_SRV := libmicrohttpd sqlite3

WARN     := -Wall -Wextra -Wshadow -Wformat=2 -Werror
CSTD     := -std=c11 -D_POSIX_C_SOURCE=200809L -D_DEFAULT_SOURCE
OPT      ?= -O2 -g
SAN      ?=
PKG_CFLAGS := $(shell pkg-config --cflags $(PKGS_LIB) $(PKGS_SRV) 2>/dev/null)
PKG_LIBS_LIB := $(shell pkg-config --libs $(PKGS_LIB) 2>/dev/null)
PKG_LIBS_SRV := $(shell pkg-config --libs $(PKGS_SRV) 2>/dev/null)
CFLAGS_ALL = $(CSTD) $(OPT) $(WARN) $(SAN) -fopenmp -Iinclude -I$(BUILD)/gen $(PKG_CFLAGS) $(CFLAGS)
LDLIBS_LIB = $(PKG_LIBS_LIB) -fopenmp -lm
LDLIBS_SRV = $(PKG_LIBS_SRV) -lpthread

LIB_SRC  := $(sort $(wildcard solver/*/*.c))
LIB_OBJ  := $(patsubst %.c,$(BUILD)/obj/%.o,$(LIB_SRC)) $(BUILD)/obj/gen/schema.o
SRV_SRC  := $(sort $(filter-out server/main.c,$(wildcard server/*.c)))
SRV_OBJ  := $(patsubst %.c,$(BUILD)/obj/%.o,$(SRV_SRC))
UNIT_SRC := $(sort $(wildcard tests/unit/test_*.c))
UNIT_BIN := $(patsubst tests/unit/%.c,$(BUILD)/tests/%,$(UNIT_SRC))
FUZZ_SRC := $(sort $(wildcard tests/fuzz/fuzz_*.c))

LIB      := $(BUILD)/libvelum.a
# velumd's library: core, spec and the models' validation and estimates (what vl_scene_parse
# calls), with what they build to check a scene (the peridynamic lattice for the exact stable
# step, the conduction field on the membrane grid). Compiled without OpenMP (validation builds
# with one thread, so serially) and linked without HDF5: tests/specs/test_velumd_link.sh checks.
# VL_SPEC_ONLY leaves the model registry's run entries NULL (velum/model.h). A model's validation
# is its entry file (solver/models/) or solver/<model>/*_validate.c, both picked up by wildcard.
SPEC_SRC := $(wildcard solver/util/*.c) $(wildcard solver/scene/*.c) \
            $(wildcard solver/*/*_validate.c) solver/membrane/grid.c \
            solver/peri/lattice.c solver/peri/bending.c solver/peri/bonds.c solver/peri/griffith.c \
            solver/reference/peri_refs.c solver/reference/axisym_refs.c solver/thermal/conduction.c \
            $(wildcard solver/material/law_*.c) $(wildcard solver/models/*.c) \
            solver/mesh/outline.c solver/peri/lattice_region.c \
            solver/mesh/msh.c solver/mesh/mesh_shape.c # imported meshes
SPEC_SRC += solver/peri/bond_law.c $(wildcard solver/peri/bondlaw_*.c) # the bond law registry
SPEC_SRC += solver/output/fields.c # the output-field registry's names (no HDF5: fields_h5.c)
SPEC_SRC += solver/peri/pressure.c # the elastic kernels make the follower pressure's normal
SPEC_SRC += solver/peri/bending_clamp.c # the clamps: default depths, checks, the lattice's ghosts
SPEC_SRC += solver/mesh/sheet.c # a geometry's sheet: inside tests and box distances
SPEC_OBJ := $(patsubst %.c,$(BUILD)/obj/nomp/%.o,$(SPEC_SRC)) $(BUILD)/obj/nomp/gen/schema.o
SPEC_LIB := $(BUILD)/libvelum-spec.a
CFLAGS_SPEC = $(filter-out -fopenmp,$(CFLAGS_ALL)) -Wno-unknown-pragmas -DVL_SPEC_ONLY
LDLIBS_SPEC = $(shell pkg-config --libs jansson 2>/dev/null) -lm
SOLVE    := $(BUILD)/bin/velum-solve
DAEMON   := $(BUILD)/bin/velumd
PROGS    := $(SOLVE) $(if $(wildcard server/main.c),$(DAEMON))

.PHONY: all deps run test check bench install clean accuracy fuzz fuzz-build unit pkg-check fresh-test
all: $(LIB) $(PROGS) $(UNIT_BIN)

# every package of every group (a developer's machine); each target below installs its own
deps:
	@sh config/deps.sh service test bench fuzz fresh

# A build without the service packages stops here with what to do, not at a missing header.
pkg-check:
	@pkg-config --exists $(PKGS_LIB) $(PKGS_SRV) 2>/dev/null || { \
	    echo "make: pkg-config does not find $(PKGS_LIB) $(PKGS_SRV):" \
	        "install them with 'sh config/deps.sh service' (make run and make test do it)" >&2; \
	    exit 1; }

$(BUILD)/gen/schema.c: solver/scene/job-spec.schema.json config/embed.sh
	@mkdir -p $(@D)
	sh config/embed.sh vl_schema_text_data $< > $@

# The membrane law registry's table: one entry per `const struct vl_law_def vl_law_NAME = ` line of
# solver/material/law_*.c (velum/law.h), so a new law is one new file.
LAW_SRC  := $(sort $(filter-out solver/material/law_registry.c,$(wildcard solver/material/law_*.c)))
# (made every time, replaced only when it changes, as the bond law table below: a file removed
# must leave the table too)
$(BUILD)/gen/law_table.h: bondlaw-table-check
	@mkdir -p $(@D)
	@sed -n 's/^const struct vl_law_def \(vl_law_[a-z0-9_]*\) = .*/VL_LAW_ENTRY(\1)/p' $(LAW_SRC) \
	    > $@.tmp && (cmp -s $@.tmp $@ && rm -f $@.tmp || mv $@.tmp $@)
$(BUILD)/obj/solver/material/law_registry.o $(BUILD)/obj/nomp/solver/material/law_registry.o: \
    $(BUILD)/gen/law_table.h

# The model registry's table, the same way from solver/models/*.c (velum/model.h).
MODEL_SRC := $(sort $(wildcard solver/models/*.c))
$(BUILD)/gen/model_table.h: bondlaw-table-check
	@mkdir -p $(@D)
	@sed -n 's/^const struct vl_model_def \(vl_model_[a-z0-9_]*\) = .*/VL_MODEL_ENTRY(\1)/p' \
	    $(MODEL_SRC) > $@.tmp && (cmp -s $@.tmp $@ && rm -f $@.tmp || mv $@.tmp $@)
$(BUILD)/obj/solver/scene/model_registry.o $(BUILD)/obj/nomp/solver/scene/model_registry.o: \
    $(BUILD)/gen/model_table.h

$(BUILD)/obj/gen/schema.o: $(BUILD)/gen/schema.c | pkg-check
	@mkdir -p $(@D)
	$(CC) $(CFLAGS_ALL) -c $< -o $@

# The OpenAPI document and the dashboard (server/ui/) embedded in velumd (server/srv_static.c).
UI_SRC   := $(sort $(wildcard server/ui/*))
SRV_OBJ  += $(BUILD)/obj/gen/openapi.o $(patsubst server/ui/%,$(BUILD)/obj/gen/ui/%.o,$(UI_SRC))

# The bond law registry's table: one entry per `const struct vl_peri_bond_law vl_peri_bondlaw_NAME =`
# line of solver/peri/bondlaw_*.c (solver/peri/bond_law.h), so a new bond law is one new file.
BONDLAW_SRC := $(sort $(wildcard solver/peri/bondlaw_*.c))
# (made every time, replaced only when it changes: a law file removed must leave the table too)
$(BUILD)/gen/bondlaw_table.h: bondlaw-table-check
	@mkdir -p $(@D)
	@sed -n 's/^const struct vl_peri_bond_law \(vl_peri_bondlaw_[a-z0-9_]*\) = .*/VL_BOND_LAW(\1)/p' \
	    $(BONDLAW_SRC) > $@.tmp && (cmp -s $@.tmp $@ && rm -f $@.tmp || mv $@.tmp $@)
.PHONY: bondlaw-table-check
bondlaw-table-check:
$(BUILD)/obj/solver/peri/bond_law.o $(BUILD)/obj/nomp/solver/peri/bond_law.o: \
    $(BUILD)/gen/bondlaw_table.h
# The laws with kernels of their own (a `#elif defined(VL_BONDS_LANES)` section, bond_law.h): their
# names as VL_BOND_LAWS_FAST(X, ...) and their files, which bonds.c and bonds_simd.h include.
BONDLAW_FAST := $(shell grep -l '^\#elif defined(VL_BONDS_LANES)' $(BONDLAW_SRC))
$(BUILD)/gen/bondlaw_fast.h: bondlaw-table-check
	@mkdir -p $(@D)
	@{ printf '#define VL_BOND_LAWS_FAST(X, ...)'; \
	  for f in $(BONDLAW_FAST); do n=$${f##*/bondlaw_}; printf ' X(%s, __VA_ARGS__)' $${n%.c}; done; \
	  echo; } > $@.tmp && (cmp -s $@.tmp $@ && rm -f $@.tmp || mv $@.tmp $@)
$(BUILD)/gen/bondlaw_fast_files.h: bondlaw-table-check
	@mkdir -p $(@D)
	@for f in $(abspath $(BONDLAW_FAST)); do echo "#include \"$$f\""; done > $@.tmp && \
	  (cmp -s $@.tmp $@ && rm -f $@.tmp || mv $@.tmp $@)
$(BUILD)/obj/solver/peri/bonds.o $(BUILD)/obj/nomp/solver/peri/bonds.o: \
    $(BUILD)/gen/bondlaw_fast.h $(BUILD)/gen/bondlaw_fast_files.h

$(BUILD)/gen/openapi.c: docs/openapi.json config/embed.sh
	@mkdir -p $(@D)
	sh config/embed.sh srv_openapi_text $< > $@

$(BUILD)/gen/ui/%.c: server/ui/% config/embed.sh
	@mkdir -p $(@D)
	sh config/embed.sh srv_ui_$(subst .,_,$*) $< > $@

$(BUILD)/obj/gen/%.o: $(BUILD)/gen/%.c
	@mkdir -p $(@D)
	$(CC) $(CFLAGS_ALL) -c $< -o $@

$(BUILD)/obj/%.o: %.c | pkg-check
	@mkdir -p $(@D)
	$(CC) $(CFLAGS_ALL) -MMD -MP -c $< -o $@

$(BUILD)/obj/nomp/gen/schema.o: $(BUILD)/gen/schema.c
	@mkdir -p $(@D)
	$(CC) $(CFLAGS_SPEC) -c $< -o $@

$(BUILD)/obj/nomp/%.o: %.c
	@mkdir -p $(@D)
	$(CC) $(CFLAGS_SPEC) -MMD -MP -c $< -o $@

$(SPEC_LIB): $(SPEC_OBJ)
	@mkdir -p $(@D)
	rm -f $@
	ar rcs $@ $^

$(LIB): $(LIB_OBJ)
	@mkdir -p $(@D)
	rm -f $@
	ar rcs $@ $^

# velum-solve links HDF5 statically where the static library is installed (Debian's libhdf5-dev
# ships it): only the objects velum calls come in, with zlib and szip for the filters HDF5
# registers, and not the read-only S3 driver, whose libcurl loads the TLS and Kerberos libraries
# (about 6 MB resident, 40 B per node of a 160,000-node plate) into every run. HDF5_STATIC=0, or
# a system without libhdf5.a, links the shared library as the other programs do. The archive is a
# prerequisite, so that an updated libhdf5-dev (a security fix) is linked in by the next make.
HDF5_STATIC ?= 1
HDF5_A := $(if $(filter 1,$(HDF5_STATIC)),$(firstword $(wildcard $(patsubst -L%,%/libhdf5.a,\
    $(shell pkg-config --libs-only-L $(HDF5_PC) 2>/dev/null)))))
LDLIBS_SOLVE = $(if $(HDF5_A),$(LDLIBS_SPEC) $(HDF5_A) -lsz -lz -ldl -lpthread -fopenmp -lm,$(LDLIBS_LIB))

$(SOLVE): $(BUILD)/obj/solver/velum-solve.o $(LIB) $(HDF5_A)
	@mkdir -p $(@D)
	$(CC) $(CFLAGS_ALL) -o $@ $(filter-out $(HDF5_A),$^) $(LDLIBS_SOLVE) $(LDFLAGS)

$(DAEMON): $(BUILD)/obj/server/main.o $(SRV_OBJ) $(SPEC_LIB)
	@mkdir -p $(@D)
	$(CC) $(CFLAGS_SPEC) -o $@ $^ $(LDLIBS_SRV) $(LDLIBS_SPEC) $(LDFLAGS)

$(BUILD)/tests/test_srv_%: tests/unit/test_srv_%.c $(SRV_OBJ) $(LIB) $(wildcard tests/unit/*.h)
	@mkdir -p $(@D)
	$(CC) $(CFLAGS_ALL) -Itests/unit -Iserver -o $@ $< $(SRV_OBJ) $(LIB) $(LDLIBS_SRV) $(LDLIBS_LIB) $(LDFLAGS)

$(BUILD)/tests/test_%: tests/unit/test_%.c $(LIB) $(wildcard tests/unit/*.h)
	@mkdir -p $(@D)
	$(CC) $(CFLAGS_ALL) -Itests/unit -o $@ $< $(LIB) $(LDLIBS_LIB) $(LDFLAGS)

unit: $(UNIT_BIN)

# make run VELUMD_ARGS='--listen 127.0.0.1:9090': flags for velumd (velumd --help)
run:
	@sh config/deps.sh service
	@$(MAKE) --no-print-directory $(PROGS)
	@sh config/run.sh $(VELUMD_ARGS)

test:
	@sh config/deps.sh service test
	@$(MAKE) --no-print-directory all
	@sh tests/run.sh

# Unit tests under AddressSanitizer and UndefinedBehaviorSanitizer, in their own build tree.
check:
	@sh config/deps.sh service
	$(MAKE) BUILD=build-san OPT="-O1 -g -fno-omit-frame-pointer" \
	    SAN="-fsanitize=address,undefined -fno-sanitize-recover=all" unit build-san/bin/velum-solve
	VELUM_BUILD=build-san sh tests/run.sh --unit-only

# Fuzzing with libFuzzer: tests/fuzz/fuzz_*.c, built with clang and
# -fsanitize=fuzzer,address,undefined into build-fuzz/ (its own libvelum.a and server parsers),
# each run for FUZZ_SECONDS (default 60) from tests/fuzz/corpus/<target>/ (tests/fuzz/run.sh).
FUZZ_CC      ?= $(firstword $(shell command -v clang-14 clang 2>/dev/null) clang-14)
FUZZ_SECONDS ?= 60
FUZZ_BUILD   := build-fuzz
FUZZ_BIN     := $(patsubst tests/fuzz/%.c,$(FUZZ_BUILD)/%,$(FUZZ_SRC))
FUZZ_SRV_OBJ := $(patsubst %,$(FUZZ_BUILD)/obj/server/%.o,srv_hdr srv_router srv_util sha256)
FUZZ_FLAGS   := -O1 -g -fno-omit-frame-pointer
FUZZ_SAN     := -fsanitize=address,undefined -fno-sanitize-recover=undefined

fuzz:
	@sh config/deps.sh service fuzz
	@$(MAKE) --no-print-directory fuzz-build
	sh tests/fuzz/run.sh $(FUZZ_SECONDS)

fuzz-build:
	$(MAKE) BUILD=$(FUZZ_BUILD) CC=$(FUZZ_CC) OPT="$(FUZZ_FLAGS)" WARN="-Wall -Wextra" \
	    SAN="$(FUZZ_SAN) -fsanitize=fuzzer-no-link" $(FUZZ_BUILD)/libvelum.a $(FUZZ_SRV_OBJ)
	$(MAKE) BUILD=$(FUZZ_BUILD) CC=$(FUZZ_CC) OPT="$(FUZZ_FLAGS)" WARN="-Wall -Wextra" \
	    SAN="$(FUZZ_SAN) -fsanitize=fuzzer" $(FUZZ_BIN)

# solver/peri/bonds.c picks its vector ISA per function with #pragma GCC target, which clang
# does not honour: in the fuzz build it is compiled by gcc, uninstrumented (no fuzzed path runs
# the bond loop; the spec parser only sizes the lattice).
FUZZ_GCC_OBJ := $(patsubst %.c,$(FUZZ_BUILD)/obj/%.o,$(wildcard solver/peri/bonds.c))
$(FUZZ_GCC_OBJ): $(FUZZ_BUILD)/obj/%.o: %.c
	@mkdir -p $(@D)
	gcc $(CSTD) -O1 -g -fopenmp -Iinclude -I$(FUZZ_BUILD)/gen $(PKG_CFLAGS) -MMD -MP -c $< -o $@

$(FUZZ_BUILD)/fuzz_%: tests/fuzz/fuzz_%.c $(FUZZ_BUILD)/libvelum.a $(FUZZ_SRV_OBJ)
	$(CC) $(CFLAGS_ALL) -Iserver -o $@ $< $(FUZZ_SRV_OBJ) $(FUZZ_BUILD)/libvelum.a \
	    $(LDLIBS_LIB) $(LDFLAGS)

bench:
	@sh config/deps.sh service bench
	@$(MAKE) --no-print-directory all
	@sh bench/run.sh

accuracy:
	@sh config/deps.sh service bench
	@$(MAKE) --no-print-directory all
	@sh bench/accuracy.sh

# A minimal Debian 12 root (mmdebstrap, as root) that clones the committed HEAD and runs
# `make run`, a curl round trip and `CI=true make test` in it: tests/fresh/fresh_debian.sh.
fresh-test:
	sh tests/fresh/fresh_debian.sh

install: all
	install -d $(DESTDIR)$(PREFIX)/bin $(DESTDIR)$(PREFIX)/lib $(DESTDIR)$(PREFIX)/include
	install -m 755 $(PROGS) $(DESTDIR)$(PREFIX)/bin/
	install -m 644 $(LIB) $(DESTDIR)$(PREFIX)/lib/
	install -m 644 include/velum.h $(DESTDIR)$(PREFIX)/include/
	install -d $(DESTDIR)$(PREFIX)/share/man/man1 $(DESTDIR)$(PREFIX)/share/man/man8 $(DESTDIR)$(PREFIX)/lib/systemd/system
	install -m 644 docs/man/velum-solve.1 $(DESTDIR)$(PREFIX)/share/man/man1/
	install -m 644 docs/man/velumd.8 $(DESTDIR)$(PREFIX)/share/man/man8/
	sed 's|/usr/local/bin/|$(PREFIX)/bin/|' config/velumd.service > $(DESTDIR)$(PREFIX)/lib/systemd/system/velumd.service

clean:
	rm -rf build build-san build-fuzz

-include $(shell find $(BUILD)/obj -name '*.d' 2>/dev/null)

# Releases: `make dist` writes build/velum-VERSION.tar.gz from the committed tree (git archive of
# HEAD: what is not committed is not released); `make distcheck` unpacks it in a fresh folder and
# runs `make test` there, as a packager or a user without git would. VERSION is VL_VERSION of
# include/velum/version.h, the one place it is written.
VERSION := $(shell sed -n 's/^\#define VL_VERSION "\(.*\)"/\1/p' include/velum/version.h)
DIST    := $(BUILD)/velum-$(VERSION).tar.gz

.PHONY: dist distcheck spdx
dist:
	@mkdir -p $(BUILD)
	git archive --format=tar.gz --prefix=velum-$(VERSION)/ -o $(DIST) HEAD
	@echo "wrote $(DIST)"

distcheck: dist
	sh tests/release/distcheck.sh $(DIST)

spdx:
	python3 config/spdx.py --fix
