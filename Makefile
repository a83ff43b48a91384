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
        libmicrohttpd-dev libqrencode-dev chromium curl help2man emscripten node-acorn jackd2 libjack-jackd2-dev \
        libcurl4-openssl-dev libjson-c-dev gcc-arm-none-eabi picolibc-arm-none-eabi qemu-system-arm \
        fonts-dejavu-core \
        $(if $(shell command -v node 2>/dev/null),,nodejs npm)
# gcc-arm-none-eabi, picolibc-arm-none-eabi, qemu-system-arm: the shaker on a
# Cortex-M4 (firmware/mcu), built and tested under QEMU (make test-mcu).
# clang, libclang-rt-14-dev (libFuzzer and the sanitizer runtimes of
# Debian 12's clang 14) and libomp-14-dev (OpenMP for clang): make fuzz.
# chromium, curl, nodejs and npm: the tests of droplab live.  help2man: the
# man pages of make install, from --help.
# emscripten (and node-acorn, its JavaScript tools' parser): make web only.
# jackd2, libjack-jackd2-dev: the hold's bench through PortAudio with no sound card.
# libcurl4-openssl-dev, libjson-c-dev: the shaker's phyphox client (--hold phyphox:).
# fonts-dejavu-core: the figures' font, with the glyphs of their text (γ, λ, ², √).
PKGS := gsl inih sndfile portaudio-2.0 cairo fontconfig libzip zlib libavformat libavcodec \
        libswscale libavutil libxml-2.0 freexl libmicrohttpd libqrencode jack libcurl json-c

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
.PHONY: all deps test demo bench sanitize sanitize-build sanitize-run clean FORCE stl check examples fuzz fuzz-build fuzz-run fuzz-bins test-deps real-data install uninstall man
.DEFAULT_GOAL := all

# The hold's bench plant: a JACK client (tests/jack_plant.c) around the
# loudspeaker model (tests/plant.c), run by tests/test_shaker_hold.sh and
# make bench; not a test itself.
JACK_PLANT := $(BUILD)/tests/jack_plant

all: $(DROPLAB) $(SHAKER) $(SHAKER_BENCH) $(LAYER_LIBS) $(TEST_BIN) $(EXAMPLE_BIN) $(FUZZ_REPLAY) \
     $(JACK_PLANT)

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
# Where emcc is installed the model in WebAssembly is served and exported
# too ("run here", docs/web.md); without it droplab is built the same
# without them, and the page's "run here" says why it cannot.
# One web tree for every native build (the sanitizer's too: wasm has none).
WEB ?= build/web
# its objects, the GSL headers' link and the test programs, beside the site
WEB_TMP ?= build/web-build
LIVE_WEB := $(if $(shell command -v $(or $(EMCC),emcc) 2>/dev/null),$(WEB)/droplab-model.wasm \
              $(WEB)/droplab-model.js $(WEB)/droplab.js)
$(LIVE_GEN): host/live/embed.sh $(LIVE_PAGE) $(LIVE_WEB)
	@mkdir -p $(dir $@)
	sh host/live/embed.sh $@ $(LIVE_PAGE) $(LIVE_WEB)
$(LIVE_GEN:.c=.o): $(LIVE_GEN)
	$(CC) $(CFLAGS_ALL) -MMD -MP -c $< -o $@
# test_live calls the request, control and session-log parsers on buffers
$(BUILD)/tests/test_live: $(filter-out %/live_http.o,$(LIVE_OBJ))
$(BUILD)/tests/test_live: TEST_EXTRA = $(filter-out %/live_http.o,$(LIVE_OBJ))

