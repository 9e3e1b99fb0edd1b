# CLI behaviour through CTest, on exact error texts (the ozz-animation way): fixture files are
# written here at configure time, each test runs the real `mamm` binary through expect_cli.cmake.
set(FIX ${CMAKE_CURRENT_BINARY_DIR}/fixtures)
set(OUT ${CMAKE_CURRENT_BINARY_DIR}/out)
file(MAKE_DIRECTORY ${FIX} ${OUT})

# mamm_cli_test(<name> RC <code> ARGS <args...> [STDERR <exact>] [STDERR_HAS <text>] [STDOUT_HAS <text>]
#               [NO_FILE <path>])   (a ';' in the texts is written <semicolon>)
function(mamm_cli_test name)
  cmake_parse_arguments(T "" "RC;STDERR;STDERR_HAS;STDOUT_HAS;NO_FILE" "ARGS" ${ARGN})
  string(REPLACE ";" "|" joined "${T_ARGS}")
  set(defs -DMAMM=$<TARGET_FILE:mamm> "-DARGS=${joined}" -DRC=${T_RC} -DWORKDIR=${PROJECT_SOURCE_DIR})
  if(DEFINED T_STDERR)
    list(APPEND defs "-DSTDERR=${T_STDERR}")
  endif()
  if(DEFINED T_STDERR_HAS)
    list(APPEND defs "-DSTDERR_HAS=${T_STDERR_HAS}")
  endif()
  if(DEFINED T_STDOUT_HAS)
    list(APPEND defs "-DSTDOUT_HAS=${T_STDOUT_HAS}")
  endif()
  if(DEFINED T_NO_FILE)
    list(APPEND defs "-DNO_FILE=${T_NO_FILE}")
  endif()
  add_test(NAME cli.${name} COMMAND ${CMAKE_COMMAND} ${defs} -P ${CMAKE_CURRENT_SOURCE_DIR}/expect_cli.cmake)
endfunction()

# A valid two-joint header; each malformed fixture below breaks one thing.
set(HEAD [=[HIERARCHY
ROOT Hips
{
  OFFSET 0 0 0
  CHANNELS 6 Xposition Yposition Zposition Zrotation Yrotation Xrotation
  JOINT Chest
  {
    OFFSET 0 5 0
    CHANNELS 3 Zrotation Xrotation Yrotation
    End Site
    {
      OFFSET 0 3 0
    }
  }
}
]=])
set(FRAME "0 10 0 0 0 0 15 0 0\n")

# name | file content | expected message after "mamm convert: <file>"
file(WRITE ${FIX}/good.bvh "${HEAD}MOTION\nFrames: 2\nFrame Time: 0.0333333\n${FRAME}${FRAME}")
file(WRITE ${FIX}/no_motion.bvh "${HEAD}")
file(WRITE ${FIX}/extra_brace.bvh "${HEAD}}\nMOTION\nFrames: 1\nFrame Time: 0.1\n${FRAME}")
string(REPLACE "    End Site\n    {\n      OFFSET 0 3 0\n    }\n  }\n" "" unclosed "${HEAD}")
file(WRITE ${FIX}/unclosed_brace.bvh "${unclosed}MOTION\nFrames: 1\nFrame Time: 0.1\n${FRAME}")
string(REPLACE "Xrotation Yrotation" "Wrotation Yrotation" badchan "${HEAD}")
file(WRITE ${FIX}/unknown_channel.bvh "${badchan}MOTION\nFrames: 1\nFrame Time: 0.1\n${FRAME}")
file(WRITE ${FIX}/not_a_number.bvh "${HEAD}MOTION\nFrames: 2\nFrame Time: 0.1\n${FRAME}0 10 abc 0 0 0 15 0 0\n")
file(WRITE ${FIX}/not_finite.bvh "${HEAD}MOTION\nFrames: 2\nFrame Time: 0.1\n${FRAME}0 10 0 0 0 0 15 nan 0\n")
file(WRITE ${FIX}/infinite.bvh "${HEAD}MOTION\nFrames: 1\nFrame Time: 0.1\ninf 10 0 0 0 0 15 0 0\n")
file(WRITE ${FIX}/wrong_count.bvh "${HEAD}MOTION\nFrames: 2\nFrame Time: 0.1\n${FRAME}0 10 0 0 0 0 15 0\n")
file(WRITE ${FIX}/too_few_frames.bvh "${HEAD}MOTION\nFrames: 3\nFrame Time: 0.1\n${FRAME}${FRAME}")
file(WRITE ${FIX}/zero_frames.bvh "${HEAD}MOTION\nFrames: 0\nFrame Time: 0.1\n")
file(WRITE ${FIX}/zero_frame_time.bvh "${HEAD}MOTION\nFrames: 1\nFrame Time: 0\n${FRAME}")
file(WRITE ${FIX}/negative_frame_time.bvh "${HEAD}MOTION\nFrames: 1\nFrame Time: -0.03\n${FRAME}")
file(WRITE ${FIX}/huge_frames.bvh "${HEAD}MOTION\nFrames: 4000000000\nFrame Time: 0.1\n${FRAME}")
file(WRITE ${FIX}/empty.bvh "")

