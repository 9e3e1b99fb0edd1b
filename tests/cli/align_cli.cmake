# `mamm align` through CTest: exact error texts of bad usage (exit 2, the message then the usage
# lines) and of bad input (exit 1, "FILE:LINE: message", no output file left), and one tiny run.
# Included by tests/cli/CMakeLists.txt, which defines FIX, OUT and mamm_cli_test().
set(MOTION data/cmu_01_01_30fps.bvh)
set(ALIGN_USAGE "usage: mamm align --motion M.bvh --control FILE --out OUT.bvh [options]\n(mamm align --help lists the options)")

# A 40-frame waveform (a triangle wave with a header and a comment), and malformed controls.
set(wave "# triangle wave, one value per frame\nvalue\n")
foreach(i RANGE 39)
  math(EXPR phase "${i} % 10")
  math(EXPR v "${phase} - 5")
  if(phase GREATER 4)
    math(EXPR v "5 - ${phase}")
  endif()
  string(APPEND wave "${v}\n")
endforeach()
file(WRITE ${FIX}/align_wave.csv "${wave}")
file(WRITE ${FIX}/align_bad_value.csv "value\n0.1\n# comment\n0.2\n0.x3\n0.4\n")
file(WRITE ${FIX}/align_not_finite.csv "0.1\n0.2\ninf\n")
file(WRITE ${FIX}/align_ragged.csv "1,2\n3,4\n5\n")
file(WRITE ${FIX}/align_two_columns.csv "1,2\n3,4\n")
file(WRITE ${FIX}/align_empty.csv "# nothing\n")
file(WRITE ${FIX}/align_short.csv "1\n2\n3\n4\n5\n")
file(WRITE ${FIX}/align_bad_labels.txt "walk:20\njump walk:20\n")
file(WRITE ${FIX}/align_zero_labels.txt "walk:20 jump:0 walk:20\n")
file(WRITE ${FIX}/align_bad_wave.json "{\n  \"fps\": 30,\n  \"values\": [1, 2,, 3]\n}\n")
file(WRITE ${FIX}/align_no_values.json "{\"fps\": 30}\n")
file(WRITE ${FIX}/align_control.dat "1\n2\n")
file(WRITE ${FIX}/align_kf_frame.json "{\"hard\": [{\"control_frame\": 5, \"frame\": 5000}]}\n")
file(WRITE ${FIX}/align_kf_control.json "{\"soft\": [{\"control_frame\": 40, \"frame\": 10}]}\n")
file(WRITE ${FIX}/align_kf_field.json "{\"hard\": [{\"control_frame\": 5, \"frame\": 10.5}]}\n")
file(WRITE ${FIX}/align_kf_unknown.json "{\"hard\": [], \"sotf\": []}\n")

# Bad input: exit 1, the file, the line and what was wrong; no output left behind.
function(mamm_align_bad name message)
  mamm_cli_test(align_${name} RC 1 ARGS align ${ARGN} --out ${OUT}/align_${name}.bvh
                STDERR "mamm align: ${message}" NO_FILE ${OUT}/align_${name}.bvh)
endfunction()
# mamm_align_usage(<name> <message> <args...>): exit 2, "mamm align: <message>" and the usage.
function(mamm_align_usage name message)
  mamm_cli_test(align_${name} RC 2 ARGS align ${ARGN}
                STDERR "mamm align: ${message}\n${ALIGN_USAGE}" NO_FILE ${OUT}/align_${name}.bvh)
endfunction()
set(OK_IN --motion ${MOTION} --control ${FIX}/align_wave.csv)

mamm_align_usage(no_args "missing --motion")
mamm_align_usage(no_motion "missing --motion" --control ${FIX}/align_wave.csv --out ${OUT}/align_no_motion.bvh)
mamm_align_usage(no_control "missing --control" --motion ${MOTION} --out ${OUT}/align_no_control.bvh)
mamm_align_usage(no_out "missing --out" ${OK_IN})
mamm_align_usage(unknown_option "unknown option '--speed'" ${OK_IN} --out ${OUT}/align_unknown_option.bvh --speed 2)
mamm_align_usage(positional "unexpected argument 'extra.bvh'" ${OK_IN} --out ${OUT}/align_positional.bvh extra.bvh)
mamm_align_usage(twice "option '--alpha' given twice" ${OK_IN} --out ${OUT}/align_twice.bvh --alpha 0.5 --alpha 0.6)
mamm_align_usage(no_value "option '--alpha' needs a value (A)" ${OK_IN} --out ${OUT}/align_no_value.bvh --alpha)
mamm_align_usage(switch_value "option '--loop' takes no value" ${OK_IN} --out ${OUT}/align_switch_value.bvh --loop=yes)
mamm_align_usage(alpha_range "option '--alpha': expected a number from 0 to 1, got '1.5'"
                 ${OK_IN} --out ${OUT}/align_alpha_range.bvh --alpha 1.5)
