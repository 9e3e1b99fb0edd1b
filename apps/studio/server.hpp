// The studio's HTTP layer: routes of docs/studio.md on cpp-httplib, bound to 127.0.0.1 only.
#pragma once

#include <functional>
#include <memory>
#include <string>
#include <vector>

#include "live.hpp"
#include "workspaces.hpp"

namespace mamm::studio {

struct ServerConfig {
  std::string web_dir;  ///< folder with app/ (the page) and node_modules/three
  /// The original loaded at start: one BVH file, or several files and folders (every .bvh inside,
  /// by name) as one library, as `mamm align --motion` takes them.
  std::vector<std::string> motion_paths;
  int port = 8080;             ///< 0: any free port
  std::string token;           ///< the API's token; empty: a random one (access.hpp make_token)
  WorkspaceLimits workspaces;  ///< how many page workspaces, for how long, in how much memory
  LiveLimits live;             ///< how many live streams, closed after how long without samples
};

/// Loads the motion, binds 127.0.0.1:port, calls on_listening(port, token) and serves until
/// SIGINT or SIGTERM. Returns the process exit code (0 after a clean stop, 1 when the motion or
/// the port is unusable; the message goes to stderr).
int serve(const ServerConfig& config,
          const std::function<void(int port, const std::string& token)>& on_listening);

}  // namespace mamm::studio