set(bad_cases
  "no_motion|15: no MOTION section (expected 'MOTION' after the hierarchy)"
  "extra_brace|16: unbalanced braces: '}' without a matching '{'"
  "unclosed_brace|2: unbalanced braces: the block of 'Hips' opened here is not closed before MOTION"
  "unknown_channel|9: unknown channel 'Wrotation' (expected Xposition, Yposition, Zposition, Xrotation, Yrotation or Zrotation)"
  "not_a_number|20: value 3 of frame 2 ('abc') is not a number"
  "not_finite|20: value 8 of frame 2 is not finite ('nan')"
  "infinite|19: value 1 of frame 1 is not finite ('inf')"
  "wrong_count|20: expected 9 values on frame line 2, found 8"
  "too_few_frames|20: file ends after 2 frame lines, but 'Frames:' declares 3"
  "zero_frames|17: 'Frames: 0': a motion needs at least one frame"
  "zero_frame_time|18: 'Frame Time: 0' must be positive"
  "negative_frame_time|18: 'Frame Time: -0.03' must be positive"
  "huge_frames|17: 'Frames: 4000000000' is too large to be real (the rest of the file has room for at most 3 frame lines, the reader's limit is 10000000)"
)
foreach(c IN LISTS bad_cases)
  string(FIND "${c}" "|" bar)
  string(SUBSTRING "${c}" 0 ${bar} name)
  math(EXPR rest "${bar} + 1")
  string(SUBSTRING "${c}" ${rest} -1 msg)
  mamm_cli_test(convert_${name} RC 1 ARGS convert ${FIX}/${name}.bvh ${OUT}/${name}.bvh
                STDERR "mamm convert: ${FIX}/${name}.bvh:${msg}" NO_FILE ${OUT}/${name}.bvh)
  mamm_cli_test(inspect_${name} RC 1 ARGS inspect ${FIX}/${name}.bvh STDERR "mamm inspect: ${FIX}/${name}.bvh:${msg}")
endforeach()
mamm_cli_test(convert_empty RC 1 ARGS convert ${FIX}/empty.bvh ${OUT}/empty.bvh
              STDERR "mamm convert: ${FIX}/empty.bvh: empty file (expected 'HIERARCHY')" NO_FILE ${OUT}/empty.bvh)
mamm_cli_test(convert_missing RC 1 ARGS convert ${FIX}/missing.bvh ${OUT}/missing.bvh
              STDERR "mamm convert: ${FIX}/missing.bvh: cannot open: No such file or directory" NO_FILE ${OUT}/missing.bvh)

# Success paths.
mamm_cli_test(convert_good RC 0 ARGS convert ${FIX}/good.bvh ${OUT}/good.bvh STDOUT_HAS "wrote ${OUT}/good.bvh: 2 frames at 30 fps")
mamm_cli_test(convert_resample RC 0 ARGS convert data/cmu_01_01_30fps.bvh ${OUT}/sample_15.bvh --fps 15
              STDOUT_HAS ": 344 frames at 15 fps")
