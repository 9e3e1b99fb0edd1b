# ot: optimal transport (FSUGW). Pure numerics on Eigen matrices; depends on Eigen and, for
# FsugwOptions::threads, the internal worker threads (parallel/).
mamm_add_stage(ot SOURCES fsugw_options.cpp fsugw_result.cpp gw_gradient.cpp gw_loss.cpp
               fsugw_objective.cpp check_inputs.cpp fsugw_kernels.cpp solve_fsugw.cpp solve_factored.cpp
               low_rank.cpp DEPS mamm::parallel)