mamm_align_usage(alpha_negative "option '--alpha': expected a number from 0 to 1, got '-0.1'"
                 ${OK_IN} --out ${OUT}/align_alpha_negative.bvh --alpha=-0.1)
mamm_align_usage(epsilon_nan "option '--epsilon': expected a number above 0 and up to 1e+06, got 'abc'"
                 ${OK_IN} --out ${OUT}/align_epsilon_nan.bvh --epsilon abc)
mamm_align_usage(epsilon_zero "option '--epsilon': expected a number above 0 and up to 1e+06, got '0'"
                 ${OK_IN} --out ${OUT}/align_epsilon_zero.bvh --epsilon 0)
mamm_align_usage(lambda_word "option '--lambda': expected a number from 0 to 1e+06, got 'big'"
                 ${OK_IN} --out ${OUT}/align_lambda_word.bvh --lambda big)
mamm_align_usage(stages_range "option '--stages': expected a whole number from 1 to 12, got '13'"
                 ${OK_IN} --out ${OUT}/align_stages_range.bvh --stages 13)
mamm_align_usage(stages_fraction "option '--stages': expected a whole number from 1 to 12, got '2.5'"
                 ${OK_IN} --out ${OUT}/align_stages_fraction.bvh --stages 2.5)
mamm_align_usage(precision "option '--precision': expected auto, single or double, got 'half'"
                 ${OK_IN} --out ${OUT}/align_precision.bvh --precision half)
mamm_align_usage(threads_range "option '--threads': expected a whole number from 0 to 64, got '65'"
                 ${OK_IN} --out ${OUT}/align_threads_range.bvh --threads 65)
mamm_align_usage(threads_fraction "option '--threads': expected a whole number from 0 to 64, got '1.5'"
                 ${OK_IN} --out ${OUT}/align_threads_fraction.bvh --threads 1.5)
mamm_align_usage(control_range "option '--control-range': expected S0:S1 in seconds with 0 <= S0 < S1, got '5'"
                 ${OK_IN} --out ${OUT}/align_control_range.bvh --control-range 5)
mamm_align_usage(control_range_order "option '--control-range': expected S0:S1 in seconds with 0 <= S0 < S1, got '1:0.5'"
                 ${OK_IN} --out ${OUT}/align_control_range_order.bvh --control-range 1:0.5)
mamm_align_usage(normalize "option '--normalize': expected max or mean, got 'foo'"
                 ${OK_IN} --out ${OUT}/align_normalize.bvh --normalize foo)
mamm_align_usage(control_type "option '--control-type': expected wave, labels, matrix, motion, sketch or audio, got 'foo'"
                 ${OK_IN} --out ${OUT}/align_control_type.bvh --control-type foo)
mamm_align_usage(trim "option '--trim': expected auto, none or a frame count from 0 to 1000000, got 'bad'"
                 ${OK_IN} --out ${OUT}/align_trim.bvh --trim bad)
mamm_align_usage(trim_negative "option '--trim': expected auto, none or a frame count from 0 to 1000000, got '-3'"
                 ${OK_IN} --out ${OUT}/align_trim_negative.bvh --trim=-3)
# Conflicting flags.
mamm_align_bad(control_fps_bvh "${MOTION}: control_fps does not apply to a motion control (a BVH states its own rate)"
               --motion ${MOTION} --control ${MOTION} --control-fps 60)
mamm_align_bad(control_fps_motion_type
               "${FIX}/align_wave.csv: control_fps does not apply to a motion control (a BVH states its own rate)"
               ${OK_IN} --control-type motion --control-fps 60)
mamm_align_usage(report_is_out "--report and --out name the same file"
                 ${OK_IN} --out ${OUT}/align_report_is_out.bvh --report ${OUT}/align_report_is_out.bvh)