# test_phyphox: the phone client (firmware/phyphox.c) against the phone
# emulator (tests/phyphox_emu.c); the fuzz target phyphox: its parsers.
PHYPHOX_TEST_OBJ := $(BUILD)/firmware/phyphox.o $(BUILD)/tests/phyphox_emu.o
$(BUILD)/tests/test_phyphox: $(PHYPHOX_TEST_OBJ)
$(BUILD)/tests/test_phyphox: TEST_EXTRA = $(PHYPHOX_TEST_OBJ) -lpthread
$(BUILD)/tests/test_phyphox: CFLAGS_ALL += -Ifirmware
# test_hold_faults: the host loop with the real phone client against the emulator
$(BUILD)/tests/test_hold_faults: $(PHYPHOX_TEST_OBJ)
$(BUILD)/tests/test_hold_faults: TEST_EXTRA = $(PHYPHOX_TEST_OBJ) -lpthread
$(BUILD)/tests/test_hold_faults: CFLAGS_ALL += -Ifirmware
$(BUILD)/fuzz/replay_phyphox $(BUILD)/fuzz/fuzz_phyphox: $(BUILD)/firmware/phyphox.o
$(BUILD)/fuzz/replay_phyphox $(BUILD)/fuzz/fuzz_phyphox: FUZZ_EXTRA = $(BUILD)/firmware/phyphox.o
$(BUILD)/fuzz/replay_phyphox $(BUILD)/fuzz/fuzz_phyphox: CFLAGS_ALL += -Ifirmware
# The phone on the dish of the hold's end-to-end test (tests/test_hold_phyphox.sh):
# a JACK client around the loudspeaker model (tests/plant.c) feeding the
# phone emulator; not a test itself.
PHYPHOX_PHONE := $(BUILD)/tests/phyphox_phone
all: $(PHYPHOX_PHONE)
$(PHYPHOX_PHONE): tests/phyphox_phone.c tests/plant.c tests/plant.h $(BUILD)/tests/phyphox_emu.o
	@mkdir -p $(dir $@)
	$(CC) $(CFLAGS_ALL) -Itests -MMD -MP tests/phyphox_phone.c tests/plant.c \
	    $(BUILD)/tests/phyphox_emu.o -o $@ $(LDLIBS_ALL) -lpthread

$(BUILD)/shaker: $(FW_OBJ) $(FWLIB)
	$(CC) -o $@ $(FW_OBJ) $(FWLIB) $(LDLIBS_ALL)

$(BUILD)/shaker-bench: $(FWBENCH_SRC:%.c=$(BUILD)/%.o) $(FWLIB)
	$(CC) -o $@ $^ $(LDLIBS_ALL)

$(JACK_PLANT): tests/jack_plant.c tests/plant.c tests/plant.h $(FWLIB)
	@mkdir -p $(dir $@)
	$(CC) $(CFLAGS_ALL) -Itests -MMD -MP tests/jack_plant.c tests/plant.c -o $@ $(FWLIB) $(LDLIBS_ALL)

$(BUILD)/tests/%: tests/%.c $(LIB) $(FWLIB)
	@mkdir -p $(dir $@)
	$(CC) $(CFLAGS_ALL) -Itests -DDL_REAL_DATA='"$(BUILD)/real-data/"' -MMD -MP $< -o $@ $(TEST_EXTRA) $(FWLIB) $(LIB) $(LDLIBS_ALL) -lcmocka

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
fuzz: fuzz-build
	@$(MAKE) --no-print-directory fuzz-run
fuzz-build: deps
	@$(MAKE) --no-print-directory $(DROPLAB)
	@$(MAKE) --no-print-directory -j$(FUZZ_JOBS) BUILD=$(FUZZ_BUILD) CC=$(FUZZ_CC) OPT='-O1 -g' HOT_OPT= \
	    WARN='-Wall -Wextra' SAN='$(FUZZ_SAN)' fuzz-bins
fuzz-run:
	@FUZZ_BUILD=$(FUZZ_BUILD) FUZZ_SECONDS=$(FUZZ_SECONDS) DROPLAB=$(DROPLAB) \
	    tests/fuzz/run.sh $(FUZZ_TARGET)

# The examples: programs against the public API alone (built by `all`, so CI builds them).
$(BUILD)/examples/%: examples/%.c $(LIB)
	@mkdir -p $(dir $@)
	$(CC) $(CFLAGS_ALL) $< -o $@ $(LIB) $(LDLIBS_ALL)

# Structural checks (run by `make test`): the layers use only those before
# them, no function over 150 lines (tests/check_functions.sh), no test
# returns early without skip(), every exported symbol carries its library's prefix, every public
# header compiles alone under plain C11, a program linked against
# libshaker.a alone builds, and the example runs.
check: all
	@tests/check_layers.sh "$(LAYERS)" "$(FW_LAYERS)"
	@tests/check_tests.sh
	@tests/check_functions.sh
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
	@echo "make check: layers (script and compiler), private headers in their layer, no function over 150 lines, no early returns, symbol prefixes, headers alone, libshaker.a alone, examples: ok"