mamm_cli_test(inspect_sample RC 0 ARGS inspect data/cmu_01_01_30fps.bvh STDOUT_HAS "frames      688 at 30 fps (22.900 s)")
# More frame lines than 'Frames:' declares: read as three.js reads it, with a warning on stderr.
file(WRITE ${FIX}/extra_frame.bvh "${HEAD}MOTION\nFrames: 1\nFrame Time: 0.0333333\n${FRAME}${FRAME}")
mamm_cli_test(inspect_extra_frame_line RC 0 ARGS inspect ${FIX}/extra_frame.bvh
              STDERR "mamm inspect: warning: ${FIX}/extra_frame.bvh:20: 1 more frame line than 'Frames: 1' declares, from this line on<semicolon> read the first 1 frame, as three.js' BVHLoader does"
              STDOUT_HAS "frames      1 at 30 fps")
# The same for a BVH control (motion to motion): the warning names the control's file and line.
file(WRITE ${FIX}/extra_frames_control.bvh "${HEAD}MOTION\nFrames: 20\nFrame Time: 0.0333333\n")
foreach(i RANGE 20)
  file(APPEND ${FIX}/extra_frames_control.bvh "${FRAME}")
endforeach()
mamm_cli_test(align_control_extra_frame_line RC 0
              ARGS align --motion data/cmu_01_01_30fps.bvh --control ${FIX}/extra_frames_control.bvh --out ${OUT}/extra_control.bvh --stages 2 --rounds 2
              STDERR_HAS "mamm align: warning: ${FIX}/extra_frames_control.bvh:39: 1 more frame line than 'Frames: 20' declares")
set(boxing /usr/share/assimp/models/BVH/Boxing_Toes.bvh)  # Debian's assimp-testmodels
if(EXISTS ${boxing})
  mamm_cli_test(inspect_boxing_toes RC 0 ARGS inspect ${boxing}
                STDERR "mamm inspect: warning: ${boxing}:3199: 1 more frame line than 'Frames: 3069' declares, from this line on<semicolon> read the first 3069 frames, as three.js' BVHLoader does"
                STDOUT_HAS "frames      3069 at 100 fps (30.680 s)")
else()
  message(STATUS "mamm: cli.inspect_boxing_toes off (${boxing} missing: apt-get install assimp-testmodels)")
endif()
mamm_cli_test(inspect_json RC 0 ARGS inspect data/cmu_01_01_30fps.bvh --json STDOUT_HAS "\"up_axis_guess\": \"+Y\"")
mamm_cli_test(help RC 0 ARGS --help STDOUT_HAS "usage: mamm <command> [options]")
mamm_cli_test(convert_help RC 0 ARGS convert --help STDOUT_HAS "usage: mamm convert IN.bvh OUT.{bvh,glb,gltf} [--fps F] [--up AXIS] [--gltf-scale M]")

# Usage errors: exit 2, a message naming the problem.
mamm_cli_test(no_command RC 2 ARGS "")
mamm_cli_test(unknown_command RC 2 ARGS frobnicate STDERR "mamm: unknown command 'frobnicate' (try 'mamm --help')")
mamm_cli_test(convert_unknown_flag RC 2 ARGS convert a.bvh b.bvh --speed 2
              STDERR "mamm convert: unknown option '--speed'\nusage: mamm convert IN.bvh OUT.{bvh,glb,gltf} [--fps F] [--up AXIS] [--gltf-scale M]")
mamm_cli_test(convert_bad_fps RC 2 ARGS convert ${FIX}/good.bvh ${OUT}/badfps.bvh --fps fast
              STDERR "mamm convert: option '--fps' expects a number, got 'fast'\nusage: mamm convert IN.bvh OUT.{bvh,glb,gltf} [--fps F] [--up AXIS] [--gltf-scale M]"
              NO_FILE ${OUT}/badfps.bvh)
mamm_cli_test(convert_fps_range RC 2 ARGS convert ${FIX}/good.bvh ${OUT}/badfps2.bvh --fps 0
              STDERR "mamm convert: option '--fps' must be between 0.001 and 10000, got 0\nusage: mamm convert IN.bvh OUT.{bvh,glb,gltf} [--fps F] [--up AXIS] [--gltf-scale M]"
              NO_FILE ${OUT}/badfps2.bvh)
