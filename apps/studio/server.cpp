#include "server.hpp"

// clang-format off
// Eigen before httplib.h: <resolv.h>, which httplib includes, defines a macro _res that breaks
// Eigen's product kernels.
#include "access.hpp"
#include "jobs.hpp"
#include "live.hpp"
#include "mamm/pipeline/prepared_original.hpp"
#include "studio_core.hpp"
#include "workspaces.hpp"
#include "mamm/pipeline/run_options.hpp"
#include <httplib.h>
// clang-format on

#include <signal.h>
#include <unistd.h>

#if defined(__GLIBC__)
#include <malloc.h>
#endif

#include <algorithm>
#include <atomic>
#include <cctype>
#include <cstdio>
#include <filesystem>
#include <mutex>
#include <thread>
#include <vector>

#include "mamm/control/load.hpp"
#include "mamm/io/atomic_file.hpp"
#include "mamm/io/error.hpp"
#include "mamm/io/write_gltf.hpp"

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
constexpr const char* kGlb = "model/gltf-binary";
constexpr const char* kGltf = "model/gltf+json";

void send_json(httplib::Response& res, int status, const json& j) {
  res.status = status;
  res.set_content(j.dump(), kJson);
}

void send_error(httplib::Response& res, int status, const std::string& message) {
  send_json(res, status, {{"error", message}});
}

// Most files one POST /api/library takes.
constexpr size_t kMaxLibraryFiles = 64;

// A name for an uploaded file usable in error messages: letters, digits, ._- only.
std::string clean_name(const std::string& name) {
  std::string clean;
  for (char c : name) {
    if (std::isalnum(static_cast<unsigned char>(c)) || c == '.' || c == '_' || c == '-') clean += c;
  }
  if (clean.empty()) clean = "upload.bvh";
  return clean.substr(0, 80);
}

std::string upload_name(const httplib::Request& req) {
  return clean_name(req.has_param("name") ? req.get_param_value("name") : "upload.bvh");
}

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

json defaults_json(const WorkspaceLimits& limits) {
  // The options a page may set, with the library's defaults (pipeline::options_json).
  const json all = pipeline::options_json(pipeline::RunOptions{}, false);
  json options = json::object();
  for (const char* key : {"alpha", "lambda", "epsilon", "loop", "stages", "rounds", "patch",
                          "iterations", "normalize", "schedule", "precision", "foot_lock",
                          "carry_root", "plant_glides", "speed_limit", "library_budget"}) {
    options[key] = all[key];
  }
  return {{"fps", kFps},
          {"max_body_bytes", kMaxBodyBytes},
          {"max_control_frames", kMaxRequestControlFrames},
          {"kept_jobs", JobQueue::kKeepFinished},
          {"workspaces",
           {{"max", limits.max_workspaces},
            {"idle_seconds", limits.idle.count()},
            {"max_bytes", limits.max_bytes}}},
          {"options", options}};
}

// ---- access (access.hpp; docs/studio.md "Access") ------------------------------------------

bool has_body(const httplib::Request& req) {
  if (req.has_header("Transfer-Encoding")) return true;
  const std::string n = req.get_header_value("Content-Length");
  return !n.empty() && n != "0";
}

struct Refusal {
  int status;
  std::string message;
};

// The media types each API route with a body accepts.
std::vector<std::string> accepted_types(const httplib::Request& req) {
  if (req.path == "/api/motion") return {"application/octet-stream", "application/x-bvh"};
  if (req.path == "/api/align" || req.path == "/api/workspaces" || req.path == "/api/library" ||
      req.path.rfind("/api/live", 0) == 0)
    return {"application/json"};
  return {};
}

// The studio's own address, and what a refused page or script is told to open.
std::string own_address(int port) { return "127.0.0.1:" + std::to_string(port); }
std::string open_printed_address(int port) {
  return "open the address mamm-studio printed when it started (http://" + own_address(port) +
         "/?token=...)";
}

