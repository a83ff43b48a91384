/* SPDX-License-Identifier: MIT */
/* SPDX-FileCopyrightText: 2026 droplab contributors */
/* The one atomic-output mechanism (common/base/dl_out.h): files written to
 * a temporary beside the target and renamed, staging folders, special files
 * and symlinks, every catchable terminating signal, stale temporaries of
 * dead processes, long names. */
#include <setjmp.h>
#include <stdarg.h>
#include <stddef.h>
#include <stdint.h>
#include <dirent.h>
#include <errno.h>
#include <fcntl.h>
#include <limits.h>
#include <signal.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/stat.h>
#include <sys/sysmacros.h>
#include <sys/types.h>
#include <sys/wait.h>
#include <unistd.h>

#include <cmocka.h>

#include "dl_out.h"

static char dir[32];

static int setup(void **state)
{
    (void)state;
    snprintf(dir, sizeof dir, "/tmp/droplab-out-XXXXXX");
    return mkdtemp(dir) ? 0 : -1;
}

static int teardown(void **state)
{
    (void)state;
    char cmd[128];
    snprintf(cmd, sizeof cmd, "rm -rf '%s'", dir);
    return system(cmd) == 0 ? 0 : -1;
}

static const char *at(const char *name)
{
    static char buf[4][PATH_MAX];
    static int k;
    k = (k + 1) % 4;
    snprintf(buf[k], sizeof buf[k], "%s/%s", dir, name);
    return buf[k];
}

/* Empties the test folder (each test starts and ends with it empty). */
static void rm_all(void)
{
    char cmd[256];
    snprintf(cmd, sizeof cmd, "rm -rf '%s'/* '%s'/.[!.]*", dir, dir);
    assert_int_equal(system(cmd), 0);
}

/* Entries whose name starts with prefix, the prefix itself excepted. */
static int count_prefix(const char *folder, const char *prefix)
{
    DIR *d = opendir(folder);
    assert_non_null(d);
    int n = 0;
    struct dirent *e;
    while ((e = readdir(d)))
        n += strncmp(e->d_name, prefix, strlen(prefix)) == 0 && strcmp(e->d_name, prefix) != 0;
    closedir(d);
    return n;
}

static void put(const char *path, const char *text)
{
    FILE *fp = fopen(path, "w");
    assert_non_null(fp);
    fputs(text, fp);
    fclose(fp);
}

static const char *get(const char *path)
{
    static char buf[4096];
    FILE *fp = fopen(path, "r");
    assert_non_null(fp);
    size_t n = fread(buf, 1, sizeof buf - 1, fp);
    fclose(fp);
    buf[n] = '\0';
    return buf;
}

/* Entries of a folder other than those named, "." and "..". */
static int others(const char *folder, const char *a, const char *b)
{
    DIR *d = opendir(folder);
    assert_non_null(d);
    int n = 0;
    struct dirent *e;
    while ((e = readdir(d)))
        if (strcmp(e->d_name, ".") && strcmp(e->d_name, "..") && (!a || strcmp(e->d_name, a)) &&
            (!b || strcmp(e->d_name, b))) {
            print_message("left: %s/%s\n", folder, e->d_name);
            n++;
        }
    closedir(d);
    return n;
}

static void write_file(const char *path, const char *text)
{
    dl_out o;
    dl_err err;
    if (dl_out_open(&o, path, &err) != DL_OK) {
        print_error("%s\n", err.msg);
        fail();
    }
    fputs(text, o.fp);
    if (dl_out_commit(&o, &err) != DL_OK) {
        print_error("%s\n", err.msg);
        fail();
    }
}

static void test_plain(void **state)
{
    (void)state;
    put(at("a.csv"), "old\n");
    dl_out o;
    dl_err err;
    assert_int_equal(dl_out_open(&o, at("a.csv"), &err), DL_OK);
    fputs("new\n", o.fp);
    /* nothing replaced before the commit */
    assert_string_equal(get(at("a.csv")), "old\n");
    assert_int_equal(dl_out_commit(&o, &err), DL_OK);
    assert_string_equal(get(at("a.csv")), "new\n");
    assert_int_equal(others(dir, "a.csv", NULL), 0);
    /* an abort keeps the old file and leaves nothing */
    assert_int_equal(dl_out_open(&o, at("a.csv"), &err), DL_OK);
    fputs("never\n", o.fp);
    dl_out_abort(&o);
    assert_string_equal(get(at("a.csv")), "new\n");
    assert_int_equal(others(dir, "a.csv", NULL), 0);
    unlink(at("a.csv"));
}