# --out naming an input: no NO_FILE here, the inputs must stay where they are.
mamm_cli_test(align_out_is_motion RC 2 ARGS align ${OK_IN} --out ${MOTION}
              STDERR "mamm align: --out ${MOTION} would overwrite an input\n${ALIGN_USAGE}")
mamm_cli_test(align_out_is_motion_other_spelling RC 2 ARGS align ${OK_IN} --out ./data/../${MOTION}
              STDERR "mamm align: --out ./data/../${MOTION} would overwrite an input\n${ALIGN_USAGE}")
mamm_cli_test(align_out_is_control RC 2 ARGS align ${OK_IN} --out ${FIX}/align_wave.csv
              STDERR "mamm align: --out ${FIX}/align_wave.csv would overwrite an input\n${ALIGN_USAGE}")

mamm_align_bad(bad_value "${FIX}/align_bad_value.csv:5: value 1 ('0.x3') is not a number"
               --motion ${MOTION} --control ${FIX}/align_bad_value.csv)
mamm_align_bad(not_finite "${FIX}/align_not_finite.csv:3: value 1 is not finite ('inf')"
               --motion ${MOTION} --control ${FIX}/align_not_finite.csv)
mamm_align_bad(ragged "${FIX}/align_ragged.csv:3: expected 2 values (as on the first row), found 1"
               --motion ${MOTION} --control ${FIX}/align_ragged.csv)
mamm_align_bad(empty_control "${FIX}/align_empty.csv: no values (expected one row of numbers per frame)"
               --motion ${MOTION} --control ${FIX}/align_empty.csv)
mamm_align_bad(wave_two_columns
               "${FIX}/align_two_columns.csv: a waveform has one value per line, this file has 2 (read it as the control type matrix)"
               --motion ${MOTION} --control ${FIX}/align_two_columns.csv --control-type wave)
mamm_align_bad(control_range_past_end "${FIX}/align_wave.csv: the range from 2 s starts at or after the end of the control (1.33333 s)"
               ${OK_IN} --control-range 2:3)
mamm_align_bad(short_control "${FIX}/align_short.csv: too short: 5 frames at 30 fps (0.133333 s), need at least 12 (two patches of 11)"
               --motion ${MOTION} --control ${FIX}/align_short.csv)
mamm_align_bad(short_after_resample
               "${FIX}/align_wave.csv: too short: 6 frames at 30 fps (0.166667 s), need at least 12 (two patches of 11)"
               --motion ${MOTION} --control ${FIX}/align_wave.csv --control-fps 200)
mamm_align_bad(bad_labels
               "${FIX}/align_bad_labels.txt:2: segment 'jump' is not LABEL:COUNT (e.g. walk:60 or jump:1.5s)"
               --motion ${MOTION} --control ${FIX}/align_bad_labels.txt)
mamm_align_bad(zero_labels
               "${FIX}/align_zero_labels.txt:1: segment 'jump:0': the count must be a positive number of frames, or seconds with an 's' suffix"
               --motion ${MOTION} --control ${FIX}/align_zero_labels.txt)
mamm_align_bad(bad_json "${FIX}/align_bad_wave.json:3: invalid JSON (expected {\"fps\": F, \"values\": [...]})"
               --motion ${MOTION} --control ${FIX}/align_bad_wave.json)
mamm_align_bad(json_no_values "${FIX}/align_no_values.json: field 'values' must be an array of numbers"
               --motion ${MOTION} --control ${FIX}/align_no_values.json)
mamm_align_bad(unknown_extension
               "${FIX}/align_control.dat: cannot tell the control type from the extension '.dat' (give the control type: wave, labels, matrix, motion, sketch or audio)"
               --motion ${MOTION} --control ${FIX}/align_control.dat)
mamm_align_bad(missing_control "${FIX}/align_missing.csv: cannot open: No such file or directory"
               --motion ${MOTION} --control ${FIX}/align_missing.csv)
mamm_align_bad(missing_motion "${FIX}/align_missing.bvh: cannot open: No such file or directory"
               --motion ${FIX}/align_missing.bvh --control ${FIX}/align_wave.csv)
mamm_align_bad(bad_motion "${FIX}/not_a_number.bvh:20: value 3 of frame 2 ('abc') is not a number"
               --motion ${FIX}/not_a_number.bvh --control ${FIX}/align_wave.csv)