// Host, Origin, token and content type. A request that carries a body is checked after its
// body is read (body_route), so that its bytes are never taken for the next request on the
// connection; the others before routing (pre_route).
std::optional<Refusal> refusal(const httplib::Request& req, int port, const std::string& token) {
  const std::string own = own_address(port);
  const std::string host = req.get_header_value("Host");
  if (!host_allowed(host, port)) {
    return Refusal{403, "Host '" + host.substr(0, 100) + "' is not this studio's address (" + own +
                            ", localhost:" + std::to_string(port) + " or [::1]:" +
                            std::to_string(port) + "): the studio answers only its own page"};
  }
  const bool api = req.path.rfind("/api/", 0) == 0;
  const bool safe = req.method == "GET" || req.method == "HEAD";
  if (req.has_header("Origin") && (api || !safe) &&
      !origin_allowed(req.get_header_value("Origin"), port)) {
    return Refusal{403, "Origin '" + req.get_header_value("Origin").substr(0, 100) +
                            "' is not this studio's page (http://" + own +
                            "): requests from other sites are refused"};
  }
  if (!api && safe) return std::nullopt;  // static files load without the token
  const auto given =
      request_token(req.get_header_value("Authorization"), req.get_header_value("Cookie"), port);
  if (!given || !token_equal(*given, token)) {
    return Refusal{401, std::string(given ? "wrong" : "missing") +
                            " token: " + open_printed_address(port) +
                            ", or send the header 'Authorization: Bearer TOKEN'"};
  }
  if (!safe && req.method != "DELETE") {
    const std::string type = media_type(req.get_header_value("Content-Type"));
    const std::vector<std::string> accepted = accepted_types(req);
    const bool empty_ok =
        (req.path == "/api/workspaces" || req.path == "/api/live") && !has_body(req);
    if (!empty_ok && !accepted.empty() &&
        std::find(accepted.begin(), accepted.end(), type) == accepted.end()) {
      std::string list;
      for (const std::string& a : accepted) list += (list.empty() ? "" : " or ") + a;
      return Refusal{415,
                     "Content-Type '" + (type.empty() ? std::string("none") : type.substr(0, 100)) +
                         "' is not accepted by " + req.method + " " + req.path + ": send " + list};
    }
    if (accepted.empty() &&
        (type == "application/x-www-form-urlencoded" || type == "multipart/form-data")) {
      return Refusal{415, "Content-Type '" + type + "' is not accepted by the studio"};
    }
  }
  return std::nullopt;
}

// Methods whose bodies httplib hands to a content-reader route (every such route of the studio is
// one: body_route).
bool has_reader_route(const httplib::Request& req) {
  return req.method == "POST" || req.method == "PUT" || req.method == "PATCH" ||
         (req.method == "DELETE" && has_body(req));
}

// Before routing: the page's ?token= (a cookie, then the address without it), and the checks of
// every request that a content-reader route will not check itself.
httplib::Server::HandlerResponse pre_route(const httplib::Request& req, httplib::Response& res,
                                           int port, const std::string& token) {
  if (has_reader_route(req)) return httplib::Server::HandlerResponse::Unhandled;
  if (const auto r = refusal(req, port, token)) {
    send_error(res, r->status, r->message);
    return httplib::Server::HandlerResponse::Handled;
  }
  const bool api = req.path.rfind("/api/", 0) == 0;
  if (!api && req.method == "GET" && req.has_param("token")) {
    if (!token_equal(req.get_param_value("token"), token)) {
      send_error(res, 401, "wrong token in the address: " + open_printed_address(port));
      return httplib::Server::HandlerResponse::Handled;
    }
    res.set_header("Set-Cookie",
                   token_cookie_name(port) + "=" + token + "; Path=/; HttpOnly; SameSite=Strict");
    // the address as it came, less its token=... parameter
    std::string location = req.path, sep = "?";
    const size_t q = req.target.find('?');
    std::string_view query =
        q == std::string::npos ? std::string_view() : std::string_view(req.target).substr(q + 1);
    while (!query.empty()) {
      const size_t amp = query.find('&');
      const std::string_view part = query.substr(0, amp);
      if (!part.empty() && part.substr(0, 6) != "token=" && part != "token") {
        location += sep + std::string(part);
        sep = "&";
      }
      if (amp == std::string_view::npos) break;
      query.remove_prefix(amp + 1);
    }
    res.status = 303;
    res.set_header("Location", location);
    res.set_header("Cache-Control", "no-store");
    return httplib::Server::HandlerResponse::Handled;
  }
  return httplib::Server::HandlerResponse::Unhandled;
}

