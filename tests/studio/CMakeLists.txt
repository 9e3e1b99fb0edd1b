# The studio's tests, through CTest: the HTTP API on loopback (node's test runner against the real
# mamm-studio on a free port) and the browser end-to-end test (Debian chromium driven by
# playwright-core from web/node_modules; skipped, exit 77, when either is missing).
if(NOT TARGET mamm-studio)
  message(STATUS "mamm: studio tests off (the studio is not built)")
  return()
endif()
find_program(MAMM_NODE node)
if(NOT MAMM_NODE)
  message(STATUS "mamm: studio tests off (install nodejs, or run scripts/install-studio-deps.sh)")
  return()
endif()

set(studio_env
  "MAMM_STUDIO=$<TARGET_FILE:mamm-studio>"
  "MAMM_WEB=${PROJECT_SOURCE_DIR}/web"
  "MAMM_DATA=${PROJECT_SOURCE_DIR}/data"
  "MAMM_CLI=$<TARGET_FILE:mamm>")

add_test(NAME studio_server
         COMMAND ${MAMM_NODE} --test ${CMAKE_CURRENT_SOURCE_DIR}/server.test.mjs)
set_tests_properties(studio_server PROPERTIES ENVIRONMENT "${studio_env}" TIMEOUT 480)

# The page's project file checks, key fitting and undo history (web/app/project.js, history.js).
add_test(NAME studio_project
         COMMAND ${MAMM_NODE} --test ${CMAKE_CURRENT_SOURCE_DIR}/project.test.mjs)
set_tests_properties(studio_project PROPERTIES ENVIRONMENT "${studio_env}" TIMEOUT 60)

# Screenshots and the downloaded BVH land in <build>/tests/studio/e2e/.
add_test(NAME studio_e2e
         COMMAND ${MAMM_NODE} ${CMAKE_CURRENT_SOURCE_DIR}/e2e.mjs --server $<TARGET_FILE:mamm-studio>
                 --web ${PROJECT_SOURCE_DIR}/web --out ${CMAKE_CURRENT_BINARY_DIR}/e2e)
set_tests_properties(studio_e2e PROPERTIES SKIP_RETURN_CODE 77 TIMEOUT 300 RUN_SERIAL TRUE)

# Undo/redo, project files, the autosave and uploads with keys (issue 18, items 3-5), in its own
# browser; screenshots and the saved project land in <build>/tests/studio/e2e_projects/.
add_test(NAME studio_e2e_projects
         COMMAND ${MAMM_NODE} ${CMAKE_CURRENT_SOURCE_DIR}/e2e_projects.mjs --server $<TARGET_FILE:mamm-studio>
                 --web ${PROJECT_SOURCE_DIR}/web --out ${CMAKE_CURRENT_BINARY_DIR}/e2e_projects)
set_tests_properties(studio_e2e_projects PROPERTIES SKIP_RETURN_CODE 77 TIMEOUT 180 RUN_SERIAL TRUE)

# The live stream (issue 20, item 3): samples in by POST, final frames out as server-sent events;
# order, finality, bad samples, disconnects, the idle close, the bounds and access.
add_test(NAME studio_live
         COMMAND ${MAMM_NODE} --test ${CMAKE_CURRENT_SOURCE_DIR}/live.test.mjs)
# The bounds of studio_live and studio_server guard against a hang: under ASan on a busy machine
# they ran 106-140 s against the 120-180 s they had.
set_tests_properties(studio_live PROPERTIES ENVIRONMENT "${studio_env}" TIMEOUT 480)

# The live stream in the page: a stroke drawn in real time, frames shown while the pen is down,
# the latency on the page; screenshots land in <build>/tests/studio/e2e_live/.
add_test(NAME studio_e2e_live
         COMMAND ${MAMM_NODE} ${CMAKE_CURRENT_SOURCE_DIR}/e2e_live.mjs --server $<TARGET_FILE:mamm-studio>
                 --web ${PROJECT_SOURCE_DIR}/web --out ${CMAKE_CURRENT_BINARY_DIR}/e2e_live)
