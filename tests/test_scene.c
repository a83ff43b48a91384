/* SPDX-License-Identifier: MIT */
/* SPDX-FileCopyrightText: 2026 droplab contributors */
/* Scene files: the built-ins, every key checked, contradictions named. */
#include <stdlib.h>
#include <string.h>
#include <unistd.h>

#include "dl_scene.h"
#include "dl_scene_run.h"
#include "test_util.h"

static void test_builtins_parse(void **state)
{
    (void)state;
    size_t n;
    const dl_builtin_scene *b = dl_scene_builtins(&n);
    assert_true(n >= 7);
    const char *required[] = {"erratic", "confinement", "histogram", "diffusion",
                              "sweep",   "bouncing-ball", "ring"};
    for (size_t i = 0; i < sizeof required / sizeof required[0]; i++)
        assert_non_null(dl_scene_builtin(required[i]));
    assert_non_null(dl_scene_builtin(DL_SCENE_DEFAULT));
    for (size_t i = 0; i < n; i++) {
        dl_scene sc;
        dl_err err;
        assert_ok(dl_scene_load_string(b[i].text, b[i].name, &sc, &err), err);
        assert_string_equal(sc.name, b[i].name);
    }
}

static void test_paper_scenes_match_the_spec(void **state)
{
    (void)state;
    dl_scene sc;
    dl_err err;
    /* histogram: 299 starts x0 = k/300, k = 1..299, T = 80, exactly as the
     * paper computes them (the same bits as droplab histogram's starts) */
    assert_ok(dl_scene_load_string(dl_scene_builtin("histogram")->text, "h", &sc, &err), err);
    assert_int_equal(sc.starts, 299);
    double x0[300];
    dl_scene_starts(&sc, x0);
    for (int k = 1; k <= 299; k++)
        assert_true(x0[k - 1] == (double)k / 300.0);
    assert_true(sc.T_max == 80.0 && sc.params.gamma_ratio == 1.047);
    /* diffusion and sweep: 300 starts x0 = k/300, k = 0..299 */
    const char *diff[] = {"diffusion", "sweep"};
    for (int i = 0; i < 2; i++) {
        assert_ok(dl_scene_load_string(dl_scene_builtin(diff[i])->text, "d", &sc, &err), err);
        assert_int_equal(sc.starts, 300);
        dl_scene_starts(&sc, x0);
        for (int k = 0; k < 300; k++)
            assert_true(x0[k] == (double)k / 300.0);
    }
    /* a grid: x0_first + k x0_step */
    assert_ok(dl_scene_load_string("[scene]\nname = g\n[ensemble]\nstarts = 3\nx0_first = 0.5\n"
                                   "x0_step = 0.25\n[outputs]\nstatistics = velocity\n"
                                   "velocity_rate_hz = 30\n",
                                   "g", &sc, &err),
              err);
    dl_scene_starts(&sc, x0);
    assert_true(x0[0] == 0.5 && x0[1] == 0.75 && x0[2] == 1.0);
    /* the ring: 88 wavelengths around the paper's 66.3 mm centreline */
    assert_ok(dl_scene_load_string(dl_scene_builtin("ring")->text, "r", &sc, &err), err);
    assert_true(sc.geometry == DL_GEOMETRY_RING && sc.ring_wavelengths == 88.0);
    assert_close(88.0 * sc.params.wavelength_mm, 2.0 * M_PI * 66.3, 1e-4);
    /* the bouncing ball: no wave, classic law, constant restitution */
    assert_ok(dl_scene_load_string(dl_scene_builtin("bouncing-ball")->text, "b", &sc, &err), err);
    assert_int_equal(sc.wave, 0);
    assert_true(sc.params.wave_coupling_mm == 0.0);
    assert_true(sc.law == DL_LAW_CLASSIC && sc.restitution_normal == 0.8);
}