// Runs a handler f(req, body, res) and turns every exception into a JSON error answer: the server
// never crashes on a request.
template <class F>
void run_guarded(const F& f, const httplib::Request& req, const std::string& body,
                 httplib::Response& res) {
  try {
    f(req, body, res);
  } catch (const BadRequest& e) {
    send_error(res, 400, e.what());
  } catch (const io::IoError& e) {
    send_error(res, 400, e.what());
  } catch (const WorkspaceGone& e) {
    send_error(res, 410, e.what());
  } catch (const LiveGone& e) {
    send_error(res, 404, e.what());
  } catch (const LiveBusy& e) {
    send_error(res, 503, e.what());
  } catch (const std::exception& e) {
    send_error(res, 500, std::string("internal error: ") + e.what());
  } catch (...) {
    send_error(res, 500, "internal error");
  }
}

// A route without a body (checked by pre_route).
template <class F>
httplib::Server::Handler guarded(F f) {
  return [f](const httplib::Request& req, httplib::Response& res) {
    run_guarded(f, req, std::string(), res);
  };
}

// A route whose request carries a body: reads all of it (within kMaxBodyBytes, whatever its type;
// httplib answers 413 past it), then checks access and runs f(req, body, res).
template <class F>
httplib::Server::HandlerWithContentReader body_route(const int& port, const std::string& token,
                                                     F f) {
  return [&port, &token, f](const httplib::Request& req, httplib::Response& res,
                            const httplib::ContentReader& reader) {
    std::string body;
    bool read = true, too_big = false;
    if (!has_body(req)) {
      // no Content-Length and not chunked: an empty body (httplib would refuse to read it)
    } else if (req.is_multipart_form_data()) {  // refused below; read and dropped
      read = reader([](const httplib::MultipartFormData&) { return true; },
                    [](const char*, size_t) { return true; });
    } else {
      // httplib skips a Content-Length body over the limit itself (413); a chunked one is read
      // here and dropped past the limit (up to 8 x the limit, then the connection is given up),
      // so that the connection stays in step.
      size_t dropped = 0;
      read = reader([&](const char* data, size_t n) {
        if (too_big || body.size() + n > kMaxBodyBytes) {
          too_big = true;
          dropped += n;
          return dropped <= 8 * kMaxBodyBytes;
        }
        body.append(data, n);
        return true;
      });
    }
    if (too_big || (!read && res.status == 413)) {  // whatever its type
      return send_error(
          res, 413,
          "request body larger than the " + std::to_string(kMaxBodyBytes) + "-byte limit (8 MiB)");
    }
    if (const auto r = refusal(req, port, token)) return send_error(res, r->status, r->message);
    if (!read) return send_error(res, 400, "body: could not be read");
    run_guarded(f, req, body, res);
  };
}

// The workspace a request names: the X-Mamm-Workspace header, or ?workspace= (download links);
// none: the default workspace.
std::shared_ptr<Workspace> workspace_of(Workspaces& spaces, const httplib::Request& req) {
  std::string id = req.get_header_value("X-Mamm-Workspace");
  if (id.empty() && req.has_param("workspace")) id = req.get_param_value("workspace");
  return spaces.find(id);
}

json parse_body(const std::string& text) {
  try {
    return json::parse(text);
  } catch (const json::parse_error& e) {
    throw BadRequest("body: invalid JSON at line " +
                     std::to_string(control::json_error_line(text, e.byte)) + " (byte " +
                     std::to_string(e.byte) + ")");
  } catch (const json::exception& e) {  // e.g. a number too large for a double
    throw BadRequest(std::string("body: invalid JSON: ") + e.what());
  }
}

