/* SPDX-License-Identifier: MIT */
/* SPDX-FileCopyrightText: 2026 droplab contributors */
#include <getopt.h>
#include <stdio.h>
#include <string.h>

#include "commands.h"
#include "dl_scene.h"

static int run(int argc, char **argv)
{
    static const struct option opts[] = {{"show", required_argument, 0, 's'},
                                         {"help", no_argument, 0, 'h'},
                                         {0, 0, 0, 0}};
    const char *show = NULL;
    int c;
    optind = 1;
    while ((c = getopt_long(argc, argv, "", opts, NULL)) != -1) {
        switch (c) {
        case 's': show = optarg; break;
        case 'h':
            printf("usage: droplab scenes [--show NAME]\n\n"
                   "Lists the built-in scenes (droplab run NAME runs one; a scene file\n"
                   "is INI text like the one --show prints, and may hold any lab-file\n"
                   "section).\n");
            return 0;
        default: return cli_usage_error(argv[0]);
        }
    }
    if (optind < argc) {
        cli_error("scenes", "unexpected argument '%s'", argv[optind]);
        return 2;
    }
    size_t n;
    const dl_builtin_scene *b = dl_scene_builtins(&n);
    if (show) {
        const dl_builtin_scene *s = dl_scene_builtin(show);
        if (!s) {
            cli_error("scenes", "--show: no built-in scene '%s' (droplab scenes lists them)", show);
            return 2;
        }
        fputs(s->text, stdout);
        return 0;
    }
    printf("built-in scenes (default: %s)\n", DL_SCENE_DEFAULT);
    for (size_t i = 0; i < n; i++)
        printf("  %-14s %s\n", b[i].name, b[i].summary);
    return 0;
}

const cli_command cmd_scenes = {"scenes", "list the built-in scenes (--show NAME prints one)", run};
