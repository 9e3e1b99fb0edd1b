# tests for ot: the FSUGW solver, its gradient, POT fixtures (tools/make_pot_fixtures.py).
mamm_add_test(test_ot
  SOURCES gw_gradient_test.cpp pot_test.cpp solve_fsugw_test.cpp golden_plan_test.cpp factored_plan_test.cpp
          shifted_exp_test.cpp
  DEPS mamm::ot)
target_compile_definitions(test_ot PRIVATE
  MAMM_OT_FIXTURES="${CMAKE_CURRENT_SOURCE_DIR}/fixtures")