// The live stream (live.hpp; docs/studio.md "Live stream"): samples in by POST, final frames out
// as server-sent events on one long GET. Every route sits behind the same checks as the others
// (pre_route and body_route: Host, Origin, token, content type).
void add_live_routes(httplib::Server& svr, Workspaces& spaces, LiveStreams& live, const int& port,
                     const std::string& token) {
  svr.Post("/api/live",
           body_route(
               port, token,
               [&spaces, &live](const httplib::Request& req, const std::string& text,
                                httplib::Response& res) {
                 const auto w = workspace_of(spaces, req);
                 const auto original = w->original();  // the same one for the keys and the stream
                 const LiveRequest r =
                     parse_live_request(text.empty() ? json() : parse_body(text), *original);
                 const auto s = live.create(w->id(), original, r);
                 send_json(
                     res, 201,
                     {{"stream", s->id()},
                      {"fps", kFps},
                      {"lookahead_frames", s->lookahead()},
                      {"lookahead_seconds", s->lookahead() / kFps},
                      {"soft_keys", r.constraints.soft.size()},
                      {"hard_keys", r.constraints.hard.size()},
                      {"negative_ranges", r.constraints.negative.size()},
                      {"foot_lock", s->foot_lock()},
                      {"speed_limit", r.speed_limit},
                      {"idle_seconds", std::chrono::duration<double>(live.limits().idle).count()}});
               }));

  svr.Post(R"(/api/live/([^/]+)/samples)",
           body_route(port, token,
                      [&spaces, &live](const httplib::Request& req, const std::string& text,
                                       httplib::Response& res) {
                        const auto w = workspace_of(spaces, req);
                        const auto s = live.find(req.matches[1], w->id());
                        const json body = parse_body(text);
                        if (!body.is_object()) throw BadRequest("body: expected a JSON object");
                        for (const auto& [key, v] : body.items()) {
                          if (key != "points" && key != "end")
                            throw BadRequest(key + ": unknown field (expected points or end)");
                        }
                        if (body.contains("end") && !body["end"].is_boolean())
                          throw BadRequest("end: expected true or false");
                        const bool end = body.value("end", false);
                        send_json(
                            res, 200,
                            s->push(body.contains("points") ? body["points"] : json::array(), end));
                      }));

  svr.Get(
      R"(/api/live/([^/]+)/events)",
      guarded([&spaces, &live](const httplib::Request& req, const std::string&,
                               httplib::Response& res) {
        const auto w = workspace_of(spaces, req);
        const auto s = live.find(req.matches[1], w->id());
        if (!s->attach())
          return send_error(res, 409, "live stream " + s->id() + " already has its events channel");
        res.status = 200;
        res.set_header("Cache-Control", "no-store");
        // Exactly text/event-stream: httplib never compresses that type (it would hold events
        // back in the compressor).
        res.set_chunked_content_provider(
            "text/event-stream",
            [s, &live](size_t, httplib::DataSink& sink) {
              bool over = false;
              std::string text = s->next_events(std::chrono::milliseconds(1000), over);
              // A comment every second without events: the write that fails finds a page
              // that went away.
              if (text.empty()) text = ": ping\n\n";
              if (!sink.write(text.data(), text.size())) return false;
              if (over) sink.done();
              return true;
            },
            [s, &live](bool) {
              live.close(s->id(),
                         s->over() ? "ended" : "closed: the page's events channel disconnected");
            });
      }));

  auto close = [&spaces, &live](const httplib::Request& req, const std::string&,
                                httplib::Response& res) {
    const auto w = workspace_of(spaces, req);
    const auto s = live.find(req.matches[1], w->id());
    live.close(s->id(), "closed by the page");
    send_json(res, 200, {{"closed", s->id()}});
  };
  svr.Delete(R"(/api/live/([^/]+))", guarded(close));
  svr.Delete(R"(/api/live/([^/]+))", body_route(port, token, close));
}