mamm_cli_test(convert_missing_value RC 2 ARGS convert a.bvh b.bvh --fps
              STDERR "mamm convert: option '--fps' needs a value (F)\nusage: mamm convert IN.bvh OUT.{bvh,glb,gltf} [--fps F] [--up AXIS] [--gltf-scale M]")
mamm_cli_test(convert_one_file RC 2 ARGS convert a.bvh
              STDERR "mamm convert: expected an input and an output file\nusage: mamm convert IN.bvh OUT.{bvh,glb,gltf} [--fps F] [--up AXIS] [--gltf-scale M]")
mamm_cli_test(inspect_two_files RC 2 ARGS inspect a.bvh b.bvh
              STDERR "mamm inspect: expected one BVH file\nusage: mamm inspect FILE.bvh [--json]")
include(${CMAKE_CURRENT_SOURCE_DIR}/align_cli.cmake)

# glTF outputs (docs/gltf.md; the files themselves are checked by tests/io/gltf_clients.test.mjs).
set(CONVERT_USAGE "usage: mamm convert IN.bvh OUT.{bvh,glb,gltf} [--fps F] [--up AXIS] [--gltf-scale M]")
mamm_cli_test(convert_glb RC 0 ARGS convert data/cmu_01_01_30fps.bvh ${OUT}/sample.glb
              STDOUT_HAS "wrote ${OUT}/sample.glb: 688 frames at 30 fps")
mamm_cli_test(convert_gltf_up RC 0 ARGS convert data/cmu_01_01_30fps.bvh ${OUT}/sample.gltf --up z --gltf-scale 0.05
              STDOUT_HAS "wrote ${OUT}/sample.gltf: 688 frames at 30 fps")
mamm_cli_test(convert_gltf_bad_up RC 2 ARGS convert ${FIX}/good.bvh ${OUT}/bad_up.glb --up w
              STDERR "mamm convert: option '--up': expected auto, x, y, z, -x, -y or -z, got 'w'\n${CONVERT_USAGE}"
              NO_FILE ${OUT}/bad_up.glb)
mamm_cli_test(convert_gltf_bad_scale RC 2 ARGS convert ${FIX}/good.bvh ${OUT}/bad_scale.glb --gltf-scale 0
              STDERR "mamm convert: option '--gltf-scale' must be between 1e-09 and 1e+09, got 0\n${CONVERT_USAGE}"
              NO_FILE ${OUT}/bad_scale.glb)
mamm_cli_test(convert_gltf_flags_need_gltf RC 2 ARGS convert ${FIX}/good.bvh ${OUT}/scaled.bvh --gltf-scale 0.01
              STDERR "mamm convert: --gltf-scale and --up apply to a .glb or .gltf output only\n${CONVERT_USAGE}"
              NO_FILE ${OUT}/scaled.bvh)
mamm_cli_test(convert_glb_unwritable RC 1 ARGS convert ${FIX}/good.bvh ${OUT}/no_such_dir/x.glb
              STDERR_HAS "mamm convert: ${OUT}/no_such_dir/x.glb: cannot create a temporary file beside it")
mamm_cli_test(align_gltf_scale_needs_gltf RC 2 ARGS align --motion data/cmu_01_01_30fps.bvh --control data/wave_chirp.json
              --out ${OUT}/scaled_align.bvh --gltf-scale 0.01
              STDERR_HAS "mamm align: --gltf-scale applies to a .glb or .gltf --out only" NO_FILE ${OUT}/scaled_align.bvh)

