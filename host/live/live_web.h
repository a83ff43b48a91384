/* SPDX-License-Identifier: MIT */
/* SPDX-FileCopyrightText: 2026 droplab contributors */
#ifndef DROPLAB_HOST_LIVE_WEB_H
#define DROPLAB_HOST_LIVE_WEB_H

/* What an exported lesson carries to run the model itself (docs/web.md):
 * the WebAssembly module as base64 in <script id="wasm">, its glue
 * (droplab-model.js), droplab.js and run_here.js inline, to follow the
 * page's own script.  An empty text when droplab was built without the
 * WebAssembly model (no emcc: the lesson then only plays its recording).
 * Malloc'd (free it); NULL when out of memory or when an asset would close
 * its script element early. */
char *live_web_scripts(int *have_model);

#endif
