find_package(nlohmann_json 3 REQUIRED)
# The one path from files and options to an aligned motion and its report, behind the CLI, the
# Python module and the studio.
mamm_add_stage(pipeline SOURCES run_options.cpp prepared_original.cpp library_cache.cpp prepared_control.cpp run_alignment.cpp report.cpp
               preview.cpp suggest_keyframes.cpp
               DEPS mamm::align mamm::control mamm::motion mamm::io mamm::patch nlohmann_json::nlohmann_json)
target_compile_definitions(mamm_pipeline PRIVATE MAMM_VERSION="${PROJECT_VERSION}")