# A library of clips as the original (repeated --motion, a folder): one skeleton, clear errors;
# a folder's clips in name order (01_01 before 01_03 in the shares line).
string(REPLACE "CHANNELS 3 Zrotation Xrotation Yrotation" "CHANNELS 3 Xrotation Zrotation Yrotation" swapped "${HEAD}")
file(WRITE ${FIX}/swapped.bvh "${swapped}MOTION\nFrames: 2\nFrame Time: 0.0333333\n${FRAME}${FRAME}")
string(REPLACE "JOINT Chest" "JOINT Spine" renamed "${HEAD}")
file(WRITE ${FIX}/renamed.bvh "${renamed}MOTION\nFrames: 2\nFrame Time: 0.0333333\n${FRAME}${FRAME}")
mamm_cli_test(align_library_channels_differ RC 1
              ARGS align --motion ${FIX}/good.bvh --motion ${FIX}/swapped.bvh --control data/wave_chirp.json --out ${OUT}/lib_bad.bvh
              STDERR "mamm align: ${FIX}/swapped.bvh: not the same skeleton as ${FIX}/good.bvh: joint 1 'Chest' has channels Xrotation Zrotation Yrotation here, Zrotation Xrotation Yrotation in ${FIX}/good.bvh"
              NO_FILE ${OUT}/lib_bad.bvh)
mamm_cli_test(align_library_joint_differs RC 1
              ARGS align --motion ${FIX}/good.bvh --motion ${FIX}/good.bvh --motion ${FIX}/renamed.bvh --control data/wave_chirp.json --out ${OUT}/lib_bad.bvh
              STDERR "mamm align: ${FIX}/renamed.bvh: not the same skeleton as ${FIX}/good.bvh: joint 1 is 'Spine' here, 'Chest' in ${FIX}/good.bvh"
              NO_FILE ${OUT}/lib_bad.bvh)
file(MAKE_DIRECTORY ${FIX}/no_bvh_folder)
file(WRITE ${FIX}/no_bvh_folder/notes.txt "not a motion\n")
mamm_cli_test(align_library_empty_folder RC 1
              ARGS align --motion ${FIX}/no_bvh_folder --control data/wave_chirp.json --out ${OUT}/lib_bad.bvh
              STDERR "mamm align: ${FIX}/no_bvh_folder: the folder holds no .bvh file" NO_FILE ${OUT}/lib_bad.bvh)
mamm_cli_test(align_library_range RC 1
              ARGS align --motion data/cmu_01_01_30fps.bvh --motion data/cmu_01_03_30fps_12s.bvh --range 0:5 --control data/wave_chirp.json --out ${OUT}/lib_bad.bvh
              STDERR_HAS "mamm align: data/cmu_01_03_30fps_12s.bvh: a range (0:5 s) applies to a single original, not to a library of 2 clips"
              NO_FILE ${OUT}/lib_bad.bvh)
file(MAKE_DIRECTORY ${FIX}/library)
file(COPY ${PROJECT_SOURCE_DIR}/data/cmu_01_01_30fps.bvh ${PROJECT_SOURCE_DIR}/data/cmu_01_03_30fps_12s.bvh DESTINATION ${FIX}/library)
mamm_cli_test(align_library_folder RC 0
              ARGS align --motion ${FIX}/library --control data/wave_chirp.json --out ${OUT}/lib.bvh --stages 2 --rounds 2
              STDERR_HAS "mamm align: share of the output by clip: ${FIX}/library/cmu_01_01_30fps.bvh 0."
              STDOUT_HAS "wrote ${OUT}/lib.bvh: 300 frames at 30 fps")
mamm_cli_test(align_help_library RC 0 ARGS align --help STDOUT_HAS "repeat it, or name a folder")
# The library's feature cache (tests/cli/library_cache_cli.sh, docs/libraries.md): outputs
# byte-identical with the cache off, written and read; rebuilds; a damaged or unwritable cache.
add_test(NAME cli.align_library_cache COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/library_cache_cli.sh
                                              $<TARGET_FILE:mamm> ${PROJECT_SOURCE_DIR} ${OUT}/library_cache)
mamm_cli_test(align_help_cache RC 0 ARGS align --help STDOUT_HAS "--cache auto|off|FILE")
# The share-by-clip line of a library of more clips than it names (tests/cli/library_share_cli.sh):
# the largest 8 shares in order, the rest in all, each the report's provenance.share rounded.
add_test(NAME cli.align_library_share COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/library_share_cli.sh
                                              $<TARGET_FILE:mamm> ${PROJECT_SOURCE_DIR} ${OUT}/library_share)
