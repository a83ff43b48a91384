#!/usr/bin/env bash
# SPDX-License-Identifier: MIT
# SPDX-FileCopyrightText: 2026 droplab contributors
#
# Ensembles beyond one process (docs/cluster.md): --checkpoint resumes to the
# same bytes and refuses another run's folder naming the difference; under
# mpirun (when droplab is built with Open MPI) 1, 2 and 4 ranks give the
# serial bytes for every ensemble command; a run SIGKILLed at random moments
# 20 times (the process, or the whole MPI job) resumes to the same bytes;
# a rank that dies is reported by mpirun and its jobs are redone on resume.
source "$(dirname "$0")/cli_lib.sh"
# mpirun refuses root without these (CI runs as root); no network is used:
# every rank is on this machine (--oversubscribe: more ranks than cores).
export OMPI_ALLOW_RUN_AS_ROOT=1 OMPI_ALLOW_RUN_AS_ROOT_CONFIRM=1
export OMPI_MCA_btl=self,vader OMPI_MCA_rmaps_base_oversubscribe=1
# Open MPI keeps some allocations until exit: not droplab's leaks.
export ASAN_OPTIONS=${ASAN_OPTIONS:+$ASAN_OPTIONS:}detect_leaks=0
MPIRUN=(mpirun --oversubscribe --bind-to none)
sanitized=${DROPLAB_SANITIZED:-0}

# Every output of a run: its stdout and the files of its --out folder,
# compared byte for byte (the folder always has the same name, o).
run_in() { # DIR COMMAND... : runs in DIR with --out o, stdout into DIR/stdout
    local dir=$1; shift
    rm -rf "$dir"; mkdir -p "$dir"
    (cd "$dir" && "$@" --out o >stdout 2>stderr)
}
same() { diff -r "$1" "$2" -x stderr >/dev/null; }
D=$(realpath "$D")

small_sweep=(sweep --gamma 1.02:1.05:0.01 --starts 6 --T-max 20)

# ---- checkpoints, one process ------------------------------------------------
run_in "$tmp/ref" "$D" "${small_sweep[@]}"
check "serial --checkpoint = plain run" run_in "$tmp/c1" "$D" "${small_sweep[@]}" --checkpoint "$tmp/ck"
check "serial run wrote the same" same "$tmp/ref" "$tmp/c1"
check "manifest names the command" grep -qx 'command = sweep' "$tmp/ck/manifest"
check "resume of a finished run" run_in "$tmp/c2" "$D" "${small_sweep[@]}" --checkpoint "$tmp/ck"
check "resume of a finished run: same bytes" same "$tmp/ref" "$tmp/c2"
check "resume says what it found" grep -q 'checkpoint .*: 24 of 24 jobs were there, 0 run now' "$tmp/c2/stderr"
expect_error "another T_max refused, named" "T_max" "checkpoint 'T_max = 20', this run 'T_max = 30'" -- \
    "$D" sweep --gamma 1.02:1.05:0.01 --starts 6 --T-max 30 --checkpoint "$tmp/ck"
expect_error "another command refused, named" "command = sweep" "command = histogram" -- \
    "$D" histogram --starts 6 --T-max 20 --checkpoint "$tmp/ck"
expect_error "other gamma values refused, named" "(model 0)" "gamma/gamma_F 1.03" -- \
    "$D" sweep --gamma 1.03:1.06:0.01 --starts 6 --T-max 20 --checkpoint "$tmp/ck"
expect_error "other physics refused, named" "(shadowing)" -- \
    "$D" "${small_sweep[@]}" --shadowing moving --checkpoint "$tmp/ck"
# a torn frame (a write cut by a lost node) and a truncated log resume
cp -r "$tmp/ck" "$tmp/ck_torn"
size=$(stat -c %s "$tmp/ck_torn/jobs.log")
truncate -s $((size * 2 / 3 - 7)) "$tmp/ck_torn/jobs.log"
printf 'DLJRgarbage' >>"$tmp/ck_torn/jobs.log"
check "torn log resumes" run_in "$tmp/c3" "$D" "${small_sweep[@]}" --checkpoint "$tmp/ck_torn"
check "torn log: same bytes" same "$tmp/ref" "$tmp/c3"
check "torn log: the cut jobs are redone" grep -q 'jobs were there, [1-9][0-9]* run now' "$tmp/c3/stderr"
# a flipped byte inside a record fails its CRC: from there on jobs are redone
cp -r "$tmp/ck" "$tmp/ck_flip"
printf '\x55' | dd of="$tmp/ck_flip/jobs.log" bs=1 seek=$((size / 2)) conv=notrunc status=none
check "corrupt record resumes" run_in "$tmp/c4" "$D" "${small_sweep[@]}" --checkpoint "$tmp/ck_flip"
check "corrupt record: same bytes" same "$tmp/ref" "$tmp/c4"
check "corrupt record: redone" grep -q 'jobs were there, [1-9][0-9]* run now' "$tmp/c4/stderr"
mkdir -p "$tmp/ck_alien" && : >"$tmp/ck_alien/jobs.log"
expect_error "a log without manifest refused" "without a manifest" -- \
    "$D" "${small_sweep[@]}" --checkpoint "$tmp/ck_alien"