/* Fault 1: a symlinked output is updated where it really is; the link stays. */
static void test_symlink(void **state)
{
    (void)state;
    assert_int_equal(mkdir(at("real"), 0777), 0);
    put(at("real/lab.ini"), "old\n");
    assert_int_equal(symlink("real/lab.ini", at("link.ini")), 0);
    write_file(at("link.ini"), "new\n");
    struct stat sb;
    assert_int_equal(lstat(at("link.ini"), &sb), 0);
    assert_true(S_ISLNK(sb.st_mode));
    assert_string_equal(get(at("real/lab.ini")), "new\n");
    /* a chain of links, and a dangling one (the file it names is created) */
    assert_int_equal(symlink("link.ini", at("link2.ini")), 0);
    write_file(at("link2.ini"), "newer\n");
    assert_string_equal(get(at("real/lab.ini")), "newer\n");
    assert_int_equal(symlink("real/none.csv", at("dangling.csv")), 0);
    write_file(at("dangling.csv"), "made\n");
    assert_string_equal(get(at("real/none.csv")), "made\n");
    assert_int_equal(lstat(at("dangling.csv"), &sb), 0);
    assert_true(S_ISLNK(sb.st_mode));
    /* a loop is refused with a message, nothing written */
    assert_int_equal(symlink("loop2", at("loop1")), 0);
    assert_int_equal(symlink("loop1", at("loop2")), 0);
    dl_out o;
    dl_err err;
    assert_int_not_equal(dl_out_open(&o, at("loop1"), &err), DL_OK);
    assert_non_null(strstr(err.msg, "loop1"));
    assert_int_equal(others(at("real"), "lab.ini", "none.csv"), 0);
    rm_all();
    assert_int_equal(others(dir, NULL, NULL), 0);
}

/* Fault 1: a FIFO's reader gets the data (written directly, no temporary). */
static void test_fifo(void **state)
{
    (void)state;
    assert_int_equal(mkfifo(at("pipe"), 0600), 0);
    pid_t pid = fork();
    assert_true(pid >= 0);
    if (pid == 0) {
        dl_out o;
        dl_err err;
        if (dl_out_open(&o, at("pipe"), &err) != DL_OK)
            _exit(2);
        fputs("through the pipe\n", o.fp);
        _exit(dl_out_commit(&o, &err) == DL_OK ? 0 : 3);
    }
    FILE *fp = fopen(at("pipe"), "r");
    assert_non_null(fp);
    char line[64] = "";
    assert_non_null(fgets(line, sizeof line, fp));
    fclose(fp);
    int ws;
    waitpid(pid, &ws, 0);
    assert_true(WIFEXITED(ws));
    assert_int_equal(WEXITSTATUS(ws), 0);
    assert_string_equal(line, "through the pipe\n");
    struct stat sb;
    assert_int_equal(lstat(at("pipe"), &sb), 0);
    assert_true(S_ISFIFO(sb.st_mode));
    unlink(at("pipe"));
    assert_int_equal(others(dir, NULL, NULL), 0);
}

/* Fault 1: a device node stays a device node (mknod needs root). */
static void test_device(void **state)
{
    (void)state;
    if (mknod(at("null"), S_IFCHR | 0666, makedev(1, 3)) != 0)
        skip(); /* not root: no device node to test with */
    write_file(at("null"), "gone\n");
    struct stat sb;
    assert_int_equal(lstat(at("null"), &sb), 0);
    assert_true(S_ISCHR(sb.st_mode));
    unlink(at("null"));
    assert_int_equal(others(dir, NULL, NULL), 0);
}

/* Fault 12: a legal 250-character name is written (its temporary's name
 * fits the file system's limit), and the stale cleanup knows it again. */
static void test_long_name(void **state)
{
    (void)state;
    char name[251];
    memset(name, 'n', 250);
    name[250] = '\0';
    memcpy(name + 246, ".csv", 4);
    write_file(at(name), "long\n");
    assert_string_equal(get(at(name)), "long\n");
    assert_int_equal(others(dir, name, NULL), 0);
    unlink(at(name));
    /* a name of its own that is too long is refused with the reason */
    char huge[300];
    memset(huge, 'h', 299);
    huge[299] = '\0';
    dl_out o;
    dl_err err;
    assert_int_not_equal(dl_out_open(&o, at(huge), &err), DL_OK);
    assert_non_null(strstr(err.msg, "too long"));
}