static void test_lab_sections_inside_a_scene(void **state)
{
    (void)state;
    dl_scene sc;
    dl_err err;
    const char *text = "[scene]\nname = mine\n[bath]\ngamma_ratio = 1.02\n[numerics]\n"
                       "dt_TF = 0.0005\nsolver = certified\nsolver_tolerance = 1e-9\n";
    assert_ok(dl_scene_load_string(text, "mine.ini", &sc, &err), err);
    assert_true(sc.params.gamma_ratio == 1.02 && sc.params.dt_TF == 0.0005);
    assert_string_equal(sc.solver, "certified");
    assert_true(sc.params.solver_tolerance == 1e-9);
}

typedef struct bad_scene {
    const char *text;
    const char *needles[3];
} bad_scene;

static void test_bad_scenes_name_the_line(void **state)
{
    (void)state;
    static const bad_scene cases[] = {
        {"[scene]\nname = x\n[physics]\nwobble = 1\n", {"s.ini:4:", "wobble", "allowed"}},
        {"[physics]\nlaw = newton\n", {"s.ini:2:", "law", "paper, classic"}},
        {"[physics]\ngeometry = ring\nring_wavelengths = 87.7\n",
         {"s.ini:3:", "ring_wavelengths", "whole number"}},
        {"[physics]\ngeometry = ring\n", {"s.ini:2:", "87.7", "ring_wavelengths = 88"}},
        {"[physics]\nring_wavelengths = 88\n", {"s.ini:2:", "needs geometry = ring", ""}},
        {"[physics]\ngeometry = ring\nring_wavelengths = 88\n",
         {"s.ini:3:", "wavelength_mm = 4.7338089", "channel_radius_mm = 66.5268"}},
        {"[outputs]\nstatistics = histogram\nvelocity_rate_hz = 0\n",
         {"s.ini:3:", "velocity sampling", ""}},
        {"[outputs]\nstatistics = velocity, wobble\n", {"s.ini:2:", "wobble", "histogram"}},
        {"[numerics]\npreset = paper\nsolver = certified\n", {"s.ini:3:", "contradicts", ""}},
        {"[physics]\nrestitution_normal = 0.5\nrestitution_tangential = 1\n",
         {"s.ini:3:", "law = classic", ""}},
        {"[physics]\nshadowing = stick\n", {"s.ini:2:", "certified", ""}},
        {"[ensemble]\nstarts = 0\n", {"s.ini:2:", "starts", "allowed 1 to"}},
        {"[ensemble]\nsweep = 1.047:1.000:0.001\n", {"s.ini:2:", "FROM:TO:STEP", ""}},
        /* not numbers to sscanf's leniency: NaN, infinity, a decimal comma,
         * and a range that would need 4.7e10 models */
        {"[ensemble]\nsweep = nan:1:0.001\n", {"s.ini:2:", "FROM:TO:STEP", ""}},
        {"[ensemble]\nsweep = 1:1:inf\n", {"s.ini:2:", "FROM:TO:STEP", ""}},
        {"[ensemble]\nsweep = 1,0:1.047:0.001\n", {"s.ini:2:", "FROM:TO:STEP", ""}},
        {"[ensemble]\nsweep = 1.0:1.047:1e-12\n", {"s.ini:2:", "at most 100000 values", ""}},
        {"[outputs]\nstatistics = sweep\n", {"s.ini:2:", "sweep = FROM:TO:STEP", ""}},
        {"[bath]\ngamma_ratio = 9\n", {"s.ini:2:", "gamma_ratio", "allowed 0 to 2"}},
        {"[outputs]\nstatistics = diffusion\n", {"s.ini:2:", "starts >= 2", ""}},
        {"name = x\n", {"s.ini:1:", "outside any", ""}},
        {"[physics]\nthis line is wrong\n", {"s.ini:2:", "not an INI line", ""}},
        {"[physics]\nlaw = classic\n  drag = on\n", {"s.ini:3:", "indented", "law"}},
        {"[ensemble]\nstarts = 50\n", {"s.ini:2:", "x0_step = 0", "every start"}},
        {"[numerics]\npreset = exact\nsolver_tolerance = 1e-3\n",
         {"s.ini:3:", "solver_tolerance", "contradicts preset = exact"}},
        {"[physics]\nshadowing = moving\n[numerics]\npreset = exact\n",
         {"s.ini:2:", "shadowing = moving", "preset = paper"}},
    };
    for (size_t i = 0; i < sizeof cases / sizeof cases[0]; i++) {
        dl_scene sc;
        dl_err err;
        memset(err.msg, 0, sizeof err.msg);
        if (dl_scene_load_string(cases[i].text, "s.ini", &sc, &err) != DL_EINVAL) {
            print_error("case %zu was accepted:\n%s\n", i, cases[i].text);
            fail();
        }
        for (int j = 0; j < 3; j++)
            assert_contains(err.msg, cases[i].needles[j]);
    }
}