# run (a scene) takes --checkpoint too
check "run --checkpoint" bash -c "cd '$tmp' && '$D' run bouncing-ball --json --checkpoint ckr >r1 && '$D' run bouncing-ball --json >r0 && cmp -s r0 r1"

have_mpi=0
if ! command -v mpirun >/dev/null; then
    echo "skip: mpirun not installed (make deps installs openmpi-bin): MPI cases not run"
elif ! "$D" --version | grep -q ', MPI'; then
    echo "skip: droplab built without MPI (libopenmpi-dev missing at build time): MPI cases not run"
else
    have_mpi=1
fi

if [ $have_mpi = 1 ]; then
    # ---- mpirun -n 1, 2, 4 = serial, every ensemble command ----------------
    ranks=(1 2 4)
    [ "$sanitized" = 1 ] && ranks=(2) && echo "skip: mpirun -n 1 and 4 not run under the sanitizers (time; -n 2 is)"
    for n in "${ranks[@]}"; do
        t0=$EPOCHREALTIME
        check "sweep: mpirun -n $n = serial" run_in "$tmp/m$n" "${MPIRUN[@]}" -n $n "$D" "${small_sweep[@]}"
        [ $n = 2 ] && t_startup=$(awk -v a="$t0" -v b="$EPOCHREALTIME" 'BEGIN { printf "%d", (b - a) * 1000 }')
        check "sweep: mpirun -n $n bytes" same "$tmp/ref" "$tmp/m$n"
    done
    cmds=("histogram --starts 8 --T-max 10" "diffusion --starts 8 --T-max 10"
          "regimes --gamma 1.02:1.06:0.04 --starts 4 --T-max 10" "run confinement --threads 1")
    [ "$sanitized" = 1 ] && cmds=("histogram --starts 8 --T-max 10")
    for c in "${cmds[@]}"; do
        read -ra a <<<"$c"
        run_in "$tmp/s_${a[0]}" "$D" "${a[@]}"
        check "${a[0]}: mpirun -n 2 = serial" run_in "$tmp/p_${a[0]}" "${MPIRUN[@]}" -n 2 "$D" "${a[@]}"
        check "${a[0]}: same bytes" same "$tmp/s_${a[0]}" "$tmp/p_${a[0]}"
    done
    # a checkpoint written by one process resumes under mpirun and back
    head -c $(($(stat -c %s "$tmp/ck/jobs.log") / 2)) "$tmp/ck/jobs.log" >"$tmp/half.log"
    mkdir -p "$tmp/ck_half" && cp "$tmp/ck/manifest" "$tmp/ck_half/" && cp "$tmp/half.log" "$tmp/ck_half/jobs.log"
    check "serial checkpoint resumed by mpirun" run_in "$tmp/m_half" "${MPIRUN[@]}" -n 2 "$D" "${small_sweep[@]}" --checkpoint "$tmp/ck_half"
    check "serial checkpoint resumed by mpirun: same bytes" same "$tmp/ref" "$tmp/m_half"
fi

if [ "$sanitized" = 1 ]; then
    echo "skip: kill-and-resume loop and rank death not run under the sanitizers (time; run in the normal pass)"
    finish
fi

# ---- progress: on the launching terminal, quiet when piped --------------------
if command -v script >/dev/null; then
    prog=(histogram --starts 64 --T-max 20 --threads 1 --bootstrap 10)
    launch=("$D")
    [ $have_mpi = 1 ] && launch=("${MPIRUN[@]}" -n 2 "$D")
    env -u DROPLAB_NO_PROGRESS script -qec "${launch[*]} ${prog[*]} >/dev/null" "$tmp/typescript" >/dev/null
    check "progress on a terminal: done/total and rate" grep -aq 'histogram .*] .*% [0-9]*/64' "$tmp/typescript"
    check "progress ends at 64/64" grep -aq '100.0% 64/64' "$tmp/typescript"
    env -u DROPLAB_NO_PROGRESS "${launch[@]}" "${prog[@]}" 2>"$tmp/piped.err" >/dev/null
    check "no progress when piped" bash -c "! grep -q '%' '$tmp/piped.err'"
else
    echo "skip: script(1) missing: progress on a terminal not checked"
fi

