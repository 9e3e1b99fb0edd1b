find_package(PkgConfig REQUIRED)
pkg_check_modules(STB REQUIRED IMPORTED_TARGET stb)
mamm_add_test(test_report SOURCES test_heatmap.cpp DEPS mamm::report PkgConfig::STB)