mamm_align_bad(short_motion "${FIX}/good.bvh: too short: 2 frames at 30 fps after trimming 0, need at least 12 (two patches of 11)"
               --motion ${FIX}/good.bvh --control ${FIX}/align_wave.csv)
mamm_align_bad(keyframe_frame
               "${FIX}/align_kf_frame.json: hard keyframe 1: frame 5000 is outside the original's frames 0..687"
               ${OK_IN} --trim none --keyframes ${FIX}/align_kf_frame.json)
mamm_align_bad(keyframe_control
               "${FIX}/align_kf_control.json: soft keyframe 1: control frame 40 is outside the control's frames 0..39"
               ${OK_IN} --trim none --keyframes ${FIX}/align_kf_control.json)
mamm_align_bad(keyframe_field "${FIX}/align_kf_field.json: hard[0].frame: expected a whole number"
               ${OK_IN} --keyframes ${FIX}/align_kf_field.json)
mamm_align_bad(keyframe_unknown
               "${FIX}/align_kf_unknown.json: sotf: unknown field (expected \"soft\", \"hard\" or \"negative\")"
               ${OK_IN} --keyframes ${FIX}/align_kf_unknown.json)
mamm_align_bad(keyframe_missing "${FIX}/align_kf_missing.json: cannot open: No such file or directory"
               ${OK_IN} --keyframes ${FIX}/align_kf_missing.json)

# One tiny successful run (2 stages of 2 rounds on a 40-frame control): a BVH and a report.
mamm_cli_test(align_ok RC 0 ARGS align ${OK_IN} --out ${OUT}/align_ok.bvh --report ${OUT}/align_ok.json
              --stages 2 --rounds 2 --threads 1 STDOUT_HAS "wrote ${OUT}/align_ok.bvh: 40 frames at 30 fps")
set_tests_properties(cli.align_ok PROPERTIES FIXTURES_SETUP align_ok)
add_test(NAME cli.align_ok_report COMMAND ${CMAKE_COMMAND} -E cat ${OUT}/align_ok.json)
set_tests_properties(cli.align_ok_report PROPERTIES FIXTURES_REQUIRED align_ok
                     PASS_REGULAR_EXPRESSION "\"control_frames\": 40,.*\"stages\": 2,")
add_test(NAME cli.align_ok_report_precision COMMAND ${CMAKE_COMMAND} -E cat ${OUT}/align_ok.json)
set_tests_properties(cli.align_ok_report_precision PROPERTIES FIXTURES_REQUIRED align_ok
                     PASS_REGULAR_EXPRESSION "\"precision\": \"single\",.*\"threads\": 1,.*\"gw_evaluations\": ")
# --control-range: only the frames of those seconds (0.5 s to 1.2 s of the 40-frame wave: 21 frames).
mamm_cli_test(align_control_range_ok RC 0 ARGS align ${OK_IN} --out ${OUT}/align_control_range_ok.bvh --control-range 0.5:1.2
              --stages 2 --rounds 2 --threads 1 STDOUT_HAS "wrote ${OUT}/align_control_range_ok.bvh: 21 frames at 30 fps")
add_test(NAME cli.align_ok_bvh COMMAND ${CMAKE_COMMAND} -E cat ${OUT}/align_ok.bvh)
set_tests_properties(cli.align_ok_bvh PROPERTIES FIXTURES_REQUIRED align_ok
                     PASS_REGULAR_EXPRESSION "^HIERARCHY.*MOTION\nFrames: 40\n")
mamm_cli_test(align_help RC 0 ARGS align --help STDOUT_HAS "  --control-fps F       rate of a control stored as plain CSV")

# Regressions: each of these once crashed, was silently misread, or overwrote an input.
file(WRITE ${FIX}/align_huge_number.json "{\"values\": [1, 1e400]}\n")
file(WRITE ${FIX}/align_kf_huge_time.json "{\"hard\": [{\"control_frame\": 1, \"time\": 1e300}]}\n")
file(WRITE ${FIX}/align_kf_typo.json "{\"soft\": [{\"control_frame\": 3, \"frame\": 10, \"wieght\": 5}]}\n")
file(WRITE ${FIX}/align_wave60.json "{\"fps\": 60, \"values\": [0, 1, 0, -1, 0, 1, 0, -1, 0, 1, 0, -1, 0, 1, 0, -1, 0, 1, 0, -1, 0, 1, 0, -1, 0, 1, 0, -1]}\n")
mamm_align_bad(huge_number "${FIX}/align_huge_number.json: invalid JSON: [json.exception.out_of_range.406] number overflow parsing '1e400'"
               --motion ${MOTION} --control ${FIX}/align_huge_number.json)
