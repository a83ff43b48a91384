#!/usr/bin/env bash
# SPDX-License-Identifier: MIT
# SPDX-FileCopyrightText: 2026 droplab contributors
#
# The real classroom files (../shared/real-data, read in place) through the
# commands, as a new user runs them (README, --help): what each prints or
# refuses.  The numbers are in test_realdata.c; here the wording a user
# sees: the cautions compare now shows (D6), the threshold that cannot be
# reached (D8), the refusals that say what a file is (D3, D5, D7).
source "$(dirname "$0")/cli_lib.sh"
source "$(dirname "$0")/real_data.sh"
R=$BUILD/real-data
if [ ! -r "$R/README.md" ]; then
    echo "skip: test_realdata.sh: $REAL_DATA_HOWTO"
    exit 77
fi

# calibrate: a phone flat on a table (no shake), from the zip
check "calibrate zip" bash -c "$D calibrate --accel '$R/phyphox/ckenz0_acel_com_g.zip' --level 0.5 >'$tmp/cal.out' 2>&1"
check "calibrate: the entry read" grep -qF "(phyphox zip, entry 'Raw Data.csv')" "$tmp/cal.out"
check "calibrate: no shake is weak" grep -qF "the drive is barely above the noise" "$tmp/cal.out"
# D8: at this gain 4.29 g needs a level far above the maximum
check "calibrate: threshold out of reach" grep -qF "the Faraday threshold (4.29 g) cannot be reached at this gain" "$tmp/cal.out"
check "calibrate: no 'at level 4.7e+04'" bash -c "! grep -q 'threshold 4.29 g at level' '$tmp/cal.out'"
# D3: a GPS export is named, with what to record, and nothing is stored
cp /dev/null "$tmp/lab.ini"
expect_error "calibrate GPS" "a GPS (location) export: no acceleration columns" "record 'Acceleration (without g)'" -- \
    $D calibrate --accel "$R/phyphox/chrishatten_gps_RawData.csv" --level 0.5
# D4: Sensor Logger
check "calibrate sensor logger" bash -c "$D calibrate --accel '$R/sensorlogger/sewonm_sensorlogger_Accelerometer.csv' --json >'$tmp/sl.json' 2>'$tmp/sl.err'"
check "sensor logger: its clock" grep -qF "time from column 'seconds_elapsed'" "$tmp/sl.err"
check "sensor logger: 6560 samples" grep -qF '"samples": 6560' "$tmp/sl.json"
# phyphox's own Excel export (FreeXL 1.0.6 would not open it): its sheet
# 'Accelerometer' read, at the CSV export's rate (another recording by the
# same phone: the rates agree to 0.01 %; the numbers are in test_realdata.c)
check "calibrate xls" bash -c "$D calibrate --accel '$R/phyphox/adtngrha_experiment.xls' --json >'$tmp/xls.json' 2>'$tmp/xls.err'"
check "xls: the sheet taken" grep -qF "\"source\": \"Excel workbook (.xls), sheet 'Accelerometer'\"" "$tmp/xls.json"
check "xls: 7375 samples" grep -qF '"samples": 7375,' "$tmp/xls.json"
check "xls: the others named" grep -qF "others: 'Gyroscope'" "$tmp/xls.err"
check "xls: no shake, as the CSV" grep -qF "the drive is barely above the noise" "$tmp/xls.err"
check "csv of the same phone" bash -c "$D calibrate --accel '$R/phyphox/adtngrha_Accelerometer.csv' --json >'$tmp/csv.json' 2>/dev/null"
check "xls and csv: the same rate within 0.1 %" bash -c "awk -F'\"rate_hz\": ' 'FNR==1 { split(\$2, v, \",\"); r[NR] = v[1] } END { d = r[1] - r[2]; if (d < 0) d = -d; exit !(r[2] > 0 && d < 1e-3 * r[2]) }' '$tmp/xls.json' '$tmp/csv.json'"
# a Tracker project given to calibrate
expect_error "calibrate trk" "an XML file (a Tracker project?), not an acceleration recording" -- \
    $D calibrate --accel "$R/tracker/tracker_car.trk"
