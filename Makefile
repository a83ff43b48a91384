# SPDX-License-Identifier: MIT
# SPDX-FileCopyrightText: 2026 droplab contributors
#
# droplab: `make deps` installs the Debian packages, `make` builds
# build/libdroplab.a and the programs, `make test` runs the suite, `make demo`
# the main job on its embedded defaults, `make bench` the benchmarks,
# `make sanitize` the suite under AddressSanitizer and UBSan.

# Debian packages the project needs (build, tests, figures, hardware).
DEBS := build-essential pkg-config libgsl-dev libinih-dev libsndfile1-dev \
        portaudio19-dev libcmocka-dev libcairo2-dev libcsv-dev locales openscad \
        libfontconfig-dev libzip-dev zlib1g-dev libopenmpi-dev openmpi-bin \
        clang libclang-rt-14-dev libomp-14-dev \
        libavformat-dev libavcodec-dev libswscale-dev libavutil-dev libxml2-dev libfreexl-dev \
        libmicrohttpd-dev libqrencode-dev chromium curl \
        $(if $(shell command -v node 2>/dev/null),,nodejs npm)
# clang, libclang-rt-14-dev (libFuzzer and the sanitizer runtimes of
# Debian 12's clang 14) and libomp-14-dev (OpenMP for clang): make fuzz.
# chromium, curl, nodejs and npm: the tests of droplab live.
PKGS := gsl inih sndfile portaudio-2.0 cairo fontconfig libzip zlib libavformat libavcodec \
        libswscale libavutil libxml-2.0 freexl libmicrohttpd libqrencode

BUILD ?= build
CC ?= cc
VERSION := $(shell cat VERSION 2>/dev/null || echo 0.0.0)
GIT_REV := $(shell git rev-parse --short HEAD 2>/dev/null || echo unknown)

WARN := -Wall -Wextra -Wpedantic -Wshadow -Wstrict-prototypes -Wmissing-prototypes \
        -Wcast-align -Wwrite-strings -Wformat=2 -Wundef -Wnull-dereference \
        -Wdouble-promotion -Wvla
ifeq ($(CI),true)
WARN += -Werror
endif
# -ffp-contract=off: no fused multiply-add contraction, so that results are
# the same on every x86-64 and with every optimisation level (determinism
# tests hash trajectories).  Never the fast-math option: it breaks NaN checks and clamps.
OPT ?= -O2 -g
# The library's layers, in order: each may use only those before it
# (docs/architecture.md; `make check` enforces it on the includes).
LAYERS := base params model sim stats formats lab scene
LAYER_INC := $(LAYERS:%=-Icommon/%)
# Each layer's objects see the headers of their own layer and the layers
# below only (LAYER_INC_<layer>), so an upward include does not compile; the
# programs and tests see every layer and the shaker's core.
inc_acc :=
$(foreach l,$(LAYERS),$(eval inc_acc += -Icommon/$(l))$(eval LAYER_INC_$(l) := $(inc_acc)))
INC = $(LAYER_INC) -Ifirmware/core
CFLAGS_ALL = -std=c11 -D_DEFAULT_SOURCE $(OPT) -ffp-contract=off -fno-math-errno $(WARN) \
             -fopenmp $(INC) -DDROPLAB_VERSION='"$(VERSION)"' \
             -DDROPLAB_GIT='"$(GIT_REV)"' $(SAN) \
             $(shell pkg-config --cflags $(PKGS) 2>/dev/null) $(CFLAGS)
LDLIBS_ALL = $(SAN) -fopenmp $(shell pkg-config --libs $(PKGS) 2>/dev/null) $(MPI_LIBS) -lcsv -lm $(LDLIBS)

# The certified contact search runs its Taylor models in small fixed loops
# that -O3 unrolls: 3-5 % off its cost (bench --suite solver).  IEEE
# semantics are kept (no reassociation without fast-math): the events are
# bit-identical to -O2.  Empty for the sanitizer build.
HOT_OPT ?= -O3
$(patsubst %.c,$(BUILD)/%.o,$(wildcard common/sim/dl_certified_*.c)): CFLAGS_ALL += $(HOT_OPT)