mamm_align_bad(kf_huge_time "${FIX}/align_kf_huge_time.json: hard[0].time: out of range (more than 10^8 frames)"
               ${OK_IN} --keyframes ${FIX}/align_kf_huge_time.json)
mamm_align_bad(kf_typo "${FIX}/align_kf_typo.json: soft[0].wieght: unknown field (expected \"output_frame\", \"output_time\", \"control_frame\", \"control_time\", \"control\", \"original_frame\", \"original_time\", \"frame\", \"time\", \"weight\", \"clip\")"
               ${OK_IN} --keyframes ${FIX}/align_kf_typo.json)
mamm_align_usage(trim_huge "option '--trim': expected auto, none or a frame count from 0 to 1000000, got '4294967296'"
                 ${OK_IN} --out ${OUT}/align_trim_huge.bvh --trim 4294967296)
mamm_align_usage(report_is_motion "--report ${MOTION} would overwrite an input"
                 ${OK_IN} --out ${OUT}/align_report_is_motion.bvh --report ${MOTION})
mamm_align_bad(control_fps_json "${FIX}/align_wave60.json: control_fps 10 conflicts with the rate 60 that the file states"
               --motion ${MOTION} --control ${FIX}/align_wave60.json --control-fps 10)

# --max-memory (issue 8): the estimate printed before a run, the refusal of a run over the bound
# (exit 1, nothing written), and bad values (usage, exit 2). 687 x 40 frames: the estimate is 34 MB.
mamm_cli_test(align_memory_estimate RC 0 ARGS align ${OK_IN} --out ${OUT}/align_memory_estimate.bvh --stages 1 --rounds 1
              --max-memory 2G STDERR_HAS "\nmamm align: estimated peak memory 34 MB (--max-memory 2048 MB)\n")
mamm_cli_test(align_memory_estimate_default RC 0 ARGS align ${OK_IN} --out ${OUT}/align_memory_estimate_default.bvh
              --stages 1 --rounds 1 STDERR_HAS "\nmamm align: estimated peak memory 34 MB (--max-memory ")
mamm_cli_test(align_memory_refused RC 1 ARGS align ${OK_IN} --out ${OUT}/align_memory_refused.bvh --max-memory 33
              STDERR "mamm align: 687 original frames x 40 control frames (1 dims) at 30 fps\nmamm align: the alignment needs about 34 MB, more than --max-memory 33 MB<semicolon> use fewer frames (--range, --fps) or raise --max-memory"
              NO_FILE ${OUT}/align_memory_refused.bvh)
mamm_cli_test(align_memory_refused_fraction RC 1 ARGS align ${OK_IN} --out ${OUT}/align_memory_refused_fraction.bvh
              --max-memory 0.02g
              STDERR "mamm align: 687 original frames x 40 control frames (1 dims) at 30 fps\nmamm align: the alignment needs about 34 MB, more than --max-memory 20.5 MB<semicolon> use fewer frames (--range, --fps) or raise --max-memory"
              NO_FILE ${OUT}/align_memory_refused_fraction.bvh)
mamm_align_usage(max_memory_word "option '--max-memory' expects a size in MB (512) or with a unit (512M, 2G), got 'lots'"
                 ${OK_IN} --out ${OUT}/align_max_memory_word.bvh --max-memory lots)
mamm_align_usage(max_memory_unit "option '--max-memory' expects a size in MB (512) or with a unit (512M, 2G), got '2KB'"
                 ${OK_IN} --out ${OUT}/align_max_memory_unit.bvh --max-memory 2KB)
mamm_align_usage(max_memory_zero "option '--max-memory' must be more than 0 MB, got '0'"
                 ${OK_IN} --out ${OUT}/align_max_memory_zero.bvh --max-memory 0)
mamm_align_usage(max_memory_negative "option '--max-memory' must be more than 0 MB, got '-1G'"
                 ${OK_IN} --out ${OUT}/align_max_memory_negative.bvh --max-memory=-1G)
mamm_cli_test(align_help_max_memory RC 0 ARGS align --help
              STDOUT_HAS "  --max-memory SIZE     refuse a run whose estimated peak memory is larger")