/* A solver never switches the physics: the certified solver keeps the
 * paper's shadowing (the converged model) unless the scene names stick, as
 * the bouncing-ball scene does. */
static void test_certified_scene_sticks(void **state)
{
    (void)state;
    dl_scene sc;
    dl_err err;
    assert_ok(dl_scene_load_string(dl_scene_builtin("bouncing-ball")->text, "b", &sc, &err), err);
    assert_int_equal(sc.shadowing, DL_SHADOW_STICK);
    assert_ok(dl_scene_load_string("[numerics]\npreset = exact\n", "e", &sc, &err), err);
    assert_int_equal(sc.shadowing, DL_SHADOW_PAPER);
    assert_string_equal(sc.solver, "certified");
}

/* The radius droplab hardware --adjust radius prints for 88 wavelengths
 * (66.52676621 mm, or the README's 66.5268 mm) makes a valid ring. */
static void test_ring_from_adjusted_radius(void **state)
{
    (void)state;
    const char *radii[] = {"66.52676621", "66.5268"};
    for (int i = 0; i < 2; i++) {
        char text[256];
        snprintf(text, sizeof text, "[channel]\nchannel_radius_mm = %s\n[physics]\ngeometry = ring\n",
                 radii[i]);
        dl_scene sc;
        dl_err err;
        assert_ok(dl_scene_load_string(text, "r.ini", &sc, &err), err);
        assert_true(sc.ring_wavelengths == 88.0);
    }
}

static void test_missing_scene_file(void **state)
{
    (void)state;
    dl_scene sc;
    dl_err err;
    assert_int_equal(dl_scene_load("/nonexistent/scene.ini", &sc, &err), DL_EIO);
    assert_contains(err.msg, "/nonexistent/scene.ini");
}

/* Issue 16, fault 5: a NUL in a scene file is refused with its line, not
 * read as the end of the line ("T_max = 1\0" "00" as 1). */
static void test_nul_refused(void **state)
{
    (void)state;
    char path[] = "/tmp/droplab-scene-nul-XXXXXX";
    int fd = mkstemp(path);
    assert_true(fd >= 0);
    static const char bytes[] = "[ensemble]\nT_max = 1\0" "00\n";
    assert_int_equal(write(fd, bytes, sizeof bytes - 1), (ssize_t)(sizeof bytes - 1));
    close(fd);
    dl_scene sc;
    dl_err err;
    memset(&err, 0, sizeof err);
    dl_status s = dl_scene_load(path, &sc, &err);
    unlink(path);
    assert_int_equal(s, DL_EINVAL);
    assert_contains(err.msg, ":2:");
    assert_contains(err.msg, "NUL");
}

/* The layers of dl_scene_open and dl_scene_set: each overrides the one
 * below; the checks wait for the last one (a ring that only the lab file's
 * channel makes whole), and a later solver or tolerance drops a preset. */
static char *write_tmp(const char *text)
{
    static char path[64];
    snprintf(path, sizeof path, "/tmp/dl-test-scene-XXXXXX");
    int fd = mkstemp(path);
    assert_true(fd >= 0);
    assert_int_equal(write(fd, text, strlen(text)), (ssize_t)strlen(text));
    close(fd);
    return path;
}