check "calibrate help: cm/s^2" bash -c "$D calibrate --help | grep -qF 'm/s^2, cm/s^2, mm/s^2 or g'"

# observe: a Tracker project, a trackpy file with 412 particles
check "observe trk" bash -c "$D observe '$R/tracker/tracker_car.trk' --out '$tmp/car.csv' >'$tmp/car.out'"
check "observe trk: 53 frames at 240 Hz" grep -qF "53 frames over 0.2167 s (240 Hz)" "$tmp/car.out"
check "observe trk: 53 rows" bash -c "test \$(grep -c '^[0-9.-]' '$tmp/car.csv') -eq 53"
expect_error "observe trk without marks" "no point-mass track" "'model A'" -- \
    $D observe "$R/tracker/tracker_asinewave.trk"
expect_error "observe trackpy: every option missing in one message" "4 options are needed" "--fps F (column 10 ('frame') counts frames" "--particle N (column 11 ('particle') holds several tracks: 412 particles, longest first" "--centre X,Y" "--px-per-mm S" -- \
    $D observe "$R/trackpy/trackpy_reproduce_v0.3.1.csv"
expect_error "observe trackpy: the particles listed" "412 particles, longest first" "--particle N" -- \
    $D observe "$R/trackpy/trackpy_reproduce_v0.3.1.csv" --fps 10 --px-per-mm 1 --centre 512,60
expect_error "observe Tracker export without units: where they are" "names no length unit" "Tracker's text export writes no units" "project file (.trk)" -- \
    $D observe "$R/tracker/strandlie_bane.txt"
check "observe trackpy --particle" bash -c "$D observe '$R/trackpy/trackpy_reproduce_v0.3.1.csv' --fps 10 --particle 0 --px-per-mm 1 --centre 512,60 --out '$tmp/p0.csv' >'$tmp/p0.out'"
check "observe trackpy: 3 frames" grep -qF "3 frames over 0.2 s (10 Hz)" "$tmp/p0.out"
expect_error "observe velocities only" "velocities only" -- \
    $D observe "$R/tracker/qiudylan_final_data_velocity.txt"
# D2: '--delimiter tab' on a Tracker 6 export whose first rows are short
check "observe tracker 6 --delimiter tab" bash -c "$D observe '$R/tracker/qiudylan_finaldata1.txt' --delimiter tab --length-unit m --out '$tmp/f1.csv' >/dev/null"

# compare: D1 (a 30 fps track of 3 s), D6 (the cautions shown)
check "compare 30 fps" bash -c "$D compare --observed '$R/tracker/qiudylan_fast_data_final.txt' --gamma 1.04 --sims 20 >'$tmp/cmp.out' 2>&1"
check "compare: 91 frames at 30 Hz" grep -qF "recording: 91 frames at 30 Hz" "$tmp/cmp.out"
check "compare: --fps 30" bash -c "$D compare --observed '$R/tracker/qiudylan_fast_data_final_angular.txt' --angle-unit rad --fps 30 --gamma 1.04 --sims 20 --json >'$tmp/fps.json' 2>/dev/null && grep -qF '\"frame_rate_hz\": 30,' '$tmp/fps.json'"
check "compare raw track" bash -c "$D compare --observed '$R/tracker/strandlie_bane.txt' --length-unit m --gamma 1.04 --sims 20 >'$tmp/raw.out' 2>&1"
check "compare: the caution shown" grep -qF "CAUTION: the track's median radius is 604.3 mm" "$tmp/raw.out"
check "compare --json: the caution on stderr" bash -c "$D compare --observed '$R/tracker/strandlie_bane.txt' --length-unit m --gamma 1.04 --sims 20 --json 2>'$tmp/raw.err' >'$tmp/raw.json' && grep -qF 'CAUTION' '$tmp/raw.err' && grep -qF '\"cautions\": true' '$tmp/raw.json'"
finish