/* Fault 10: every catchable terminating signal removes the temporaries of
 * open files and staging folders, and the process still dies of it. */
static void die_by(int sig)
{
    pid_t pid = fork();
    assert_true(pid >= 0);
    if (pid == 0) {
        /* The test is of a process that starts with the default action (a
         * shell's nohup or `make test &` starts us with SIGHUP or SIGINT
         * ignored, and dl_out rightly keeps an ignored signal ignored). */
        signal(sig, SIG_DFL);
        sigset_t none;
        sigemptyset(&none);
        sigprocmask(SIG_SETMASK, &none, NULL);
        dl_out_cleanup_on_signals();
        dl_out o;
        dl_stage s;
        dl_err err;
        if (dl_out_open(&o, at("sig.csv"), &err) != DL_OK ||
            dl_stage_open(&s, at("sigdir"), &err) != DL_OK)
            _exit(2);
        fputs("partial\n", o.fp);
        FILE *fp = fopen(dl_stage_file(&s, "inside.csv"), "w");
        if (!fp)
            _exit(3);
        fputs("partial\n", fp);
        fclose(fp);
        fflush(NULL);
        raise(sig);
        _exit(4); /* not reached: the signal kills */
    }
    int ws;
    waitpid(pid, &ws, 0);
    assert_true(WIFSIGNALED(ws));
    assert_int_equal(WTERMSIG(ws), sig);
    if (others(dir, NULL, NULL) != 0) {
        print_error("signal %d (%s) left temporaries\n", sig, strsignal(sig));
        fail();
    }
}

static void test_signals(void **state)
{
    (void)state;
    const int sigs[] = {SIGINT, SIGTERM, SIGHUP, SIGPIPE, SIGQUIT, SIGUSR1, SIGUSR2, SIGALRM,
                        SIGXCPU, SIGXFSZ, SIGVTALRM, SIGPROF};
    for (size_t i = 0; i < sizeof sigs / sizeof sigs[0]; i++)
        die_by(sigs[i]);
}

/* Fault 10: after SIGKILL nothing could clean up; the next run of the same
 * output removes the dead process's temporary, never a live one's nor
 * another output's. */
static void test_stale(void **state)
{
    (void)state;
    put(at("other.csv"), "keep\n");
    assert_int_equal(mkdir(at("folder"), 0777), 0);
    pid_t pid = fork();
    assert_true(pid >= 0);
    if (pid == 0) {
        dl_out o, o2;
        dl_stage s;
        dl_err err;
        if (dl_out_open(&o, at("stale.csv"), &err) != DL_OK ||
            dl_out_open(&o2, at("other.csv"), &err) != DL_OK ||
            dl_stage_open(&s, at("folder"), &err) != DL_OK)
            _exit(2);
        fputs("dead\n", o.fp);
        fflush(o.fp);
        FILE *fp = fopen(dl_stage_file(&s, "f.csv"), "w");
        fputs("dead\n", fp);
        fclose(fp);
        raise(SIGKILL);
    }
    int ws;
    waitpid(pid, &ws, 0);
    assert_true(WIFSIGNALED(ws));
    assert_int_equal(count_prefix(dir, "stale.csv"), 1);
    assert_int_equal(count_prefix(dir, "other.csv"), 1);
    assert_int_equal(others(at("folder"), NULL, NULL), 1);

    /* a live process writing live.csv */
    int to_child[2], from_child[2];
    assert_int_equal(pipe(to_child), 0);
    assert_int_equal(pipe(from_child), 0);
    pid_t live = fork();
    assert_true(live >= 0);
    if (live == 0) {
        dl_out o;
        dl_err err;
        char c = 'x';
        if (dl_out_open(&o, at("live.csv"), &err) != DL_OK)
            _exit(2);
        if (write(from_child[1], &c, 1) != 1 || read(to_child[0], &c, 1) != 1)
            _exit(3);
        dl_out_abort(&o);
        _exit(0);
    }
    char c;
    assert_int_equal(read(from_child[0], &c, 1), 1);

    dl_out mine;
    dl_err err;
    assert_int_equal(dl_out_open(&mine, at("stale.csv"), &err), DL_OK);
    /* the dead temporary is gone, only this one's is there */
    assert_int_equal(count_prefix(dir, "stale.csv"), 1);
    fputs("fresh\n", mine.fp);
    assert_int_equal(dl_out_commit(&mine, &err), DL_OK);
    assert_int_equal(count_prefix(dir, "stale.csv"), 0);
    assert_string_equal(get(at("stale.csv")), "fresh\n");
    /* another output's dead temporary waits for that output's next run */
    assert_int_equal(count_prefix(dir, "other.csv"), 1);
    assert_int_equal(dl_out_open(&mine, at("other.csv"), &err), DL_OK);
    dl_out_abort(&mine);
    assert_int_equal(count_prefix(dir, "other.csv"), 0);
    assert_string_equal(get(at("other.csv")), "keep\n");
    /* a live process's temporary is left alone */
    assert_int_equal(count_prefix(dir, "live.csv"), 1);
    assert_int_equal(dl_out_open(&mine, at("live.csv"), &err), DL_OK);
    assert_int_equal(count_prefix(dir, "live.csv"), 2);
    dl_out_abort(&mine);
    assert_int_equal(count_prefix(dir, "live.csv"), 1);
    assert_int_equal(write(to_child[1], &c, 1), 1);
    waitpid(live, &ws, 0);
    assert_true(WIFEXITED(ws) && WEXITSTATUS(ws) == 0);
    assert_int_equal(count_prefix(dir, "live.csv"), 0);

    /* the folder: the next staging in it removes the dead one */
    dl_stage s;
    assert_int_equal(dl_stage_open(&s, at("folder"), &err), DL_OK);
    FILE *fp = fopen(dl_stage_file(&s, "g.csv"), "w");
    assert_non_null(fp);
    fputs("g\n", fp);
    fclose(fp);
    assert_int_equal(dl_stage_commit(&s, &err), DL_OK);
    assert_int_equal(others(at("folder"), "g.csv", NULL), 0);
    assert_string_equal(get(at("folder/g.csv")), "g\n");
    rm_all();
}

