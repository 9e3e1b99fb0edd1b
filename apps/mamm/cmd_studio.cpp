// mamm studio: runs the studio server (apps/studio, built as mamm-studio) with the same words.
#include <unistd.h>

#include <cerrno>
#include <cstdio>
#include <cstring>
#include <string>
#include <vector>

#include "cli.hpp"
#include "commands.hpp"

namespace mamm::cli {

int run_studio(const std::vector<std::string>& words) {
#ifdef MAMM_STUDIO_EXE
  std::vector<std::string> args{MAMM_STUDIO_EXE};
  args.insert(args.end(), words.begin(), words.end());
  std::vector<char*> argv;
  for (std::string& a : args) argv.push_back(a.data());
  argv.push_back(nullptr);
  ::execv(MAMM_STUDIO_EXE, argv.data());
  std::fprintf(stderr, "mamm studio: cannot run %s: %s\n", MAMM_STUDIO_EXE, std::strerror(errno));
  return kExitBadInput;
#else
  (void)words;
  std::fprintf(
      stderr,
      "mamm studio: not built (install libcpp-httplib-dev: bash scripts/install-studio-deps.sh)\n");
  return kExitBadInput;
#endif
}

}  // namespace mamm::cli