# Open MPI (optional): the MPI executor common/stats/dl_jobs_mpi.c is built
# when pkg-config finds ompi-c (make deps installs it); without it droplab is
# the same serial program and refuses to run as several MPI ranks.
MPI_SRC := common/stats/dl_jobs_mpi.c
HAVE_MPI := $(shell pkg-config --exists ompi-c 2>/dev/null && echo yes)
ifeq ($(HAVE_MPI),yes)
MPI_LIBS := $(shell pkg-config --libs ompi-c)
$(BUILD)/$(MPI_SRC:.c=.o): CFLAGS_ALL += $(shell pkg-config --cflags ompi-c)
$(BUILD)/common/stats/dl_jobs.o: CFLAGS_ALL += -DDL_HAVE_MPI
else
MPI_EXCLUDE := $(MPI_SRC)
endif

COMMON_SRC := $(filter-out $(MPI_EXCLUDE),$(foreach l,$(LAYERS),$(wildcard common/$(l)/*.c)))
HOST_SRC := $(wildcard host/*.c)
# droplab live's parts (host/live/) and its page, compiled into the binary
# by host/live/embed.sh (no file of the tree is read at run time).
LIVE_SRC := $(wildcard host/live/*.c)
LIVE_PAGE := $(sort $(wildcard host/live/page/*))
LIVE_GEN := $(BUILD)/host/live/live_assets.c
FWCORE_SRC := $(wildcard firmware/core/*.c)
FW_SRC := $(wildcard firmware/*.c)
FWBENCH_SRC := $(wildcard firmware/bench/*.c)
TEST_SRC := $(wildcard tests/test_*.c)
EXAMPLE_SRC := $(wildcard examples/*.c)
EXAMPLE_BIN := $(EXAMPLE_SRC:examples/%.c=$(BUILD)/examples/%)

COMMON_OBJ := $(COMMON_SRC:%.c=$(BUILD)/%.o)
HOST_OBJ := $(HOST_SRC:%.c=$(BUILD)/%.o)
LIVE_OBJ := $(LIVE_SRC:%.c=$(BUILD)/%.o) $(LIVE_GEN:.c=.o)
FWCORE_OBJ := $(FWCORE_SRC:%.c=$(BUILD)/%.o)
FW_OBJ := $(FW_SRC:%.c=$(BUILD)/%.o)
TEST_BIN := $(TEST_SRC:tests/%.c=$(BUILD)/tests/%)
# Fuzz targets (tests/fuzz/README.md): one line each in tests/fuzz/targets.txt.
FUZZ_TARGETS := $(shell awk '!/^\#/ && NF { print $$1 }' tests/fuzz/targets.txt 2>/dev/null)
FUZZ_REPLAY := $(FUZZ_TARGETS:%=$(BUILD)/fuzz/replay_%)

# One small library per layer (build/lib/libdl_LAYER.a), and libdroplab.a,
# all of them in one archive, for the host tool, the tests and the examples.
layer_obj = $(patsubst %.c,$(BUILD)/%.o,$(filter-out $(MPI_EXCLUDE),$(wildcard common/$(1)/*.c)))
LAYER_LIBS := $(LAYERS:%=$(BUILD)/lib/libdl_%.a)
$(foreach l,$(LAYERS),$(eval $(call layer_obj,$(l)): INC = $$(LAYER_INC_$(l))))
LIB := $(BUILD)/libdroplab.a
# The shaker's portable core (firmware/core/) is a library of its own so that
# tests render it to memory with no audio device.  It carries the two layers
# it uses (base, params), so a program linked against libshaker.a alone
# builds: the firmware never sees the model or the simulation.
FWLIB := $(if $(FWCORE_SRC),$(BUILD)/libshaker.a)
FW_LAYERS := base params
DROPLAB := $(BUILD)/droplab
SHAKER := $(if $(FW_SRC),$(BUILD)/shaker)
SHAKER_BENCH := $(if $(FWBENCH_SRC),$(BUILD)/shaker-bench)

.SECONDEXPANSION:
.PHONY: all deps test demo bench sanitize clean FORCE stl check examples fuzz fuzz-bins test-deps
.DEFAULT_GOAL := all

all: $(DROPLAB) $(SHAKER) $(SHAKER_BENCH) $(LAYER_LIBS) $(TEST_BIN) $(EXAMPLE_BIN) $(FUZZ_REPLAY)

examples: $(EXAMPLE_BIN)

# Installs only what is missing; quick (one dpkg-query) when all is there.
# As root apt-get runs directly, otherwise through sudo.
deps:
	@missing=$$(for p in $(DEBS); do dpkg-query -W -f='$${Status}\n' $$p 2>/dev/null \
	    | grep -q 'install ok installed' || echo $$p; done); \
	if [ -n "$$missing" ]; then \
	    echo "make deps: installing" $$missing; \
	    if [ "$$(id -u)" -eq 0 ]; then sudo=; \
	    elif command -v sudo >/dev/null; then sudo=sudo; \
	    else echo "make deps: not root and no sudo: install as root:" $$missing >&2; exit 1; fi; \
	    $$sudo apt-get update -qq && $$sudo env DEBIAN_FRONTEND=noninteractive \
	        apt-get install -y -qq --no-install-recommends $$missing; \
	fi

# Objects that print the version are rebuilt when the commit changes.
REV_USERS := $(shell grep -l 'DROPLAB_GIT\|DROPLAB_VERSION' common/*/*.c host/*.c host/live/*.c firmware/*.c 2>/dev/null)
$(REV_USERS:%.c=$(BUILD)/%.o) $(TEST_BIN): $(BUILD)/rev.stamp
$(BUILD)/rev.stamp: FORCE
	@mkdir -p $(BUILD)
	@echo '$(VERSION) $(GIT_REV)' | cmp -s - $@ || echo '$(VERSION) $(GIT_REV)' > $@
FORCE:

$(BUILD)/%.o: %.c
	@mkdir -p $(dir $@)
	$(CC) $(CFLAGS_ALL) -MMD -MP -c $< -o $@

$(LIB): $(COMMON_OBJ)
	@rm -f $@
	ar rcs $@ $^

$(BUILD)/lib/libdl_%.a: $$(call layer_obj,%)
	@mkdir -p $(dir $@)
	@rm -f $@
	ar rcs $@ $^

$(BUILD)/libshaker.a: $(FWCORE_OBJ) $(foreach l,$(FW_LAYERS),$(call layer_obj,$(l)))
	@rm -f $@
	ar rcs $@ $^

$(DROPLAB): $(HOST_OBJ) $(LIVE_OBJ) $(LIB)
	$(CC) -o $@ $(HOST_OBJ) $(LIVE_OBJ) $(LIB) $(LDLIBS_ALL) -lpthread

$(HOST_OBJ) $(LIVE_OBJ) $(BUILD)/tests/test_live: CFLAGS_ALL += -Ihost/live
$(LIVE_GEN): host/live/embed.sh $(LIVE_PAGE)
	@mkdir -p $(dir $@)
	sh host/live/embed.sh $@ $(LIVE_PAGE)
$(LIVE_GEN:.c=.o): $(LIVE_GEN)
	$(CC) $(CFLAGS_ALL) -MMD -MP -c $< -o $@
# test_live calls the request, control and session-log parsers on buffers
$(BUILD)/tests/test_live: $(filter-out %/live_http.o,$(LIVE_OBJ))
$(BUILD)/tests/test_live: TEST_EXTRA = $(filter-out %/live_http.o,$(LIVE_OBJ))

$(BUILD)/shaker: $(FW_OBJ) $(FWLIB)
	$(CC) -o $@ $(FW_OBJ) $(FWLIB) $(LDLIBS_ALL)

$(BUILD)/shaker-bench: $(FWBENCH_SRC:%.c=$(BUILD)/%.o) $(FWLIB)
	$(CC) -o $@ $^ $(LDLIBS_ALL)

$(BUILD)/tests/%: tests/%.c $(LIB) $(FWLIB)
	@mkdir -p $(dir $@)
	$(CC) $(CFLAGS_ALL) -Itests -MMD -MP $< -o $@ $(TEST_EXTRA) $(FWLIB) $(LIB) $(LDLIBS_ALL) -lcmocka

# Fuzz targets.  replay_NAME (every build, the sanitizer's included): the
# target with a main that replays files, run by tests/test_fuzz_replay.sh
# on the stored corpus.  fuzz_NAME (make fuzz only): the same target with
# libFuzzer.
FUZZ_DEPS := tests/fuzz/fuzz.h tests/fuzz/fuzz_util.c tests/shaker_script.h
# A target of host code names its objects in FUZZ_EXTRA (live: the request,
# control and session-log parsers, without the server).
$(BUILD)/fuzz/replay_live $(BUILD)/fuzz/fuzz_live: FUZZ_EXTRA = $(filter-out %/live_http.o,$(LIVE_OBJ))
$(BUILD)/fuzz/replay_live $(BUILD)/fuzz/fuzz_live: CFLAGS_ALL += -Ihost/live
$(BUILD)/fuzz/replay_live $(BUILD)/fuzz/fuzz_live: $(filter-out %/live_http.o,$(LIVE_OBJ))
$(BUILD)/fuzz/replay_%: tests/fuzz/fuzz_%.c tests/fuzz/replay.c $(FUZZ_DEPS) $(LIB) $(FWLIB)
	@mkdir -p $(dir $@)
	$(CC) $(CFLAGS_ALL) -Itests -Itests/fuzz $< tests/fuzz/replay.c tests/fuzz/fuzz_util.c -o $@ \
	    $(FUZZ_EXTRA) $(FWLIB) $(LIB) $(LDLIBS_ALL)

$(BUILD)/fuzz/fuzz_%: tests/fuzz/fuzz_%.c $(FUZZ_DEPS) $(LIB) $(FWLIB)
	@mkdir -p $(dir $@)
	$(CC) $(CFLAGS_ALL) -Itests -Itests/fuzz -fsanitize=fuzzer $< tests/fuzz/fuzz_util.c -o $@ \
	    $(FUZZ_EXTRA) $(FWLIB) $(LIB) $(LDLIBS_ALL)

fuzz-bins: $(FUZZ_TARGETS:%=$(BUILD)/fuzz/fuzz_%)

# make fuzz [FUZZ_SECONDS=60] [FUZZ_TARGET=lab]: builds the library and the
# targets with clang, libFuzzer, ASan and UBSan in $(FUZZ_BUILD)/ and runs
# each target that long from its seeds (tests/fuzz/run.sh).  Warnings are
# not errors there: clang's set differs from gcc's, which gates them.
FUZZ_SECONDS ?= 60
FUZZ_SMOKE_SECONDS ?= 2
FUZZ_BUILD ?= build-fuzz
FUZZ_CC ?= clang
# the clang build is most of the smoke run's time: both cores
FUZZ_JOBS ?= 2
FUZZ_SAN := -fsanitize=fuzzer-no-link,address,undefined -fno-sanitize-recover=all \
            -fno-omit-frame-pointer
fuzz: deps
	@$(MAKE) --no-print-directory $(DROPLAB)
	@$(MAKE) --no-print-directory -j$(FUZZ_JOBS) BUILD=$(FUZZ_BUILD) CC=$(FUZZ_CC) OPT='-O1 -g' HOT_OPT= \
	    WARN='-Wall -Wextra' SAN='$(FUZZ_SAN)' fuzz-bins
	@FUZZ_BUILD=$(FUZZ_BUILD) FUZZ_SECONDS=$(FUZZ_SECONDS) DROPLAB=$(DROPLAB) \
	    tests/fuzz/run.sh $(FUZZ_TARGET)

# The examples: programs against the public API alone (built by `all`, so CI builds them).
$(BUILD)/examples/%: examples/%.c $(LIB)
	@mkdir -p $(dir $@)
	$(CC) $(CFLAGS_ALL) $< -o $@ $(LIB) $(LDLIBS_ALL)

# Structural checks (run by `make test`): the layers use only those before
# them, no test returns early without skip(), every exported symbol carries its library's prefix, every public
# header compiles alone under plain C11, a program linked against
# libshaker.a alone builds, and the example runs.
check: all
	@tests/check_layers.sh "$(LAYERS)" "$(FW_LAYERS)"
	@tests/check_tests.sh
	@bad=$$(nm -g --defined-only $(LIB) | awk 'NF == 3 && $$3 !~ /^dl_/ { print $$3 }'); \
	 bad=$$bad$$(nm -g --defined-only $(BUILD)/libshaker.a | awk 'NF == 3 && $$3 !~ /^(shk|dl)_/ { print " " $$3 }'); \
	 if [ -n "$$bad" ]; then echo "make check: symbols without their library's prefix:$$bad" >&2; exit 1; fi
	@$(foreach l,$(LAYERS),for h in common/$(l)/*.h; do \
	    echo "#include \"$$(basename $$h)\"" | $(CC) -std=c11 -Wall -Wextra -Wpedantic $(if $(filter true,$(CI)),-Werror) \
	        -fsyntax-only $(LAYER_INC_$(l)) -x c - || { echo "make check: $$h does not compile alone on its layer's include path" >&2; exit 1; }; \
	 done &&) for h in firmware/core/*.h; do \
	    echo "#include \"$$(basename $$h)\"" | $(CC) -std=c11 -Wall -Wextra -Wpedantic $(if $(filter true,$(CI)),-Werror) \
	        -fsyntax-only $(FW_LAYERS:%=-Icommon/%) -Ifirmware/core -x c - || { echo "make check: $$h does not compile alone" >&2; exit 1; }; \
	 done
	@# the compiler keeps the layers: an upward include does not build
	@printf '#include "dl_params.h"\n' | $(CC) -std=c11 -fsyntax-only $(LAYER_INC_base) -x c - 2>/dev/null \
	    && { echo "make check: base's include path reaches params" >&2; exit 1; } || true
	@printf '#include "shk_core.h"\nint main(void) { shk_ctl c; dl_err e;\n  return shk_ctl_init(&c, 48000.0, 80.0, 0.5, 0.5, &e) != DL_OK; }\n' \
	    | $(CC) -std=c11 -Ifirmware/core $(FW_LAYERS:%=-Icommon/%) -x c - -x none -o $(BUILD)/check-shaker-alone $(BUILD)/libshaker.a -lm \
	    && $(BUILD)/check-shaker-alone || { echo "make check: a program linked against libshaker.a alone does not build or run" >&2; exit 1; }
	@$(BUILD)/examples/trajectory 0.37 | grep -q '^first\|^[0-9]' || { echo "make check: the example printed no impact" >&2; exit 1; }
	@echo "make check: layers (script and compiler), no early returns, symbol prefixes, headers alone, libshaker.a alone, examples: ok"

# The browser and load tests' own packages (tests/live/package-lock.json),
# installed by `npm ci` where node is (make deps installs it): never by
# droplab, never at its run time.
test-deps: deps
	@if command -v npm >/dev/null && { [ ! -d tests/live/node_modules ] || \
	    [ tests/live/package-lock.json -nt tests/live/node_modules ]; }; then \
	    echo "make test-deps: npm ci in tests/live"; \
	    (cd tests/live && npm ci --no-audit --no-fund --loglevel=error) && touch tests/live/node_modules; \
	fi

# Under CI the suite runs twice: the normal build, then ASan + UBSan.
test: deps test-deps
	@$(MAKE) --no-print-directory all
	@$(MAKE) --no-print-directory check
	@BUILD=$(BUILD) tests/run.sh
ifeq ($(CI),true)
	@$(MAKE) --no-print-directory fuzz FUZZ_SECONDS=$(FUZZ_SMOKE_SECONDS)
	@$(MAKE) --no-print-directory sanitize
endif

demo: deps
	@$(MAKE) --no-print-directory $(DROPLAB)
	$(DROPLAB) demo

bench: deps
	@$(MAKE) --no-print-directory $(DROPLAB) $(SHAKER_BENCH)
	$(DROPLAB) bench
	$(SHAKER_BENCH)
	DROPLAB=$(DROPLAB) examples/cluster/scaling.sh

# The printable parts for a lab file, at print resolution:
#   make stl [LAB=my-lab.ini] [ADJUST=radius]
# writes $(BUILD)/hardware/params.scad and dish.stl, adapter.stl beside it.
HW_MODELS := dish adapter
stl: deps
	@$(MAKE) --no-print-directory $(DROPLAB)
	@mkdir -p $(BUILD)/hardware
	cp hardware/droplab.scad $(HW_MODELS:%=hardware/%.scad) $(BUILD)/hardware/
	$(DROPLAB) hardware $(if $(LAB),--lab $(LAB)) --adjust $(or $(ADJUST),none) \
	    --out $(BUILD)/hardware/params.scad
	for m in $(HW_MODELS); do \
	    env -u DISPLAY openscad -q -o $(BUILD)/hardware/$$m.stl $(BUILD)/hardware/$$m.scad || exit 1; \
	done

# The suite again, built with AddressSanitizer and UBSan in its own tree.
sanitize: deps
	@$(MAKE) --no-print-directory BUILD=build-san OPT='-O1 -g' HOT_OPT= \
	    SAN='-fsanitize=address,undefined,float-cast-overflow -fno-sanitize-recover=all -fno-omit-frame-pointer' all
	@BUILD=build-san DROPLAB_SANITIZED=1 tests/run.sh

clean:
	rm -rf build build-san build-fuzz

-include $(shell find $(BUILD) -name '*.d' 2>/dev/null)

# The include path a layer's objects are compiled with (tests/test_checks.sh).
print-layer-inc-%:
	@echo $(LAYER_INC_$*)