# ---- SIGKILL at random moments, 20 times, then resume: the same bytes -------
# A longer ensemble (a few tenths of a second on two cores) so that kills land
# while jobs are being written.  Each round resumes from what the rounds
# before left and is killed at a random moment within 7/10 of a full run's time
# (every fifth round the whole MPI job: mpirun and its ranks); a round that
# ends before its kill must give the reference bytes, and the next starts
# afresh.  Rounds go on until 20 kills (at most 60 rounds).
big=(histogram --starts 80 --T-max 60)
t0=$EPOCHREALTIME
run_in "$tmp/big_ref" "$D" "${big[@]}"
t_serial=$(awk -v a="$t0" -v b="$EPOCHREALTIME" 'BEGIN { printf "%d", (b - a) * 1000 }')
# under mpirun: the plain run's time plus mpirun's start-up (measured on the
# small sweep above)
t_mpi=$((t_serial + ${t_startup:-0}))
seed=${KILL_SEED:-$RANDOM}
echo "kill moments from seed $seed (KILL_SEED=$seed repeats them); a run takes $t_serial ms, $t_mpi ms under mpirun"
RANDOM=$seed
kills=0 rounds=0 ended=0 ended_ok=0 prev=0 monotone=1
while [ $kills -lt 20 ] && [ $rounds -lt 60 ]; do
    rounds=$((rounds + 1))
    mpi_round=0
    [ $have_mpi = 1 ] && [ $((rounds % 5)) = 0 ] && mpi_round=1
    rm -rf "$tmp/big_run"; mkdir -p "$tmp/big_run"
    if [ $mpi_round = 1 ]; then
        (cd "$tmp/big_run" && exec setsid "${MPIRUN[@]}" -n 3 "$D" "${big[@]}" --threads 1 \
            --checkpoint "$tmp/big_ck" --out o >stdout 2>stderr) &
        delay=$((RANDOM % (t_mpi * 7 / 10 + 1)))
    else
        (cd "$tmp/big_run" && exec "$D" "${big[@]}" --checkpoint "$tmp/big_ck" --out o >stdout 2>stderr) &
        delay=$((RANDOM % (t_serial * 7 / 10 + 1)))
    fi
    pid=$!
    sleep "$(awk -v d=$delay 'BEGIN { printf "%.3f", d / 1000 }')"
    killed=0
    if kill -0 $pid 2>/dev/null; then
        if [ $mpi_round = 1 ]; then kill -9 -- -$pid 2>/dev/null || kill -9 $pid; else kill -9 $pid; fi
        killed=1
    fi
    if wait $pid 2>/dev/null && [ $killed = 0 ]; then
        ended=$((ended + 1))
        same "$tmp/big_ref" "$tmp/big_run" && ended_ok=$((ended_ok + 1))
        rm -rf "$tmp/big_ck"
        prev=0
        continue
    fi
    [ $killed = 1 ] && kills=$((kills + 1))
    # jobs in the log never go backwards (whole frames only, none lost)
    now=$(stat -c %s "$tmp/big_ck/jobs.log" 2>/dev/null || echo 0)
    [ "$now" -ge "$prev" ] || monotone=0
    prev=$now
done
echo "$rounds rounds: $kills killed, $ended ran to their end ($ended_ok with the reference bytes)"
check "20 kills" [ $kills = 20 ]
check "the log only grows across kills" [ $monotone = 1 ]
check "every round that ended gave the reference bytes" [ $ended = $ended_ok ]
check "resume after the last kill" run_in "$tmp/big_final" "$D" "${big[@]}" --checkpoint "$tmp/big_ck"
check "after the kills: the same bytes" same "$tmp/big_ref" "$tmp/big_final"

# ---- a rank that dies: reported, its jobs redone on resume --------------------
# (a longer ensemble, so that rank 1 surely holds jobs when it dies)
if [ $have_mpi = 1 ]; then
    long=(histogram --starts 120 --T-max 240)
    run_in "$tmp/long_ref" "$D" "${long[@]}"
    rm -rf "$tmp/rd_ck" "$tmp/rd"; mkdir -p "$tmp/rd"
    (cd "$tmp/rd" && exec "${MPIRUN[@]}" -n 3 "$D" "${long[@]}" --threads 1 \
        --checkpoint "$tmp/rd_ck" --out o >stdout 2>stderr) &
    mp=$!
    # wait for the first jobs to come back, then kill rank 1 (a child of mpirun)
    for _ in $(seq 500); do
        [ -s "$tmp/rd_ck/jobs.log" ] && break
        sleep 0.01
    done
    victim=
    for c in $(ps -o pid= --ppid $mp); do
        tr '\0' '\n' <"/proc/$c/environ" 2>/dev/null | grep -qx OMPI_COMM_WORLD_RANK=1 && victim=$c
    done
    check "rank 1 found" [ -n "$victim" ]
    [ -n "$victim" ] && kill -9 "$victim"
    wait $mp
    rc=$?
    check "the run fails when a rank dies" [ $rc -ne 0 ]
    check "mpirun reports the dead rank" grep -q 'rank 1 .*signal 9' "$tmp/rd/stderr"
    check "no half-written output" [ ! -e "$tmp/rd/o/histogram.csv" ]
    check "resume (one process)" run_in "$tmp/rd2" "$D" "${long[@]}" --checkpoint "$tmp/rd_ck"
    check "resume redid the lost jobs" grep -q 'jobs were there, [1-9][0-9]* run now' "$tmp/rd2/stderr"
    check "rank death + resume: the same bytes" same "$tmp/long_ref" "$tmp/rd2"
fi
finish
