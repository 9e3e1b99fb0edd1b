#include "studio_core.hpp"

#include <algorithm>
#include <cmath>

#include "mamm/io/error.hpp"
#include "mamm/io/read_bvh.hpp"
#include "mamm/io/write_bvh.hpp"
#include "mamm/motion/forward_kinematics.hpp"
#include "mamm/patch/patches.hpp"
#include "mamm/pipeline/preview.hpp"
#include "mamm/pipeline/report.hpp"
#include "mamm/pipeline/run_alignment.hpp"
#include "mamm/pipeline/suggest_keyframes.hpp"

namespace mamm::studio {
namespace {

using nlohmann::json;

double round4(double v) { return std::round(v * 1e4) / 1e4; }

// Fills o.json (GET /api/motion) and o.quality_ref from o.prepared.
void finish_original(Original& o, const std::string& name, const std::vector<std::string>& warnings,
                     const pipeline::RunOptions& options);

// The feet for the page's ground contacts: {"joints": contact joint indices (motion::Feet's
// contact_joints, ankles and toes in leg order), "sides": "left"/"right" per joint (the leg's side,
// from its names, "leg N" when they do not say), "frames": per frame one 0/1 per joint (1 where
// `contacts`, #frames by #joints, is at least 0.5)}. Empty lists when no feet were found.
json feet_json(const motion::Feet& feet, const Eigen::MatrixXd& contacts) {
  json joints = json::array(), sides = json::array(), frames = json::array();
  for (const motion::Leg& leg : feet.legs) {
    for (const int j : {leg.ankle, leg.toe}) {
      if (j < 0) continue;
      joints.push_back(j);
      sides.push_back(leg.side);
    }
  }
  if (static_cast<Eigen::Index>(joints.size()) == contacts.cols()) {
    for (Eigen::Index f = 0; f < contacts.rows(); ++f) {
      json row = json::array();
      for (Eigen::Index c = 0; c < contacts.cols(); ++c)
        row.push_back(contacts(f, c) >= 0.5 ? 1 : 0);
      frames.push_back(std::move(row));
    }
  }
  return {{"joints", joints}, {"sides", sides}, {"frames", frames}};
}

}  // namespace

// ---- the original -------------------------------------------------------------------------------

json positions_json(const motion::Motion& m) {
  const Eigen::MatrixXd P = motion::forward_kinematics(m);
  const Eigen::MatrixXd E = motion::end_site_positions(m);
  json names = json::array(), parents = json::array(), end_parents = json::array();
  for (int j = 0; j < m.joints(); ++j) {
    names.push_back(m.skeleton.joints[j].name);
    parents.push_back(m.skeleton.joints[j].parent);
    if (m.skeleton.joints[j].end_site) end_parents.push_back(j);
  }
  json frames = json::array();
  for (int f = 0; f < m.frames(); ++f) {
    std::vector<double> row;
    row.reserve(static_cast<size_t>(P.cols() + E.cols()));
    for (Eigen::Index c = 0; c < P.cols(); ++c) row.push_back(round4(P(f, c)));
    for (Eigen::Index c = 0; c < E.cols(); ++c) row.push_back(round4(E(f, c)));
    frames.push_back(std::move(row));
  }
  return {{"fps", m.fps},
          {"frame_count", m.frames()},
          {"joints", {{"names", names}, {"parents", parents}}},
          {"end_sites", {{"parents", end_parents}}},
          {"extent", m.skeleton.rest_extent()},
          {"frames", std::move(frames)}};
}

std::shared_ptr<const Original> make_original(const std::string& bvh_text,
                                              const std::string& name) {
  auto o = std::make_shared<Original>();
  std::vector<std::string> warnings;  // e.g. frame lines past the Frames: count (read as three.js)
  const motion::Motion src = io::parse_bvh(bvh_text, name, {}, &warnings);
  if (src.frames() < 2)
    throw io::IoError(
        name, 0, "has " + std::to_string(src.frames()) + " frame(s); the studio needs a motion");
  pipeline::RunOptions options;
  options.fps = kFps;
  o->prepared = pipeline::prepare_original(src, options, name);
  finish_original(*o, name, warnings, options);
  return o;
}

std::shared_ptr<const Original> make_library(const std::vector<BvhFile>& files) {
  if (files.empty()) throw BadRequest("files: expected at least one BVH file");
  if (files.size() == 1) return make_original(files[0].text, files[0].name);
  std::vector<motion::Motion> sources;
  std::vector<std::string> names, warnings;
  for (const BvhFile& f : files) {
    std::vector<std::string> w;
    sources.push_back(io::parse_bvh(f.text, f.name, {}, &w));
    if (sources.back().frames() < 2)
      throw io::IoError(f.name, 0,
                        "has " + std::to_string(sources.back().frames()) +
                            " frame(s); the studio needs a motion");
    for (const std::string& m : w) warnings.push_back(f.name + ": " + m);
    names.push_back(f.name);
  }
  auto o = std::make_shared<Original>();
  pipeline::RunOptions options;
  options.fps = kFps;
  o->prepared = pipeline::prepare_library(sources, names, options);
  finish_original(
      *o, "library of " + std::to_string(files.size()) + " clips (" + files[0].name + ", ...)",
      warnings, options);
  return o;
}

namespace {

void finish_original(Original& original, const std::string& name,
                     const std::vector<std::string>& warnings,
                     const pipeline::RunOptions& options) {
  Original* o = &original;
  const pipeline::PreparedOriginal& p = o->prepared;
  json j = positions_json(p.motion);
  j["name"] = name;
  j["warnings"] = warnings;
  // The clips in X's order (one for a single file): a library's frames are theirs end to end.
  json clips = json::array();
  for (const pipeline::OriginalClip& c : p.clips) {
    clips.push_back(
        {{"name", c.name},
         {"first", c.first},
         {"frames", c.frames},
         {"source", {{"frames", c.source_frames}, {"fps", c.source_fps}, {"trimmed", c.trimmed}}}});
  }
  j["clips"] = std::move(clips);
  j["source"] = {{"frames", p.source_frames}, {"fps", p.source_fps}, {"trimmed", p.trimmed}};
  j["floor"] = p.floor;  // along the up axis: the clip's lowest foot height (2nd percentile)
  j["feet"] = feet_json(p.feet, p.contacts);  // planted feet per frame (motion::detect_contacts)
  j["up"] =
      std::string(p.layout.up.positive ? "" : "-") + static_cast<char>('x' + p.layout.up.axis);
  o->json = j.dump();
  o->quality_ref = align::quality_reference(p.X, options.align.patch, options.align.thread_count());
}

}  // namespace

size_t Original::bytes() const {
  return json.size() + bytes_of(prepared.X) + bytes_of(prepared.motion) +
         bytes_of(prepared.contacts) + bytes_of(quality_ref.X);
}

// ---- one alignment ------------------------------------------------------------------------------

bool run_alignment(const Original& orig, const AlignRequest& req, bool final,
                   const align::ProgressCallback& progress, AlignOutput& out,
                   const align::WarmStart* warm) {
  const pipeline::PreparedOriginal& po = orig.prepared;
  const Eigen::MatrixXd& Y = req.control.y.values;
  const int fy = static_cast<int>(Y.rows());
  const int fx = po.frames();
  const align::AlignOptions& options = final ? req.options.align : req.preview;
  // The full run is the CLI's (pipeline::run_alignment); a preview aligns shorter sequences.
  pipeline::Preview preview;
  pipeline::Outcome full;
  if (final) {
    full = pipeline::run_alignment(po, req.control, req.options, req.constraints, progress, warm,
                                   &orig.quality_ref);
  } else {
    preview = pipeline::run_preview(po, req.control, options, req.constraints, progress);
  }
  const pipeline::Outcome& outcome = final ? full : preview.outcome;
  const align::AlignResult& r = outcome.result;
  if (r.status == align::AlignStatus::Cancelled) return false;
  if (!r.ok())
    throw std::runtime_error(std::string("alignment failed (") + align::to_string(r.status) +
                             "): " + r.message);
  const bool scaled = !final && preview.scaled;
  // Under the library schedule the plan's columns are the selected sub-library's patches: its
  // frames map back to the library's through frame_of (empty otherwise).
  const std::vector<int>& sub_frames = outcome.library.frame_of;
  auto library_frame = [&](int g) { return sub_frames.empty() ? g : sub_frames[g]; };
  const int gx =
      final ? (sub_frames.empty() ? fx : static_cast<int>(sub_frames.size())) : preview.frames_x;
  const int gy = final ? fy : preview.frames_y;
  const motion::Motion& m = outcome.output;
  out.bvh = io::format_bvh(m);
  out.motion = std::make_shared<const motion::Motion>(m);
  out.up = po.layout.up;
  out.frames = m.frames();
  out.seconds = r.seconds;
  out.warm_started = r.warm_started;
  if (final) {
    out.plan = r.plan;
    out.control = Y;
  }

  json j = positions_json(m);
  j["final"] = final;
  j["floor"] = po.floor;
  j["control"] = {{"type", req.control_type}, {"frames", fy}, {"dims", req.control.y.dims()}};
  j["align_seconds"] = r.seconds;
  j["stages"] = r.stages.size();
  j["warm_started"] = r.warm_started;
  // Per output frame: the original frame its plan row weighs most.
  const patch::PatchSpec sy{options.patch, options.loop};
  const int gpy = static_cast<int>(r.plan.rows());
  json matches = json::array();
  for (int f = 0; f < fy; ++f) {
    const int g = scaled ? pipeline::map_frame(f, fy, gy) : f;
    const int row = std::clamp(sy.patch_at(g, gy), 0, std::max(gpy - 1, 0));
    Eigen::Index best = 0;
    if (gpy > 0) r.plan.row(row).maxCoeff(&best);
    const int frame = std::clamp(static_cast<int>(best) + options.patch / 2, 0, gx - 1);
    matches.push_back(scaled ? pipeline::map_frame(frame, gx, fx) : library_frame(frame));
  }
  // The output's planted feet: the full run's plan-weighted vote (pipeline::Outcome::contacts);
  // a preview has none, so each output frame takes its matched original frame's.
  if (outcome.contacts.rows() == m.frames()) {
    j["feet"] = feet_json(po.feet, outcome.contacts);
  } else {
    Eigen::MatrixXd c(m.frames(), po.contacts.cols());
    for (int f = 0; f < m.frames() && po.contacts.rows() == fx; ++f)
      c.row(f) = po.contacts.row(matches[static_cast<size_t>(std::min(f, fy - 1))].get<int>());
    j["feet"] = feet_json(po.feet, po.contacts.rows() == fx ? c : Eigen::MatrixXd());
  }
  j["matches"] = std::move(matches);
  json sugg = json::array();
  for (const pipeline::Suggestion& s : pipeline::suggest_keyframes(r.plan, gy, gx, options)) {
    const int cf = scaled ? pipeline::map_frame(s.output_frame, gy, fy) : s.output_frame;
    const int of =
        scaled ? pipeline::map_frame(s.original_frame, gx, fx) : library_frame(s.original_frame);
    json e = {{"output_frame", cf},
              {"output_time", cf / kFps},
              {"original_frame", of},
              {"original_time", (of + po.trimmed) / kFps},
              {"entropy", s.entropy}};
    if (req.control_type == "sketch" && req.control.y.offset.size() == 2) {
      const Eigen::RowVectorXd p = Y.row(cf) / req.control.y.scale + req.control.y.offset;
      e["point"] = {round4(p[0]), round4(p[1])};
    }
    sugg.push_back(std::move(e));
  }
  j["suggestions"] = std::move(sugg);
  if (final)
    j["quality"] = pipeline::quality_json(outcome, req.options.foot_lock && po.feet.found());
  // A library's provenance (pipeline::Provenance): per output frame the clip and the frame of it
  // that the frame draws most from, and that clip's weight; per clip its share of the output.
  const pipeline::Provenance& pv = outcome.provenance;
  if (po.library() && static_cast<int>(pv.clip.size()) == m.frames()) {
    json weight = json::array(), share = json::array();
    for (const double w : pv.weight) weight.push_back(std::round(w * 1e3) / 1e3);
    for (const double w : pv.share) share.push_back(std::round(w * 1e4) / 1e4);
    j["provenance"] = {
        {"clip", pv.clip}, {"frame", pv.frame}, {"weight", weight}, {"share", share}};
  }
  out.json = j.dump();
  return true;
}

}  // namespace mamm::studio