/* Staging folders: files appear only at the commit; an abort leaves the
 * folder as it was (and removes it if this run made it); a symlinked or
 * special file inside is written where it really is. */
static void test_stage(void **state)
{
    (void)state;
    dl_stage s;
    dl_err err;
    assert_int_equal(dl_stage_open(&s, at("new/deeper"), &err), DL_OK);
    FILE *fp = fopen(dl_stage_file(&s, "x.csv"), "w");
    fputs("x\n", fp);
    fclose(fp);
    dl_stage_abort(&s);
    assert_int_equal(access(at("new/deeper"), F_OK), -1);

    assert_int_equal(mkdir(at("st"), 0777), 0);
    put(at("st/old.txt"), "old\n");
    put(at("target.csv"), "before\n");
    assert_int_equal(symlink("../target.csv", at("st/linked.csv")), 0);
    assert_int_equal(mkfifo(at("st/fifo"), 0600), 0);
    assert_int_equal(dl_stage_open(&s, at("st"), &err), DL_OK);
    fp = fopen(dl_stage_file(&s, "x.csv"), "w");
    fputs("x\n", fp);
    fclose(fp);
    fp = fopen(dl_stage_file(&s, "linked.csv"), "w");
    fputs("after\n", fp);
    fclose(fp);
    assert_int_equal(access(at("st/x.csv"), F_OK), -1);
    assert_int_equal(dl_stage_commit(&s, &err), DL_OK);
    assert_string_equal(get(at("st/x.csv")), "x\n");
    assert_string_equal(get(at("target.csv")), "after\n");
    struct stat sb;
    assert_int_equal(lstat(at("st/linked.csv"), &sb), 0);
    assert_true(S_ISLNK(sb.st_mode));
    assert_int_equal(others(at("st"), "x.csv", "linked.csv"), 2); /* old.txt, fifo */
    rm_all();
    assert_int_equal(others(dir, NULL, NULL), 0);
}

static void test_stdout_and_folder(void **state)
{
    (void)state;
    dl_out o;
    dl_err err;
    assert_int_equal(dl_out_open(&o, "-", &err), DL_OK);
    assert_ptr_equal(o.fp, stdout);
    assert_int_equal(dl_out_commit(&o, &err), DL_OK);
    assert_int_not_equal(dl_out_open(&o, dir, &err), DL_OK);
    assert_non_null(strstr(err.msg, "folder"));
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_plain),       cmocka_unit_test(test_symlink),
        cmocka_unit_test(test_fifo),        cmocka_unit_test(test_device),
        cmocka_unit_test(test_long_name),   cmocka_unit_test(test_signals),
        cmocka_unit_test(test_stale),       cmocka_unit_test(test_stage),
        cmocka_unit_test(test_stdout_and_folder),
    };
    return cmocka_run_group_tests(tests, setup, teardown);
}
