#!/usr/bin/env bash
# SPDX-License-Identifier: MIT
# SPDX-FileCopyrightText: 2026 droplab contributors
#
# droplab live with 60 viewers for 30 s (tests/live/load.mjs): the model's
# clock and the stream's rate hold, frames are dropped per viewer, memory
# stays flat, a viewer that stops reading is dropped.
set -u
source tests/live/env.sh "the load test"
D=${DROPLAB:-build/droplab}
case "$D" in /*) ;; *) D="../../$D" ;; esac
cd tests/live && node load.mjs "$D" 60 30