void add_routes(httplib::Server& svr, Workspaces& spaces, LiveStreams& live, const int& port,
                const std::string& token) {
  add_live_routes(svr, spaces, live, port, token);
  svr.Get("/api/defaults",
          guarded([&spaces](const httplib::Request&, const std::string&, httplib::Response& res) {
            send_json(res, 200, defaults_json(spaces.limits()));
          }));

  auto new_workspace = [&spaces](const httplib::Request&, const std::string&,
                                 httplib::Response& res) {
    send_json(res, 201, {{"workspace", spaces.create()->id()}});
  };
  svr.Post("/api/workspaces", body_route(port, token, new_workspace));

  svr.Get("/api/motion", guarded([&spaces](const httplib::Request& req, const std::string&,
                                           httplib::Response& res) {
            res.status = 200;
            res.set_content(workspace_of(spaces, req)->original()->json, kJson);
          }));

  auto upload = [&spaces](const httplib::Request& req, const std::string& bvh,
                          httplib::Response& res) {
    const auto w = workspace_of(spaces, req);
    if (bvh.empty()) throw BadRequest("body: expected the text of a BVH file");
    auto o = make_original(bvh, upload_name(req));
    w->set_original(o);
    spaces.enforce(w.get());
#if defined(__GLIBC__)
    malloc_trim(0);  // parsing freed a few times the file's size, in an HTTP thread's arena
#endif
    res.status = 200;
    res.set_content(o->json, kJson);
  };
  svr.Post("/api/motion", body_route(port, token, upload));

  // Several BVH files at once: a library original (make_library), the body JSON
  // {"files": [{"name": "a.bvh", "bvh": "HIERARCHY ..."}, ...]} within the 8 MiB cap.
  auto upload_library = [&spaces](const httplib::Request& req, const std::string& text,
                                  httplib::Response& res) {
    const auto w = workspace_of(spaces, req);
    const json body = parse_body(text);
    if (!body.is_object() || !body.contains("files") || !body["files"].is_array())
      throw BadRequest("files: expected an array of {\"name\", \"bvh\"}");
    const json& files = body["files"];
    if (files.empty() || files.size() > kMaxLibraryFiles) {
      throw BadRequest("files: expected 1 to " + std::to_string(kMaxLibraryFiles) +
                       " BVH files, got " + std::to_string(files.size()));
    }
    std::vector<BvhFile> list;
    for (size_t i = 0; i < files.size(); ++i) {
      const std::string f = "files[" + std::to_string(i) + "]";
      const json& e = files[i];
      if (!e.is_object() || !e.contains("bvh") || !e["bvh"].is_string() || e["bvh"].empty())
        throw BadRequest(f + ".bvh: expected the text of a BVH file");
      if (e.contains("name") && !e["name"].is_string())
        throw BadRequest(f + ".name: expected a file name");
      list.push_back({clean_name(e.value("name", "clip" + std::to_string(i + 1) + ".bvh")),
                      e["bvh"].get<std::string>()});
    }
    for (size_t i = 0; i < list.size(); ++i) {
      for (size_t k = 0; k < i; ++k) {
        if (list[k].name == list[i].name)
          throw BadRequest("files[" + std::to_string(i) + "].name: \"" + list[i].name +
                           "\" is the name of files[" + std::to_string(k) +
                           "] too (keyframes name clips by name)");
      }
    }
    auto o = make_library(list);
    w->set_original(o);
    spaces.enforce(w.get());
#if defined(__GLIBC__)
    malloc_trim(0);
#endif
    res.status = 200;
    res.set_content(o->json, kJson);
  };
  svr.Post("/api/library", body_route(port, token, upload_library));

  svr.Post("/api/align", body_route(port, token,
                                    [&spaces](const httplib::Request& req, const std::string& text,
                                              httplib::Response& res) {
                                      const auto w = workspace_of(spaces, req);
                                      const json body = parse_body(text);
                                      auto original = w->original();
                                      AlignRequest r = parse_align_request(body, *original);
                                      const int frames = r.control.frames();
                                      const std::string id =
                                          w->jobs().submit(std::move(original), std::move(r));
                                      spaces.enforce(w.get());
                                      send_json(res, 202, {{"id", id}, {"frames", frames}});
                                    }));

  auto no_job = [](const std::string& id) {
    return "no job " + id +
           " in this workspace (unknown, or forgotten: each workspace keeps its last " +
           std::to_string(JobQueue::kKeepFinished) + " finished jobs)";
  };
  svr.Get(R"(/api/jobs/([^/]+))",
          guarded([&spaces, no_job](const httplib::Request& req, const std::string&,
                                    httplib::Response& res) {
            const std::string id = req.matches[1];
            const auto s = workspace_of(spaces, req)->jobs().status(id);
            if (!s) return send_error(res, 404, no_job(id));
            send_json(res, 200, status_json(*s));
          }));

  auto cancel = [&spaces, no_job](const httplib::Request& req, const std::string&,
                                  httplib::Response& res) {
    const std::string id = req.matches[1];
    const auto s = workspace_of(spaces, req)->jobs().cancel(id, "cancelled by the client");
    if (!s) return send_error(res, 404, no_job(id));
    send_json(res, 200, status_json(*s));
  };
  svr.Delete(R"(/api/jobs/([^/]+))", guarded(cancel));
  svr.Delete(R"(/api/jobs/([^/]+))", body_route(port, token, cancel));

  svr.Get(R"(/api/jobs/([^/]+)/result\.(bvh|json|glb|gltf))",
          guarded([&spaces, no_job](const httplib::Request& req, const std::string&,
                                    httplib::Response& res) {
            const std::string id = req.matches[1];
            const std::string format = req.matches[2];
            JobQueue& jobs = workspace_of(spaces, req)->jobs();
            const auto s = jobs.status(id);
            if (!s) return send_error(res, 404, no_job(id));
            const auto out = jobs.result(id);
            if (!out) {
              return send_error(res, 409,
                                "job " + id + " has no result (state " + to_string(s->state) +
                                    (s->error.empty() ? "" : ": " + s->error) + ")");
            }
            res.status = 200;
            res.set_header("X-Mamm-Final", s->state == JobState::Done ? "true" : "false");
            if (format == "json") return res.set_content(out->json, kJson);
            res.set_header("Content-Disposition",
                           "attachment; filename=\"mamm_job" + id + "." + format + "\"");
            if (format == "bvh") return res.set_content(out->bvh, kBvh);
            // glTF as `mamm align --out X.glb` writes it: the alignment's up axis, metres
            io::GltfOptions gltf;
            gltf.up = out->up;
            const bool glb = format == "glb";
            res.set_content(
                io::format_gltf(*out->motion,
                                glb ? io::GltfContainer::Glb : io::GltfContainer::Gltf, gltf),
                glb ? kGlb : kGltf);
          }));

  // Unknown paths and methods: a JSON 404 rather than httplib's empty one. Every path takes a
  // body through a content-reader route, so that body_route checks and reads it.
  auto not_found = [](const httplib::Request& req, const std::string&, httplib::Response& res) {
    send_error(res, 404, "no route " + req.method + " " + req.path);
  };
  svr.Get(R"(/api/.*)", guarded(not_found));
  svr.Delete(R"(/api/.*)", guarded(not_found));
  svr.Post(R"(.*)", body_route(port, token, not_found));
  svr.Put(R"(.*)", body_route(port, token, not_found));
  svr.Patch(R"(.*)", body_route(port, token, not_found));
  svr.Delete(R"(.*)", body_route(port, token, not_found));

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

int serve(const ServerConfig& config,
          const std::function<void(int, const std::string&)>& on_listening) {
  namespace fs = std::filesystem;
  std::shared_ptr<const Original> original;
  try {
    std::vector<BvhFile> files;
    for (const std::string& path : pipeline::expand_motion_paths(config.motion_paths))
      files.push_back({path, io::read_file(path)});
    original = make_library(files);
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

  Workspaces spaces(original, config.workspaces);
  const std::string token = config.token.empty() ? make_token() : config.token;
  httplib::Server svr;
  svr.new_task_queue = [] { return new httplib::ThreadPool(16); };
  svr.set_payload_max_length(kMaxBodyBytes);
  svr.set_keep_alive_timeout(2);
  // Headers and body go out in separate writes: without TCP_NODELAY, Nagle's algorithm holds the
  // body until the client's delayed ACK, about 40 ms on every answer (the page polls its jobs).
  svr.set_tcp_nodelay(true);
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
  int port = config.port;
  LiveStreams live(config.live);
  add_routes(svr, spaces, live, port, token);
  svr.set_pre_routing_handler([&](const httplib::Request& req, httplib::Response& res) {
    return pre_route(req, res, port, token);
  });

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
    live.close_all("closed: the studio stopped");  // ends the event channels' waits
    svr.stop();
  });
  on_listening(port, token);
  const bool ok = svr.listen_after_bind();
  // If the server ended by itself, the stopper still waits for a signal: send it one (blocked
  // in every thread, so only sigwait takes it).
  if (!signalled) kill(getpid(), SIGTERM);
  stopper.join();
  spaces.cancel_all("cancelled: the studio stopped");
  std::fprintf(stderr, "mamm-studio: stopped\n");
  return ok ? 0 : 1;
}

}  // namespace mamm::studio