# The browser and load tests' own packages (tests/live/package-lock.json),
# installed by `npm ci` where node is (make deps installs it): never by
# droplab, never at its run time.
test-deps: deps
	@if command -v npm >/dev/null && { [ ! -d tests/live/node_modules ] || \
	    [ tests/live/package-lock.json -nt tests/live/node_modules ]; }; then \
	    echo "make test-deps: npm ci in tests/live"; \
	    (cd tests/live && npm ci --no-audit --no-fund --loglevel=error) && touch tests/live/node_modules; \
	fi

# ---- WebAssembly: the model for a web page (docs/web.md) --------------------
# `make web` builds build/web/: droplab-model.wasm + its glue (emscripten),
# web/droplab.js (the page's wrapper) and a static page.  Only this block
# uses emscripten; the native build never does.  Layers: base, params
# (without the INI reader), model, sim, stats (serial: web/shim/omp.h),
# with the GSL functions they call in web/dl_web_gsl.c.
EMCC ?= emcc
WEB_SRC := $(filter-out common/params/dl_ini.c common/params/dl_lab.c $(MPI_SRC) common/stats/dl_converge.c, \
             $(foreach l,base params model sim stats,$(wildcard common/$(l)/*.c))) \
           $(wildcard web/*.c) host/live/live_json.c
WEB_OBJ := $(WEB_SRC:%.c=$(WEB_TMP)/obj/%.o)
# Debian's emscripten ships its system libraries prebuilt in a frozen cache
# (/usr/share/emscripten/cache, FROZEN_CACHE in its config): used as it is,
# read only, nothing built.  Another emscripten builds them on first use,
# into a writable cache under build/ (many minutes on 2 cores, once).
WEB_SYS_LIBC := /usr/share/emscripten/cache/sysroot/lib/wasm32-emscripten/libc.a
WEB_EM_CACHE ?= $(if $(wildcard $(WEB_SYS_LIBC)),,$(abspath $(WEB_TMP)/em-cache))
# clang warns on every alignment-raising cast and on musl's float NAN
# (gcc checks both on the native build, where they mean something).
# emcc's JavaScript tools need Debian's node-acorn, which a node from
# outside Debian does not search for.
WEB_ENV := NODE_PATH=/usr/share/nodejs$(if $(NODE_PATH),:$(NODE_PATH)) \
           $(if $(WEB_EM_CACHE),EM_CACHE=$(WEB_EM_CACHE) EM_FROZEN_CACHE=)
WEB_CFLAGS = -std=c11 -D_DEFAULT_SOURCE -O2 -ffp-contract=off -fno-math-errno $(filter-out -Wdouble-promotion -Wcast-align,$(WARN)) \
             -Wno-unused-command-line-argument $(LAYER_INC) -Ihost/live -Iweb -Iweb/shim -isystem $(WEB_TMP)/inc \
             -DDROPLAB_VERSION='"$(VERSION)"' -DDROPLAB_GIT='"$(GIT_REV)"'
WEB_EXPORTS := $(shell grep -o '^WEB_API[^=]* [*]*dl_web_[a-z_]*' web/dl_web.c | sed 's/.*dl_web_/_dl_web_/' | tr '\n' ',')_malloc,_free
WEB_LDFLAGS := -O2 -sMODULARIZE=1 -sEXPORT_NAME=droplabModel -sENVIRONMENT=web,node \
               -sALLOW_MEMORY_GROWTH=1 -sFILESYSTEM=0 -sEXPORTED_FUNCTIONS=$(WEB_EXPORTS) \
               -sEXPORTED_RUNTIME_METHODS=cwrap,UTF8ToString
WEB_OUT := $(WEB)/droplab-model.js $(WEB)/droplab-model.wasm
WEB_PAGE := $(addprefix $(WEB)/,app.css app.js run_here.js)
.PHONY: web web-if-emcc
web: $(WEB_OUT) $(WEB)/droplab.js $(WEB)/index.html $(WEB_PAGE)
web-if-emcc:
	@if command -v $(EMCC) >/dev/null; then $(MAKE) --no-print-directory web $(WEB_TMP)/native-probe; \
	 else echo "make web: no $(EMCC) (make deps installs Debian's emscripten): the web tests skip"; fi
$(WEB_TMP)/inc/gsl:
	@mkdir -p $(dir $@)
	ln -sfn /usr/include/gsl $@
$(patsubst %.c,$(WEB_TMP)/obj/%.o,$(wildcard common/sim/dl_certified_*.c)): WEB_CFLAGS += -O3
$(WEB_TMP)/obj/%.o: %.c | $(WEB_TMP)/inc/gsl
	@mkdir -p $(dir $@)
	$(WEB_ENV) $(EMCC) $(WEB_CFLAGS) -MMD -MP -c $< -o $@
$(WEB_OUT) &: $(WEB_OBJ)
	$(WEB_ENV) $(EMCC) $(WEB_LDFLAGS) $(WEB_OBJ) -o $(WEB)/droplab-model.js
# web/dl_web.c built natively, for the node test's bit-identity report
$(WEB_TMP)/native-probe: tests/web/native_probe.c web/dl_web.c host/live/live_json.c $(LIB)
	@mkdir -p $(dir $@)
	$(CC) $(CFLAGS_ALL) -Iweb -Ihost/live $(filter %.c,$^) -o $@ $(LIB) $(LDLIBS_ALL)
$(WEB)/droplab.js: web/droplab.js
	@mkdir -p $(dir $@)
	cp $< $@
# The static page: the live page's files, relative paths, the model run here.
$(WEB_PAGE): $(WEB)/%: host/live/page/%
	@mkdir -p $(dir $@)
	cp $< $@
$(WEB)/index.html: host/live/page/index.html
	@mkdir -p $(dir $@)
	sed -e 's|href="/app.css"|href="app.css"|' \
	    -e 's|<link rel="stylesheet"|<meta name="droplab-here" content="static">\n&|' \
	    -e 's|<script src="/app.js"></script>|<script src="droplab-model.js"></script>\n<script src="droplab.js"></script>\n<script src="app.js"></script>\n<script src="run_here.js"></script>|' \
	    $< > $@.tmp && mv $@.tmp $@


# The build, the checks and the suite (tests/suite.sh).  Under CI the suite
# runs twice: the normal build, then ASan + UBSan with the real files
# hidden, as a fresh clone with nothing beside it runs (the tests that need
# them skip and are counted; the real files' readers are fuzzed under the
# sanitizers all the same), with the fuzz smoke between.
test: deps
	@MAKE='$(MAKE)' BUILD=$(BUILD) CI=$(CI) FUZZ_SMOKE_SECONDS=$(FUZZ_SMOKE_SECONDS) tests/suite.sh

demo: deps
	@$(MAKE) --no-print-directory $(DROPLAB) $(SHAKER)
	$(DROPLAB) demo

# make install [PREFIX=/usr/local] [DESTDIR=]: droplab and shaker in
# PREFIX/bin, a man page for each (and droplab-COMMAND(1) for each command)
# made from their --help by help2man, and the built-in scenes as files in
# PREFIX/share/droplab/scenes/ (to copy and edit; droplab itself needs none
# of them: its scenes are compiled in).
PREFIX ?= /usr/local
BINDIR := $(DESTDIR)$(PREFIX)/bin
MANDIR := $(DESTDIR)$(PREFIX)/share/man/man1
SHAREDIR := $(DESTDIR)$(PREFIX)/share/droplab
DROPLAB_COMMANDS = $(shell $(DROPLAB) --help 2>/dev/null | awk '/^commands:/ { on = 1; next } on && NF { print $$1 }')
man: $(DROPLAB) $(SHAKER)
	@rm -rf $(BUILD)/man && mkdir -p $(BUILD)/man
	help2man --no-info --no-discard-stderr --version-string='$(VERSION)' \
	    --name='a bouncing droplet on a vibrated bath: model, statistics and classroom lab' \
	    -o $(BUILD)/man/droplab.1 $(DROPLAB)
	help2man --no-info --no-discard-stderr --version-string='$(VERSION)' \
	    --name='the signal generator that drives the loudspeaker shaker' -o $(BUILD)/man/shaker.1 $(SHAKER)
	@for c in $(DROPLAB_COMMANDS); do \
	    printf '#!/bin/sh\nexec %s %s "$$@"\n' "$(abspath $(DROPLAB))" "$$c" >$(BUILD)/man/.cmd && chmod +x $(BUILD)/man/.cmd; \
	    what=$$($(DROPLAB) --help | awk -v c="$$c" '$$1 == c { $$1 = ""; sub(/^ +/, ""); print; exit }'); \
	    help2man --no-info --no-discard-stderr --version-string='$(VERSION)' --name="$$what" \
	        -o $(BUILD)/man/droplab-$$c.1 $(BUILD)/man/.cmd || exit 1; \
	    up=$$(echo "droplab-$$c" | tr a-z A-Z); \
	    sed -i "s/\\.cmd/droplab-$$c/g; s/\\.CMD/$$up/g; s/DROPLAB-$$c/$$up/g" $(BUILD)/man/droplab-$$c.1; \
	done; rm -f $(BUILD)/man/.cmd
	@echo "make man: $$(ls $(BUILD)/man | wc -l) pages in $(BUILD)/man"

install: deps
	@$(MAKE) --no-print-directory $(DROPLAB) $(SHAKER) man
	install -d $(BINDIR) $(MANDIR) $(SHAREDIR)/scenes
	install -m 755 $(DROPLAB) $(SHAKER) $(BINDIR)/
	install -m 644 $(BUILD)/man/*.1 $(MANDIR)/
	@for sc in $$($(DROPLAB) scenes | awk 'NR > 1 && NF { print $$1 }'); do \
	    $(DROPLAB) scenes --show $$sc >$(SHAREDIR)/scenes/$$sc.ini || exit 1; done
	@echo "make install: droplab and shaker in $(BINDIR), man pages in $(MANDIR), scenes in $(SHAREDIR)/scenes"

uninstall:
	rm -f $(BINDIR)/droplab $(BINDIR)/shaker $(MANDIR)/droplab.1 $(MANDIR)/droplab-*.1 $(MANDIR)/shaker.1
	rm -rf $(SHAREDIR)

bench: deps
	@$(MAKE) --no-print-directory $(DROPLAB) $(SHAKER_BENCH)
	$(DROPLAB) bench
	$(SHAKER_BENCH)
	@$(MAKE) --no-print-directory $(SHAKER) $(JACK_PLANT)
	BUILD=$(BUILD) firmware/bench/hold_bench.sh
	@$(MAKE) --no-print-directory $(PHYPHOX_PHONE)
	BUILD=$(BUILD) firmware/bench/hold_phyphox_bench.sh
	@$(MAKE) --no-print-directory bench-mcu
	DROPLAB=$(DROPLAB) examples/cluster/scaling.sh
	@if command -v $(EMCC) >/dev/null && command -v node >/dev/null; then \
	    $(MAKE) --no-print-directory web $(WEB_TMP)/native-probe && node tests/web/bench.mjs $(BUILD); \
	 else echo "make bench: no emcc or node: the WebAssembly benchmark is skipped"; fi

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
sanitize: sanitize-build
	@$(MAKE) --no-print-directory sanitize-run
sanitize-build: deps
	@$(MAKE) --no-print-directory BUILD=build-san OPT='-O1 -g' HOT_OPT= \
	    SAN='-fsanitize=address,undefined,float-cast-overflow -fno-sanitize-recover=all -fno-omit-frame-pointer' all
sanitize-run:
	@BUILD=build-san DROPLAB_SANITIZED=1 tests/run.sh

# The real classroom files the tests also read (docs/real-data.md): fetched
# at pinned commits, checked against their sha256, into real-data/.
real-data: deps
	tests/fetch-real-data.sh real-data

clean:
	rm -rf build build-san build-fuzz

-include $(shell find $(BUILD) -name '*.d' 2>/dev/null)

# ---- the shaker on a microcontroller (firmware/mcu/README.md) -------------
# `make firmware-mcu`: build/mcu/shaker-BOARD.elf (and .bin to flash) for a
# Cortex-M4F with Debian's gcc-arm-none-eabi and picolibc, from the same
# firmware/core and common/{base,params} sources as the host; prints flash
# and RAM use.  `make test-mcu`: tests/mcu/run.sh under qemu-system-arm
# (skipped, and said so, where the cross compiler or QEMU is missing).
MCU_CC ?= arm-none-eabi-gcc
MCU_BUILD := $(BUILD)/mcu
MCU_BOARDS := netduinoplus2 blackpill
MCU_ARCH := -mcpu=cortex-m4 -mthumb -mfloat-abi=hard -mfpu=fpv4-sp-d16
MCU_WARN := $(filter-out -Wcast-align,$(WARN))
# size first (the flash goal: 32 kB), speed where the samples are made;
# IEEE arithmetic without contraction either way: the same samples
MCU_OPT = -Os
$(MCU_BUILD)/obj/firmware/core/shk_core.o: MCU_OPT = -O2
MCU_HOLD_DEFS := -DSHK_LOCKIN_MAX_CHUNKS=10 -DHOLD_LEVEL_HIST=64 -DHOLD_BUF=16 -DPLANT_MAX_DELAY=64
MCU_CFLAGS := --specs=picolibc.specs $(MCU_ARCH) -std=c11 -D_DEFAULT_SOURCE -DDL_C_LOCALE_ONLY \
              $(MCU_OPT) -g -ffp-contract=off -fno-math-errno -ffunction-sections -fdata-sections \
              $(MCU_WARN) -Ifirmware/mcu -Ifirmware/core -Icommon/base -Icommon/params \
              -Ifirmware -Itests $(MCU_HOLD_DEFS) \
              -DDROPLAB_VERSION='"$(VERSION)"' -DDROPLAB_GIT='"$(GIT_REV)"'
MCU_LDFLAGS := --specs=picolibc.specs $(MCU_ARCH) -nostartfiles -Wl,--gc-sections -Lfirmware/mcu
# shared by the firmware and its on-target tests
MCU_COMMON := firmware/core/shk_core.c firmware/core/shk_cmd.c common/base/dl_error.c \
              common/base/dl_text.c common/params/dl_params.c firmware/mcu/link.c \
              firmware/mcu/atomic.c firmware/mcu/startup.c
# the closed loop: the host's firmware/hold.c on the core's lock-in and
# controller, smaller buffers; the bench plant is the emulated sensor
MCU_FW := $(MCU_COMMON) firmware/mcu/app.c firmware/mcu/stm32f4.c firmware/mcu/hold_board.c \
          firmware/hold.c firmware/core/shk_lockin.c firmware/core/shk_loop.c tests/plant.c
# picolibc's complex.h has no CMPLX (C11 7.3.9.3): GCC's builtin is it
$(MCU_BUILD)/obj/tests/plant.o: MCU_CFLAGS += '-DCMPLX(x,y)=__builtin_complex((double)(x),(double)(y))'
MCU_TESTS := $(MCU_COMMON) firmware/mcu/tests/harness.c
MCU_ELF := $(MCU_BOARDS:%=$(MCU_BUILD)/shaker-%.elf)
MCU_TEST_ELF := $(MCU_BUILD)/test-core.elf $(MCU_BUILD)/test-mustfail-assert.elf \
                $(MCU_BUILD)/test-mustfail-abort.elf $(MCU_BUILD)/test-mustfail-cassert.elf \
                $(MCU_BUILD)/bench-core.elf
HAVE_MCU_CC := $(shell command -v $(MCU_CC) >/dev/null 2>&1 && echo yes)
.PHONY: firmware-mcu test-mcu mcu-maybe bench-mcu

# the flags (buffer sizes among them) live here: a change rebuilds the lot
$(MCU_BUILD)/obj/%.o: %.c Makefile
	@mkdir -p $(dir $@)
	$(MCU_CC) $(MCU_CFLAGS) -MMD -MP -c $< -o $@

$(MCU_BUILD)/shaker-%.elf: $(MCU_FW:%.c=$(MCU_BUILD)/obj/%.o) $(MCU_BUILD)/obj/firmware/mcu/board_%.o \
                           firmware/mcu/%.ld firmware/mcu/stm32f4.ld
	$(MCU_CC) $(MCU_LDFLAGS) -Tfirmware/mcu/$*.ld -Wl,-Map=$(@:.elf=.map) -o $@ \
	    $(filter %.o,$^) -lm
	arm-none-eabi-objcopy -O binary $@ $(@:.elf=.bin)

$(MCU_BUILD)/test-core.elf: $(MCU_TESTS:%.c=$(MCU_BUILD)/obj/%.o) $(MCU_BUILD)/obj/firmware/mcu/tests/test_core.o
$(MCU_BUILD)/test-mustfail-assert.elf: $(MCU_TESTS:%.c=$(MCU_BUILD)/obj/%.o) $(MCU_BUILD)/obj/firmware/mcu/tests/mustfail_assert.o
$(MCU_BUILD)/test-mustfail-abort.elf: $(MCU_TESTS:%.c=$(MCU_BUILD)/obj/%.o) $(MCU_BUILD)/obj/firmware/mcu/tests/mustfail_abort.o
$(MCU_BUILD)/test-mustfail-cassert.elf: $(MCU_TESTS:%.c=$(MCU_BUILD)/obj/%.o) $(MCU_BUILD)/obj/firmware/mcu/tests/mustfail_cassert.o
$(MCU_BUILD)/bench-core.elf: $(MCU_TESTS:%.c=$(MCU_BUILD)/obj/%.o) $(MCU_BUILD)/obj/firmware/mcu/tests/bench_core.o
$(MCU_TEST_ELF): firmware/mcu/netduinoplus2.ld firmware/mcu/stm32f4.ld
	$(MCU_CC) $(MCU_LDFLAGS) -Tfirmware/mcu/netduinoplus2.ld -Wl,--defsym=STACK_SIZE=0x8000 \
	    -o $@ $(filter %.o,$^) -lm
# the tests see tests/shaker_script.h and tests/shaker_random.h
$(MCU_BUILD)/obj/firmware/mcu/tests/%.o: MCU_CFLAGS += -Itests

firmware-mcu: $(MCU_ELF) $(MCU_TEST_ELF)
	@for e in $(MCU_ELF); do \
	    arm-none-eabi-size -A $$e | awk -v e=$$(basename $$e) \
	        '$$1 ~ /^\.(text|ARM.exidx|init_array|data|tdata)$$/ { f += $$2 } \
	         $$1 ~ /^\.(data|tdata|tbss|bss)$$/ { r += $$2 } $$1 == ".stack" { s = $$2 } \
	         END { printf "%s: flash %d B (%.1f kB), RAM %d B (%.1f kB) + stack %d B\n", e, f, f / 1024, r, r / 1024, s }'; \
	done

# builds the images only where the cross compiler is (make test calls it)
mcu-maybe:
	@if [ "$(HAVE_MCU_CC)" = yes ]; then $(MAKE) --no-print-directory firmware-mcu; \
	 else echo "make: $(MCU_CC) not found: the microcontroller build is skipped (make deps)"; fi

test-mcu: $(if $(HAVE_MCU_CC),firmware-mcu) $(SHAKER) $(BUILD)/tests/mcu_tool
	@BUILD=$(BUILD) bash tests/mcu/run.sh

# The core's cost per frame on the M4 by instruction count (QEMU -icount
# shift=0: one instruction a virtual ns; the image calibrates its timer).
bench-mcu:
	@if [ "$(HAVE_MCU_CC)" = yes ] && command -v qemu-system-arm >/dev/null; then \
	    $(MAKE) --no-print-directory $(MCU_BUILD)/bench-core.elf && \
	    timeout 300 qemu-system-arm -M netduinoplus2 -nographic -monitor none -serial null \
	        -semihosting-config enable=on,target=native,arg=bench -icount shift=0,sleep=off \
	        -kernel $(MCU_BUILD)/bench-core.elf </dev/null; \
	 else echo "bench-mcu: skipped (arm-none-eabi-gcc or qemu-system-arm missing: make deps)"; fi

$(BUILD)/tests/mcu_tool: tests/mcu/mcu_tool.c $(BUILD)/firmware/mcu/link.o $(FWLIB)
	@mkdir -p $(dir $@)
	$(CC) $(CFLAGS_ALL) -Ifirmware/mcu $< $(BUILD)/firmware/mcu/link.o -o $@ $(FWLIB) $(LDLIBS_ALL)
$(BUILD)/firmware/mcu/link.o: CFLAGS_ALL += -Ifirmware/mcu
# the host half of test-mcu: built with everything else
all: $(BUILD)/tests/mcu_tool

# shaker --serial speaks the board's link (firmware/serial_link.c)
FW_OBJ += $(BUILD)/firmware/mcu/link.o
$(BUILD)/shaker: $(BUILD)/firmware/mcu/link.o
$(BUILD)/firmware/serial_link.o: CFLAGS_ALL += -Ifirmware/mcu

# The include path a layer's objects are compiled with (tests/test_checks.sh).
print-layer-inc-%:
	@echo $(LAYER_INC_$*)
