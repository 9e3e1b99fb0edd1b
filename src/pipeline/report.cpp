#include "mamm/pipeline/report.hpp"

namespace mamm::pipeline {

using nlohmann::json;

json quality_json(const align::Quality& q) {
  return {{"structure", q.structure},
          {"spread", q.spread},
          {"fidelity", q.fidelity},
          {"static", q.static_frames},
          {"jitter", q.jitter}};
}

json quality_json(const Outcome& o, bool foot_locked) {
  json j = quality_json(o.quality);
  const motion::PhysicalQuality& p = o.physical;
  j["pops"] = p.pops;
  j["flips"] = p.flips;
  j["largest_turn_degrees"] = p.largest_turn_degrees;
  j["height_outside"] = {{"root", p.root_height_outside}, {"lowest", p.lowest_height_outside}};
  j["foot_skate"] = {
      {"output", p.foot_skate}, {"original", p.original_foot_skate}, {"ratio", p.foot_skate_ratio}};
  j["contact_share"] = {{"output", p.contact_share}, {"original", p.original_contact_share}};
  j["blend_worst_degrees"] = o.blend.worst_blend_degrees;
  j["foot_lock"] = foot_locked;
  j["speed_limited_frames"] = o.limited_frames;
  return j;
}

json terms_json(const ot::FsugwTerms& t) {
  return {
      {"gw", t.gw}, {"w", t.w}, {"kl", t.kl}, {"entropy", t.entropy}, {"objective", t.objective}};
}

json report_json(const PreparedOriginal& original, const PreparedControl& control,
                 const RunOptions& options, const align::Constraints& constraints,
                 const Outcome& outcome) {
  const align::AlignResult& r = outcome.result;
  json j;
  j["mamm_version"] = MAMM_VERSION;
  j["status"] = align::to_string(r.status);
  j["message"] = r.message;
  j["inputs"] = {{"motion", original.name},           {"motion_frames", original.source_frames},
                 {"motion_fps", original.source_fps}, {"leading_frames_dropped", original.trimmed},
                 {"frames_used", original.frames()},  {"control", control.name},
                 {"control_type", control.y.kind},    {"control_frames", control.frames()},
                 {"control_dims", control.y.dims()},  {"labels", control.y.labels}};
  j["options"] = options_json(options);
  j["keyframes"] = {{"soft", constraints.soft.size()},
                    {"hard", constraints.hard.size()},
                    {"negative", constraints.negative.size()}};
  json stages = json::array();
  for (const align::StageReport& s : r.stages) {
    stages.push_back({{"frames_x", s.frames_x},
                      {"frames_y", s.frames_y},
                      {"patches_x", s.patches_x},
                      {"patches_y", s.patches_y},
                      {"seconds", s.seconds},
                      {"solves", s.solves},
                      {"gw_evaluations", s.gw_evaluations},
                      {"losses", terms_json(s.terms)}});
  }
  j["stages"] = stages;
  j["seconds"] = r.seconds;
  j["gw_evaluations"] = r.gw_evaluations;
  j["warm_started"] = r.warm_started;
  // The schedule that ran (the fast one may have switched to library by itself) and, under the
  // library schedule, what it selected.
  j["schedule"] = outcome.library.used ? "library" : align::to_string(options.align.schedule);
  if (outcome.library.used) {
    const LibraryScheduleReport& l = outcome.library;
    j["library_schedule"] = {{"automatic", l.automatic},   {"library_frames", l.library_frames},
                             {"frames", l.frames},         {"segments", l.segments},
                             {"candidates", l.candidates}, {"clusters", l.clusters},
                             {"seconds", l.seconds},       {"note", l.note}};
  }
  j["quality"] = quality_json(outcome, options.foot_lock && original.feet.found());
  const motion::UpAxis& up = original.layout.up;
  j["inputs"]["up"] = std::string(up.positive ? "" : "-") + static_cast<char>('x' + up.axis);
  j["inputs"]["feet"] = {{"found", original.feet.found()},
                         {"how", original.feet.how},
                         {"legs", original.feet.legs.size()}};
  j["output"] = {{"frames", outcome.output.frames()}, {"fps", options.fps}};
  json clips = json::array();
  for (const OriginalClip& c : original.clips) {
    clips.push_back({{"motion", c.name},
                     {"first_frame", c.first},
                     {"frames_used", c.frames},
                     {"motion_frames", c.source_frames},
                     {"motion_fps", c.source_fps},
                     {"leading_frames_dropped", c.trimmed}});
  }
  j["inputs"]["clips"] = clips;
  if (r.ok()) {
    const Provenance& p = outcome.provenance;
    j["provenance"] = {
        {"clip", p.clip}, {"frame", p.frame}, {"weight", p.weight}, {"share", p.share}};
  }
  return j;
}

}  // namespace mamm::pipeline
