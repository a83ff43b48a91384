#!/bin/bash
# SPDX-License-Identifier: MIT
# The structural checks of `make check` fail where they must: a layer that
# includes a later one (refused by the script and, through the Makefile's
# per-layer include paths, by the compiler), a program that includes a
# private header, a layer that includes another layer's private header, a
# function over 150 lines, a test that returns early without skip(); and pass on a
# clean tree.
source tests/cli_lib.sh
root=$PWD
mk() { mkdir -p "$(dirname "$1")"; cat > "$1"; }
layers="base params model"

# a clean miniature tree
t=$tmp/ok
mk $t/common/base/dl_a.h <<<'#include <stdio.h>'
mk $t/common/params/dl_b.h <<<'#include "dl_a.h"'
mk $t/common/model/dl_c.c <<<'#include "dl_b.h"'
mk $t/host/x.c <<<'#include "dl_c.h"'
mk $t/tests/test_ok.c <<'EOC'
static void test_fine(void **state)
{
    if (!state) {
        skip();
        return;
    }
    assert_true(1);
}
EOC
check "layers: a clean tree passes" bash -c "cd $t && $root/tests/check_layers.sh '$layers' 'base' 2>/dev/null"
check "tests: skip() then return passes" bash -c "cd $t && $root/tests/check_tests.sh"

cp -r $t $tmp/up
mk $tmp/up/common/base/dl_bad.c <<<'#include "dl_b.h"'
expect_error "layers: base including params is refused" "dl_bad.c includes dl_b.h" -- bash -c "cd $tmp/up && $root/tests/check_layers.sh '$layers' 'base'"

cp -r $t $tmp/priv
mk $tmp/priv/common/model/dl_c_impl.h <<<''
mk $tmp/priv/host/y.c <<<'#include "dl_c_impl.h"'
expect_error "layers: a program including a private header is refused" "private header" -- bash -c "cd $tmp/priv && $root/tests/check_layers.sh '$layers' 'base'"

cp -r $t $tmp/privlayer
mk $tmp/privlayer/common/base/dl_a_impl.h <<<''
mk $tmp/privlayer/common/base/dl_a2.c <<<'#include "dl_a_impl.h"'
mk $tmp/privlayer/common/model/dl_d.c <<<'#include "dl_a_impl.h"'
expect_error "layers: a private header included from another layer is refused" "dl_d.c includes dl_a_impl.h, a private header of another layer (base)" -- bash -c "cd $tmp/privlayer && $root/tests/check_layers.sh '$layers' 'base'"
check "layers: a private header inside its layer passes" bash -c "cd $tmp/privlayer && rm common/model/dl_d.c && $root/tests/check_layers.sh '$layers' 'base' 2>/dev/null"

cp -r $t $tmp/fw
mk $tmp/fw/firmware/s.c <<<'#include "dl_b.h"'
expect_error "layers: the firmware beyond base is refused" "firmware/s.c includes dl_b.h" -- bash -c "cd $tmp/fw && $root/tests/check_layers.sh '$layers' 'base'"

cp -r $t $tmp/early
mk $tmp/early/tests/test_early.c <<'EOC'
static void test_quiet(void **state)
{
    if (!state)
        return;
    assert_true(1);
}
EOC
expect_error "tests: an early return is refused" "test_early.c:4 returns early" -- bash -c "cd $tmp/early && $root/tests/check_tests.sh"
# functions over 150 lines (tests/check_functions.sh)
fn() { # fn FILE NAME BODY_LINES: a function whose body has that many lines
    mkdir -p "$(dirname "$1")"
    { printf 'static int %s(int x)\n{\n' "$2"; i=1
      while [ $i -lt "$3" ]; do echo "    x += $i;"; i=$((i + 1)); done; printf '}\n'; } > "$1"
}
fl=$tmp/fl
fn $fl/common/base/dl_a.c ok_fn 150
check "functions: 150 lines pass" bash -c "cd $fl && CHECK_FUNCTIONS_ALLOWED= $root/tests/check_functions.sh"
fn $fl/host/x.c long_fn 151
expect_error "functions: 151 lines are refused" "host/x.c: long_fn is 151 lines" -- bash -c "cd $fl && CHECK_FUNCTIONS_ALLOWED= $root/tests/check_functions.sh"
check "functions: an exception passes" bash -c "cd $fl && CHECK_FUNCTIONS_ALLOWED='host/x.c long_fn' $root/tests/check_functions.sh"
fn $fl/host/x.c long_fn 20
expect_error "functions: a stale exception is refused" "lists host/x.c: long_fn as an exception" -- bash -c "cd $fl && CHECK_FUNCTIONS_ALLOWED='host/x.c long_fn' $root/tests/check_functions.sh"
check "functions: the tree passes" tests/check_functions.sh

# the compiler keeps the layers: the project's own Makefile on a miniature
# tree builds a layer's file that includes a lower layer, and refuses one that
# includes a later layer (its include path does not reach it)
mini=$tmp/mini
mkdir -p "$mini" && cp Makefile VERSION "$mini/"
mk $mini/common/base/dl_a.h <<<'#define DL_A 1'
mk $mini/common/params/dl_b.h <<<'int dl_b(void);'
mk $mini/common/params/dl_b.c <<'EOC'
#include "dl_a.h"
#include "dl_b.h"
int dl_b(void) { return DL_A; }
EOC
mk $mini/common/base/dl_up.c <<<'#include "dl_b.h"'
check "compiler: a layer including a lower one builds" \
    bash -c "cd $mini && make -s BUILD=b b/common/params/dl_b.o >/dev/null 2>&1"
expect_error "compiler: base including params does not build" "dl_b.h" "No such file" \
    -- bash -c "cd $mini && make -s BUILD=b b/common/base/dl_up.o"
check "compiler: base's include path is base alone" \
    bash -c "test \"\$(make -s -C '$root' print-layer-inc-base)\" = '-Icommon/base'"
finish