# The library schedule (tests/cli/library_schedule_cli.sh, docs/libraries.md): the automatic switch
# above 12000 frames and its estimate, exact never switching, --schedule library and its report.
add_test(NAME cli.align_library_schedule COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/library_schedule_cli.sh
                                                 $<TARGET_FILE:mamm> ${PROJECT_SOURCE_DIR} ${OUT}/library_schedule)

# The peak-memory estimate behind `mamm align --max-memory` (apps/mamm/memory_estimate.*).
mamm_add_test(test_cli_memory SOURCES test_memory_estimate.cpp DEPS mamm_cli_memory)

# mamm make-control and mamm control.
set(MAKE_USAGE "usage: mamm make-control wave --out W.json [--shape sine|square|triangle] [--freq F[,F2...]] [--seconds S]
                                 [--fps F] [--amplitude A] [--center-alternate A] [--center-period P]
       mamm make-control labels --pattern \"walk:2s jump:1s walk:60\" --out L.txt [--fps F] [--repeat N]")
file(WRITE ${FIX}/circle.json "{\"points\": [[1, 0, 0], [0, 1, 0.5], [-1, 0, 1], [0, -1, 1.5], [1, 0, 2]]}\n")
mamm_cli_test(make_wave RC 0 ARGS make-control wave --freq 0.5,1.5 --seconds 4 --out ${OUT}/made_wave.json
              STDOUT_HAS "wrote ${OUT}/made_wave.json: 121 samples at 30 fps")
mamm_cli_test(make_labels RC 0 ARGS make-control labels --pattern "walk:2s jump:30" --repeat 2 --out ${OUT}/made.txt
              STDOUT_HAS "wrote ${OUT}/made.txt: 180 frames, 2 labels at 30 fps")
mamm_cli_test(control_sketch RC 0 ARGS control ${FIX}/circle.json --out ${OUT}/circle.csv --plot ${OUT}/circle.png
              STDOUT_HAS "wrote ${OUT}/circle.csv: sketch control, 61 frames x 2 dims at 30 fps")
file(WRITE ${FIX}/strip.txt "walk:60 jump:30 walk:60 jump:30\n")
mamm_cli_test(control_labels_fps RC 0 ARGS control ${FIX}/strip.txt --control-fps 30 --fps 15 --out ${OUT}/strip15.csv
              STDOUT_HAS "labels control, 90 frames x 2 dims at 15 fps")
mamm_cli_test(make_bad_shape RC 2 ARGS make-control wave --shape saw --out ${OUT}/saw.json NO_FILE ${OUT}/saw.json
              STDERR "mamm make-control: unknown wave shape 'saw' (expected sine, square or triangle)\n${MAKE_USAGE}")
mamm_cli_test(make_bad_freq RC 2 ARGS make-control wave --freq 1,,2 --out ${OUT}/f.json NO_FILE ${OUT}/f.json
              STDERR "mamm make-control: option '--freq' expects frequencies in Hz from 0 to 1000 separated by commas, got '1,,2'\n${MAKE_USAGE}")
mamm_cli_test(make_conflict RC 2 ARGS make-control labels --pattern a:3 --freq 2 --out ${OUT}/c.txt NO_FILE ${OUT}/c.txt
              STDERR "mamm make-control: --freq applies to waves, not labels\n${MAKE_USAGE}")
mamm_cli_test(make_bad_pattern RC 1 ARGS make-control labels --pattern "walk:0" --out ${OUT}/p.txt NO_FILE ${OUT}/p.txt
              STDERR "mamm make-control: --pattern:1: segment 'walk:0': the count must be a positive number of frames, or seconds with an 's' suffix")
mamm_cli_test(control_no_out RC 2 ARGS control ${FIX}/circle.json
              STDERR "mamm control: missing --out\nusage: mamm control FILE --out Y.csv [--control-type T] [--fps F] [--plot Y.png]")

# mamm stream end to end (tests/cli/stream_cli.sh): a wave through a fifo with frame lines out
# before the input ends, --out read back, chunking, sketch, audio, --realtime, bad input.
add_test(NAME cli.stream COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/stream_cli.sh $<TARGET_FILE:mamm>
                                 ${PROJECT_SOURCE_DIR} ${OUT}/stream)
