find_package(PkgConfig REQUIRED)
pkg_check_modules(STB REQUIRED IMPORTED_TARGET stb)
mamm_add_stage(report SOURCES heatmap.cpp lineplot.cpp DEPS mamm::io)
target_link_libraries(mamm_report PRIVATE PkgConfig::STB)
