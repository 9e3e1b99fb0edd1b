#include "server.hpp"

// clang-format off
// Eigen before httplib.h: <resolv.h>, which httplib includes, defines a macro _res that breaks
// Eigen's product kernels.
#include "jobs.hpp"
#include "studio_core.hpp"
#include "mamm/pipeline/run_options.hpp"
#include <httplib.h>
// clang-format on

#include <signal.h>
#include <unistd.h>

#include <atomic>
#include <cstdio>
#include <filesystem>
#include <mutex>
#include <thread>

#include "mamm/control/load.hpp"
#include "mamm/io/atomic_file.hpp"
#include "mamm/io/error.hpp"

namespace mamm::studio {
namespace {

using nlohmann::json;

// Content types. Debian's cpp-httplib compresses responses whose type is exactly
// "application/json", "application/javascript" or any "text/..." with Brotli at its slowest
// quality when the browser accepts it: seconds for three.js on loopback. These spellings are
// standard but outside that list, so they go out uncompressed (and the BVH is small enough).
constexpr const char* kJson = "application/json; charset=utf-8";
constexpr const char* kJavaScript = "application/x-javascript; charset=utf-8";
constexpr const char* kBvh = "application/octet-stream";

void send_json(httplib::Response& res, int status, const json& j) {
  res.status = status;
  res.set_content(j.dump(), kJson);
}

void send_error(httplib::Response& res, int status, const std::string& message) {
  send_json(res, status, {{"error", message}});
}

// A name for an uploaded file usable in error messages: letters, digits, ._- only.
std::string upload_name(const httplib::Request& req) {
  std::string name = req.has_param("name") ? req.get_param_value("name") : "upload.bvh";
  std::string clean;
  for (char c : name) {
    if (std::isalnum(static_cast<unsigned char>(c)) || c == '.' || c == '_' || c == '-') clean += c;
  }
  if (clean.empty()) clean = "upload.bvh";
  return clean.substr(0, 80);
}

class Studio {
 public:
  explicit Studio(std::shared_ptr<const Original> original) : original_(std::move(original)) {}

  std::shared_ptr<const Original> original() const {
    std::lock_guard lock(mu_);
    return original_;
  }
  void set_original(std::shared_ptr<const Original> o) {
    jobs_.cancel_all();
    std::lock_guard lock(mu_);
    original_ = std::move(o);
  }
  JobQueue& jobs() { return jobs_; }

