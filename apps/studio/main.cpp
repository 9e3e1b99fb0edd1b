// mamm-studio: the local web app for sketch-to-motion (docs/studio.md).
#include <spawn.h>
#include <sys/wait.h>
#include <unistd.h>

#include <algorithm>
#include <cctype>
#include <cerrno>
#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <filesystem>
#include <string>
#include <vector>

#include "server.hpp"

#if defined(__GLIBC__)
#include <malloc.h>
#endif

extern char** environ;

namespace {

namespace fs = std::filesystem;

const char* kUsage =
    "usage: mamm-studio [--motion M.bvh] [--port 8080] [--open] [--web DIR] [--token T]\n"
    "                   [--max-workspaces 16] [--workspace-idle 1800] [--live-idle 10]\n"
    "\n"
    "Serves the mamm studio (draw a curve, the character follows it) on http://127.0.0.1:PORT/ "
    "only.\n"
    "\n"
    "options:\n"
    "  --motion M.bvh  the original motion (default: the bundled data/cmu_01_01_30fps.bvh);\n"
    "                  repeat it, or name a folder (every .bvh inside, by name), for a library\n"
    "                  of clips on one skeleton\n"
    "  --port N        TCP port on 127.0.0.1, 0 for any free one (default 8080)\n"
    "  --open          open the page in the desktop's browser (xdg-open)\n"
    "  --web DIR       the repository's web/ folder (default: found beside the build)\n"
    "  --token T       the token the API asks for (default: 128 random bits, printed in the\n"
    "                  address at start); letters, digits and -._~ only\n"
    "  --max-workspaces N   workspaces kept, one per open page; the least recently used\n"
    "                  goes first (default 16)\n"
    "  --workspace-idle S   seconds unused before a page's workspace expires (default 1800)\n"
    "  --live-idle S   seconds without samples before the server closes a live stream\n"
    "                  (default 10; at most 4 live streams are open at once)\n"
    "  --help          this text\n"
    "\n"
    "exit codes: 0 stopped cleanly (SIGINT/SIGTERM), 1 bad motion or port, 2 bad usage\n";

fs::path exe_dir() {
  std::error_code ec;
  const fs::path p = fs::read_symlink("/proc/self/exe", ec);
  return ec ? fs::path(".") : p.parent_path();
}

// The first candidate that holds `probe`, or "".
std::string find_dir(const std::vector<fs::path>& candidates, const std::string& probe) {
  for (const fs::path& c : candidates) {
    std::error_code ec;
    if (!c.empty() && fs::exists(c / probe, ec)) return fs::weakly_canonical(c, ec).string();
  }
  return "";
}

int usage_error(const std::string& msg) {
  std::fprintf(stderr, "mamm-studio: %s\n%s", msg.c_str(), kUsage);
  return 2;
}

void open_browser(const std::string& url) {
  const char* argv[] = {"xdg-open", url.c_str(), nullptr};
  pid_t pid = 0;
  if (posix_spawnp(&pid, "xdg-open", nullptr, nullptr, const_cast<char* const*>(argv), environ) !=
      0) {
    std::fprintf(stderr, "mamm-studio: could not run xdg-open; open %s yourself\n", url.c_str());
  }
}

}  // namespace