static void test_layers(void **state)
{
    (void)state;
    dl_scene sc;
    dl_err err;
    /* a ring scene whose channel is the lab file's */
    char scene[64], lab[64];
    snprintf(scene, sizeof scene, "%s",
             write_tmp("[physics]\ngeometry = ring\n[numerics]\npreset = exact\n"
                       "[bath]\ngamma_ratio = 1.04\n"));
    snprintf(lab, sizeof lab, "%s",
             write_tmp("[channel]\nchannel_radius_mm = 66.52676621\n[bath]\ngamma_ratio = 1.03\n"));
    assert_int_equal(dl_scene_load(scene, &sc, &err), DL_EINVAL); /* alone: not a whole ring */
    assert_contains(err.msg, "not a whole number");
    assert_ok(dl_scene_open(NULL, scene, lab, &sc, &err), err);
    assert_ok(dl_scene_check(&sc, &err), err);
    assert_true(sc.ring_wavelengths == 88.0);
    assert_true(sc.params.gamma_ratio == 1.03);           /* lab file over scene file */
    assert_string_equal(sc.solver, "certified");          /* the scene's preset */
    assert_true(sc.params.solver_tolerance == 1e-12);
    assert_ok(dl_scene_set(&sc, "bath", "gamma_ratio", "1.02", "--gamma: ", &err), err);
    assert_ok(dl_scene_set(&sc, "numerics", "solver", "paper", "--solver: ", &err), err);
    assert_ok(dl_scene_set(&sc, "ensemble", "starts", "7", "--starts: ", &err), err);
    assert_int_equal(dl_scene_check(&sc, &err), DL_EINVAL); /* 7 starts at one x0 */
    assert_contains(err.msg, "x0_step");
    assert_ok(dl_scene_set(&sc, "ensemble", "x0_step", "0.1", "--x0-step: ", &err), err);
    assert_ok(dl_scene_check(&sc, &err), err);
    assert_true(sc.params.gamma_ratio == 1.02);           /* command line over lab file */
    assert_string_equal(sc.solver, "paper");              /* ... and over the preset */
    assert_int_equal(sc.preset, DL_PRESET_NONE);
    assert_int_equal(sc.starts, 7);
    /* bad values name the option; unknown keys list the allowed ones */
    assert_int_equal(dl_scene_set(&sc, "bath", "gamma_ratio", "3", "--gamma: ", &err), DL_EINVAL);
    assert_contains(err.msg, "--gamma: ");
    assert_contains(err.msg, "out of range");
    assert_int_equal(dl_scene_set(&sc, "ensemble", "stars", "3", "--x: ", &err), DL_EINVAL);
    assert_contains(err.msg, "allowed: starts, T_max");
    assert_int_equal(dl_scene_set(&sc, "ensemble", "sweep", "1.04:1.0:0.01", "--gamma: ", &err),
                     DL_EINVAL);
    assert_contains(err.msg, "empty");
    assert_true(sc.params.gamma_ratio == 1.02); /* a refused value changes nothing */
    /* a contradiction made by a later layer is found by the check */
    assert_ok(dl_scene_set(&sc, "physics", "shadowing", "stick", "--shadowing: ", &err), err);
    assert_int_equal(dl_scene_check(&sc, &err), DL_EINVAL);
    /* built-in scene, then the defaults' own layer */
    assert_ok(dl_scene_open("histogram", NULL, lab, &sc, &err), err);
    assert_ok(dl_scene_check(&sc, &err), err);
    assert_int_equal(sc.starts, 299);
    assert_true(sc.params.gamma_ratio == 1.03);
    assert_string_equal(sc.source, "built-in");
    assert_int_equal(dl_scene_open("nonesuch", NULL, NULL, &sc, &err), DL_EINVAL);
    assert_null(dl_scene_pick("nonesuch"));
    assert_string_equal(dl_scene_pick("histogram"), "histogram");
    unlink(scene);
    unlink(lab);
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_builtins_parse),
        cmocka_unit_test(test_nul_refused),
        cmocka_unit_test(test_paper_scenes_match_the_spec),
        cmocka_unit_test(test_lab_sections_inside_a_scene),
        cmocka_unit_test(test_bad_scenes_name_the_line),
        cmocka_unit_test(test_certified_scene_sticks),
        cmocka_unit_test(test_ring_from_adjusted_radius),
        cmocka_unit_test(test_missing_scene_file),
        cmocka_unit_test(test_layers),
    };
    return cmocka_run_group_tests(tests, NULL, NULL);
}