set_tests_properties(studio_e2e_live PROPERTIES SKIP_RETURN_CODE 77 TIMEOUT 180 RUN_SERIAL TRUE)

# The live stream's latency over HTTP, 3 s so that it keeps working (prints; fails only on missing
# or disordered frames). Longer: node tests/studio/live_latency.mjs --server ... --seconds 60.
add_test(NAME studio_live_latency_smoke
         COMMAND ${MAMM_NODE} ${CMAKE_CURRENT_SOURCE_DIR}/live_latency.mjs --server $<TARGET_FILE:mamm-studio>
                 --web ${PROJECT_SOURCE_DIR}/web --seconds 3)
set_tests_properties(studio_live_latency_smoke PROPERTIES TIMEOUT 60)

# Library uploads (issue 19, item 1): several BVH files as one original, the skeleton-mismatch
# error, keyframes naming a clip, provenance and per-clip shares; the server, then the page.
add_test(NAME studio_library
         COMMAND ${MAMM_NODE} --test ${CMAKE_CURRENT_SOURCE_DIR}/library.test.mjs)
set_tests_properties(studio_library PROPERTIES ENVIRONMENT "${studio_env}" TIMEOUT 120)
add_test(NAME studio_e2e_library
         COMMAND ${MAMM_NODE} ${CMAKE_CURRENT_SOURCE_DIR}/e2e_library.mjs --server $<TARGET_FILE:mamm-studio>
                 --web ${PROJECT_SOURCE_DIR}/web --data ${PROJECT_SOURCE_DIR}/data
                 --out ${CMAKE_CURRENT_BINARY_DIR}/e2e_library)
set_tests_properties(studio_e2e_library PROPERTIES SKIP_RETURN_CODE 77 TIMEOUT 180 RUN_SERIAL TRUE)

# The viewer frames a newly loaded clip whole: a CMU clip and a Character Creator one (its root
# joint on the floor under the hips); screenshots land in <build>/tests/studio/e2e_framing/.
add_test(NAME studio_e2e_framing
         COMMAND ${MAMM_NODE} ${CMAKE_CURRENT_SOURCE_DIR}/e2e_framing.mjs --server $<TARGET_FILE:mamm-studio>
                 --web ${PROJECT_SOURCE_DIR}/web --data ${PROJECT_SOURCE_DIR}/data
                 --shared ${PROJECT_SOURCE_DIR}/../shared/data
                 --out ${CMAKE_CURRENT_BINARY_DIR}/e2e_framing)
set_tests_properties(studio_e2e_framing PROPERTIES SKIP_RETURN_CODE 77 TIMEOUT 120 RUN_SERIAL TRUE)

# The latency benchmark runs once, quickly, so that it keeps building and working (no timing check).
add_test(NAME studio_bench_smoke COMMAND $<TARGET_FILE:bench_studio> --reps 1 --full-reps 0)
set_tests_properties(studio_bench_smoke PROPERTIES TIMEOUT 120)

# Load and soak: 4 clients with their own workspaces for 60 s (aligns, polls, uploads, cancels,
# bad requests), every answer checked, no 5xx, resident memory steady after the warm-up; prints
# p50/p99 latencies (docs/studio.md). Longer runs: node tests/studio/soak.mjs --seconds 300.
# Under the sanitizers it runs 30 s for the memory errors under load; ASan's allocator (its
# quarantine) makes resident memory meaningless there, so that check is off.
if(MAMM_SANITIZE)
  set(soak_args --seconds 30 --memory-check off)
else()
  set(soak_args --seconds 60)
endif()
add_test(NAME studio_soak
         COMMAND ${MAMM_NODE} ${CMAKE_CURRENT_SOURCE_DIR}/soak.mjs --server $<TARGET_FILE:mamm-studio>
                 --web ${PROJECT_SOURCE_DIR}/web --data ${PROJECT_SOURCE_DIR}/data --clients 4
                 ${soak_args})
set_tests_properties(studio_soak PROPERTIES TIMEOUT 240 RUN_SERIAL TRUE)