int main(int argc, char** argv) {
#if defined(__GLIBC__)
  // Many threads (the HTTP pool, one worker per workspace, the solver's) would each get a malloc
  // arena that keeps what it freed; two arenas keep the resident memory of a long session steady
  // (tests/studio/soak.mjs), at no measurable cost to the alignment's speed.
  mallopt(M_ARENA_MAX, 2);
#endif
  mamm::studio::ServerConfig config;
  bool open = false;
  std::string web;
  for (int i = 1; i < argc; ++i) {
    const std::string a = argv[i];
    auto value = [&](const char* flag) -> const char* {
      if (i + 1 >= argc) return nullptr;
      (void)flag;
      return argv[++i];
    };
    if (a == "--help" || a == "-h") {
      std::printf("%s", kUsage);
      return 0;
    } else if (a == "--version") {
      std::printf("mamm-studio %s\n", MAMM_VERSION);
      return 0;
    } else if (a == "--open") {
      open = true;
    } else if (a == "--motion") {
      const char* v = value("--motion");
      if (!v) return usage_error("option '--motion' needs a BVH file or folder");
      config.motion_paths.push_back(v);
    } else if (a == "--web") {
      const char* v = value("--web");
      if (!v) return usage_error("option '--web' needs a folder");
      web = v;
    } else if (a == "--token") {
      const char* v = value("--token");
      if (!v) return usage_error("option '--token' needs a value");
      const std::string t = v;
      const bool ok = !t.empty() && t.size() <= 256 && std::all_of(t.begin(), t.end(), [](char c) {
        return std::isalnum(static_cast<unsigned char>(c)) || c == '-' || c == '.' || c == '_' ||
               c == '~';
      });
      if (!ok)
        return usage_error(
            "option '--token' expects 1 to 256 letters, digits or -._~ (it goes into a URL and "
            "a cookie)");
      config.token = t;
    } else if (a == "--max-workspaces" || a == "--workspace-idle" || a == "--live-idle") {
      const char* v = value(a.c_str());
      const long max = a == "--max-workspaces" ? 1000 : a == "--live-idle" ? 3600 : 7 * 24 * 3600;
      char* end = nullptr;
      errno = 0;
      const long n = v ? std::strtol(v, &end, 10) : 0;
      if (!v || *v == '\0' || *end != '\0' || errno != 0 || n < 1 || n > max) {
        return usage_error("option '" + a + "' expects a whole number from 1 to " +
                           std::to_string(max) + (v ? std::string(", got '") + v + "'" : ""));
      }
      if (a == "--max-workspaces") {
        config.workspaces.max_workspaces = static_cast<size_t>(n);
      } else if (a == "--live-idle") {
        config.live.idle = std::chrono::seconds(n);
      } else {
        config.workspaces.idle = std::chrono::seconds(n);
      }
    } else if (a == "--port") {
      const char* v = value("--port");
      if (!v) return usage_error("option '--port' needs a number");
      char* end = nullptr;
      errno = 0;
      const long p = std::strtol(v, &end, 10);
      if (*v == '\0' || *end != '\0' || errno != 0 || p < 0 || p > 65535) {
        return usage_error(std::string("option '--port' expects 0 to 65535, got '") + v + "'");
      }
      config.port = static_cast<int>(p);
    } else {
      return usage_error("unknown argument '" + a + "'");
    }
  }
  const fs::path here = exe_dir();
  // Installed layout (bin/ beside share/mamm/), the build tree (build/<preset>/apps/studio), and
  // the source paths compiled in.
  config.web_dir =
      !web.empty()
          ? web
          : find_dir({here / "../share/mamm/web", here / "../../../../web", MAMM_STUDIO_WEB_DIR},
                     "app/index.html");
  if (config.web_dir.empty()) {
    std::fprintf(stderr,
                 "mamm-studio: cannot find the page (web/app/index.html); pass --web DIR\n");
    return 1;
  }
  if (config.motion_paths.empty()) {
    const std::string data =
        find_dir({here / "../share/mamm/data", here / "../../../../data", MAMM_STUDIO_DATA_DIR},
                 "cmu_01_01_30fps.bvh");
    if (data.empty()) {
      std::fprintf(
          stderr,
          "mamm-studio: cannot find the bundled data/cmu_01_01_30fps.bvh; pass --motion M.bvh\n");
      return 1;
    }
    config.motion_paths = {(fs::path(data) / "cmu_01_01_30fps.bvh").string()};
  }
  return mamm::studio::serve(config, [&](int port, const std::string& token) {
    const std::string url = "http://127.0.0.1:" + std::to_string(port) + "/?token=" + token;
    std::string motion = config.motion_paths[0];
    for (size_t i = 1; i < config.motion_paths.size(); ++i) motion += ", " + config.motion_paths[i];
    std::printf("mamm-studio: serving %s on %s (motion %s); Ctrl-C stops\n", config.web_dir.c_str(),
                url.c_str(), motion.c_str());
    std::fflush(stdout);
    if (open) open_browser(url);
  });
}