 private:
  mutable std::mutex mu_;
  std::shared_ptr<const Original> original_;
  JobQueue jobs_;
};

json status_json(const JobStatus& s) {
  json j = {{"id", s.id},
            {"state", to_string(s.state)},
            {"progress", s.progress},
            {"preview_ready", s.preview_ready},
            {"seconds", s.seconds}};
  if (!s.phase.empty()) j["phase"] = s.phase;
  if (!s.error.empty()) j["error"] = s.error;
  return j;
}

json defaults_json() {
  // The options a page may set, with the library's defaults (pipeline::options_json).
  const json all = pipeline::options_json(pipeline::RunOptions{}, false);
  json options = json::object();
  for (const char* key : {"alpha", "lambda", "epsilon", "loop", "stages", "rounds", "patch",
                          "iterations", "normalize", "schedule", "precision", "foot_lock"}) {
    options[key] = all[key];
  }
  return {{"fps", kFps},
          {"max_body_bytes", kMaxBodyBytes},
          {"max_control_frames", kMaxRequestControlFrames},
          {"kept_jobs", JobQueue::kKeepFinished},
          {"options", options}};
}

// Runs a handler and turns every exception into a JSON error answer: the server never crashes on
// a request.
template <class F>
httplib::Server::Handler guarded(F f) {
  return [f](const httplib::Request& req, httplib::Response& res) {
    try {
      f(req, res);
    } catch (const BadRequest& e) {
      send_error(res, 400, e.what());
    } catch (const io::IoError& e) {
      send_error(res, 400, e.what());
    } catch (const std::exception& e) {
      send_error(res, 500, std::string("internal error: ") + e.what());
    } catch (...) {
      send_error(res, 500, "internal error");
    }
  };
}

void add_routes(httplib::Server& svr, Studio& studio) {
  svr.Get("/api/defaults", guarded([](const httplib::Request&, httplib::Response& res) {
            send_json(res, 200, defaults_json());
          }));

  svr.Get("/api/motion", guarded([&studio](const httplib::Request&, httplib::Response& res) {
            res.status = 200;
            res.set_content(studio.original()->json, kJson);
          }));

  svr.Post("/api/motion", guarded([&studio](const httplib::Request& req, httplib::Response& res) {
             if (req.body.empty()) throw BadRequest("body: expected the text of a BVH file");
             auto o = make_original(req.body, upload_name(req));
             studio.set_original(o);
             res.status = 200;
             res.set_content(o->json, kJson);
           }));

  svr.Post("/api/align", guarded([&studio](const httplib::Request& req, httplib::Response& res) {
             json body;
             try {
               body = json::parse(req.body);
             } catch (const json::parse_error& e) {
               throw BadRequest("body: invalid JSON at line " +
                                std::to_string(control::json_error_line(req.body, e.byte)) +
                                " (byte " + std::to_string(e.byte) + ")");
             } catch (const json::exception& e) {  // e.g. a number too large for a double
               throw BadRequest(std::string("body: invalid JSON: ") + e.what());
             }
             auto original = studio.original();
             AlignRequest r = parse_align_request(body, *original);
             const int frames = r.control.frames();
             const std::string id = studio.jobs().submit(std::move(original), std::move(r));
             send_json(res, 202, {{"id", id}, {"frames", frames}});
           }));

  svr.Get(R"(/api/jobs/([^/]+))",
          guarded([&studio](const httplib::Request& req, httplib::Response& res) {
            const std::string id = req.matches[1];
            const auto s = studio.jobs().status(id);
            if (!s)
              return send_error(res, 404,
                                "no job " + id +
                                    " (unknown, or forgotten: the server keeps the last " +
                                    std::to_string(JobQueue::kKeepFinished) + " finished jobs)");
            send_json(res, 200, status_json(*s));
          }));

  svr.Get(R"(/api/jobs/([^/]+)/result\.(bvh|json))",
          guarded([&studio](const httplib::Request& req, httplib::Response& res) {
            const std::string id = req.matches[1];
            const bool bvh = req.matches[2] == "bvh";
            const auto s = studio.jobs().status(id);
            if (!s) return send_error(res, 404, "no job " + id);
            const auto out = studio.jobs().result(id);
            if (!out) {
              return send_error(res, 409,
                                "job " + id + " has no result (state " + to_string(s->state) +
                                    (s->error.empty() ? "" : ": " + s->error) + ")");
            }
            res.status = 200;
            res.set_header("X-Mamm-Final", s->state == JobState::Done ? "true" : "false");
            if (bvh) {
              res.set_header("Content-Disposition",
                             "attachment; filename=\"mamm_job" + id + ".bvh\"");
              res.set_content(out->bvh, kBvh);
            } else {
              res.set_content(out->json, kJson);
            }
          }));

  // Unknown API paths and methods: a JSON 404 rather than httplib's empty one.
  auto not_found = guarded([](const httplib::Request& req, httplib::Response& res) {
    send_error(res, 404, "no route " + req.method + " " + req.path);
  });
  svr.Get(R"(/api/.*)", not_found);
  svr.Post(R"(/api/.*)", not_found);
  svr.Put(R"(/api/.*)", not_found);
  svr.Delete(R"(/api/.*)", not_found);

  // Errors httplib answers itself (413 body too large, 404 unknown file, 400 bad request line)
  // get a JSON body too.
  svr.set_error_handler(httplib::Server::HandlerWithResponse([](const httplib::Request&,
                                                                httplib::Response& res) {
    if (!res.body.empty()) return httplib::Server::HandlerResponse::Unhandled;
    std::string msg = "HTTP " + std::to_string(res.status);
    if (res.status == 404) msg = "not found";
    if (res.status == 400) msg = "bad request";
    if (res.status == 413)
      msg = "request body larger than the " + std::to_string(kMaxBodyBytes) + "-byte limit (8 MiB)";
    send_error(res, res.status, msg);
    return httplib::Server::HandlerResponse::Handled;
  }));
  svr.set_exception_handler([](const httplib::Request&, httplib::Response& res,
                               std::exception_ptr) { send_error(res, 500, "internal error"); });
}

}  // namespace

int serve(const ServerConfig& config, const std::function<void(int)>& on_listening) {
  namespace fs = std::filesystem;
  std::shared_ptr<const Original> original;
  try {
    original = make_original(io::read_file(config.motion_path), config.motion_path);
  } catch (const std::exception& e) {
    std::fprintf(stderr, "mamm-studio: %s\n", e.what());
    return 1;
  }
  const fs::path app = fs::path(config.web_dir) / "app";
  const fs::path three = fs::path(config.web_dir) / "node_modules" / "three";
  if (!fs::exists(app / "index.html")) {
    std::fprintf(
        stderr,
        "mamm-studio: %s has no app/index.html (pass --web DIR, the repository's web/ folder)\n",
        config.web_dir.c_str());
    return 1;
  }
  if (!fs::exists(three / "build" / "three.module.js")) {
    std::fprintf(
        stderr,
        "mamm-studio: warning: %s is missing; run scripts/install-studio-deps.sh (npm ci in web/) "
        "for the 3D view\n",
        three.string().c_str());
  }

  // SIGINT/SIGTERM are taken by a thread that stops the server (blocked here before any thread
  // starts, so every thread inherits the mask).
  sigset_t signals;
  sigemptyset(&signals);
  sigaddset(&signals, SIGINT);
  sigaddset(&signals, SIGTERM);
  pthread_sigmask(SIG_BLOCK, &signals, nullptr);

  Studio studio(original);
  httplib::Server svr;
  svr.new_task_queue = [] { return new httplib::ThreadPool(16); };
  svr.set_payload_max_length(kMaxBodyBytes);
  svr.set_keep_alive_timeout(2);
  svr.set_read_timeout(15, 0);
  svr.set_write_timeout(15, 0);
  for (const auto& [ext, mime] : {std::pair{"js", kJavaScript},
                                  {"mjs", kJavaScript},
                                  {"css", "text/css; charset=utf-8"},
                                  {"html", "text/html; charset=utf-8"},
                                  {"json", kJson},
                                  {"svg", "image/svg+xml"},
                                  {"png", "image/png"}}) {
    svr.set_file_extension_and_mimetype_mapping(ext, mime);
  }
  svr.set_mount_point("/vendor/three", three.string(), {{"Cache-Control", "max-age=3600"}});
  svr.set_mount_point("/", app.string(), {{"Cache-Control", "no-cache"}});
  add_routes(svr, studio);

  int port = config.port;
  if (port == 0) {
    port = svr.bind_to_any_port("127.0.0.1");
  } else if (!svr.bind_to_port("127.0.0.1", port)) {
    port = -1;
  }
  if (port <= 0) {
    std::fprintf(
        stderr,
        "mamm-studio: cannot listen on 127.0.0.1:%d (in use? try --port 0 for any free port)\n",
        config.port);
    return 1;
  }
  std::atomic<bool> signalled{false};
  std::thread stopper([&] {
    int sig = 0;
    sigwait(&signals, &sig);
    signalled = true;
    svr.stop();
  });
  on_listening(port);
  const bool ok = svr.listen_after_bind();
  // If the server ended by itself, the stopper still waits for a signal: send it one (blocked
  // in every thread, so only sigwait takes it).
  if (!signalled) kill(getpid(), SIGTERM);
  stopper.join();
  studio.jobs().cancel_all();
  std::fprintf(stderr, "mamm-studio: stopped\n");
  return ok ? 0 : 1;
}

}  // namespace mamm::studio
