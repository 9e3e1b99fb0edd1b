# tests for ot: the FSUGW solver, its gradient, POT fixtures (tools/make_pot_fixtures.py).
mamm_add_test(test_ot
  SOURCES test_gw_gradient.cpp test_pot.cpp test_solve_fsugw.cpp test_golden_plan.cpp test_factored_plan.cpp
          test_shifted_exp.cpp test_pass_kernels.cpp
  DEPS mamm::ot)
target_compile_definitions(test_ot PRIVATE
  MAMM_OT_FIXTURES="${CMAKE_CURRENT_SOURCE_DIR}/fixtures")
