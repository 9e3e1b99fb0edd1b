// The mamm subcommands. Each takes the words after its name and returns the exit code.
#pragma once

#include <string>
#include <vector>

namespace mamm::cli {

int run_inspect(const std::vector<std::string>& words);
int run_convert(const std::vector<std::string>& words);
int run_align(const std::vector<std::string>& words);
int run_control(const std::vector<std::string>& words);
int run_make_control(const std::vector<std::string>& words);
int run_studio(const std::vector<std::string>& words);
int run_stream(const std::vector<std::string>& words);

}  // namespace mamm::cli
