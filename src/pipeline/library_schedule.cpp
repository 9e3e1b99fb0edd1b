#include "mamm/pipeline/library_schedule.hpp"

#include <cmath>
#include <stdexcept>

#include "mamm/pipeline/format_number.hpp"
#include "mamm/pipeline/run_alignment.hpp"
#include "run_dense.hpp"

namespace mamm::pipeline {

align::Schedule effective_schedule(const RunOptions& options, int frames) {
  const align::Schedule s = options.align.schedule;
  return s == align::Schedule::Fast && frames > kLibraryAutoFrames ? align::Schedule::Library : s;
}

align::SelectOptions select_options(const RunOptions& options) {
  align::SelectOptions s;
  s.budget = options.align.library_budget;
  s.threads = options.align.thread_count();
  return s;
}

PreparedOriginal sub_original(const PreparedOriginal& original,
                              const std::vector<align::Segment>& segments) {
  PreparedOriginal sub;
  sub.name = original.name;
  sub.source_frames = original.source_frames;
  sub.source_fps = original.source_fps;
  sub.trimmed = original.trimmed;
  sub.trimmed_outliers = original.trimmed_outliers;
  sub.layout = original.layout;
  sub.feet = original.feet;
  sub.floor = original.floor;
  sub.swing = original.swing;
  int total = 0;
  for (const align::Segment& s : segments) total += s.frames;
  const motion::Motion& m = original.motion;
  const int joints = m.joints();
  sub.motion.skeleton = m.skeleton;
  sub.motion.fps = m.fps;
  sub.motion.translations.resize(total, m.translations.cols());
  sub.motion.rotations.resize(static_cast<size_t>(total) * joints);
  sub.X.resize(total, original.X.cols());
  const bool contacts = original.contacts.rows() == original.frames();
  if (contacts) sub.contacts.resize(total, original.contacts.cols());
  int at = 0;
  for (const align::Segment& s : segments) {
    if (s.first < 0 || s.frames < 1 || s.first + s.frames > original.frames())
      throw std::invalid_argument("sub_original: a segment lies outside the original");
    const int c = original.clip_of(s.first);
    const OriginalClip& clip = original.clips[static_cast<size_t>(c)];
    if (s.first + s.frames > clip.first + clip.frames)
      throw std::invalid_argument("sub_original: a segment spans two clips");
    sub.X.middleRows(at, s.frames) = original.X.middleRows(s.first, s.frames);
    sub.motion.translations.middleRows(at, s.frames) = m.translations.middleRows(s.first, s.frames);
    std::copy(m.rotations.begin() + static_cast<std::ptrdiff_t>(s.first) * joints,
              m.rotations.begin() + static_cast<std::ptrdiff_t>(s.first + s.frames) * joints,
              sub.motion.rotations.begin() + static_cast<std::ptrdiff_t>(at) * joints);
    if (contacts)
      sub.contacts.middleRows(at, s.frames) = original.contacts.middleRows(s.first, s.frames);
    OriginalClip part = clip;
    const int offset = s.first - clip.first;
    part.name =
        clip.name + " frames " + std::to_string(offset) + "-" + std::to_string(offset + s.frames);
    part.first = at;
    part.frames = s.frames;
    part.trimmed = clip.trimmed + offset;
    sub.clips.push_back(part);
    at += s.frames;
  }
  return sub;
}

align::Constraints constraints_on(const align::Constraints& constraints,
                                  const align::Selection& selection) {
  std::vector<int> first;  // each segment's first frame in the sub-library
  int at = 0;
  for (const align::Segment& s : selection.segments) {
    first.push_back(at);
    at += s.frames;
  }
  auto moved = [&](int f, const std::string& what) {
    const int s = selection.segment_of(f);
    if (s < 0) {
      throw std::invalid_argument(what + ": frame " + std::to_string(f) +
                                  " is not in the library schedule's selection");
    }
    return first[static_cast<size_t>(s)] + f - selection.segments[static_cast<size_t>(s)].first;
  };
  align::Constraints out;
  out.soft = constraints.soft;
  out.hard = constraints.hard;
  for (size_t i = 0; i < out.hard.size(); ++i)
    out.hard[i].frame = moved(out.hard[i].frame, "hard keyframe " + std::to_string(i + 1));
  for (size_t i = 0; i < out.soft.size(); ++i)
    out.soft[i].frame = moved(out.soft[i].frame, "soft keyframe " + std::to_string(i + 1));
  return out;
}

Outcome run_library_schedule(const PreparedOriginal& original, const PreparedControl& control,
                             const RunOptions& options, const align::Constraints& constraints,
                             const align::ProgressCallback& progress, bool warm_asked) {
  Outcome o;
  const int patch = options.align.patch;
  if (std::string m = check_constraints(constraints, original, control, patch); !m.empty()) {
    o.result.status = align::AlignStatus::InvalidInput;
    o.result.message = "keyframes: " + m;
    return o;
  }
  align::Constraints cons = constraints;
  cons.clips = original.clip_frames();
  align::Selection sel;
  align::Constraints sub_cons;
  align::SelectOptions so = select_options(options);
  if (progress) {
    // The selection is the alignment's first 0 %: asked between its passes, as align() asks after
    // every solve, so that Ctrl-C, the studio's cancel and a Python callback stop it too.
    align::Progress at;
    at.stages = options.align.stages;
    at.round = -1;
    at.rounds = options.align.rounds;
    so.keep_going = [&progress, at] { return progress(at); };
  }
  try {
    sel = align::select_library(original.X, control.y.values, options.align, cons, so);
    sub_cons = constraints_on(constraints, sel);
  } catch (const align::SelectionCancelled&) {
    o.result.status = align::AlignStatus::Cancelled;
    o.result.message = "cancelled during the library selection";
    return o;
  } catch (const std::invalid_argument& e) {
    o.result.status = align::AlignStatus::InvalidInput;
    o.result.message = std::string("library schedule: ") + e.what();
    return o;
  }
  const PreparedOriginal sub = sub_original(original, sel.segments);
  RunOptions dense = options;
  dense.align.schedule = align::Schedule::Fast;
  o = run_dense_alignment(sub, control, dense, sub_cons, progress, nullptr, nullptr);
  if (warm_asked) {
    o.result.warm_message =
        "full alignment: the library schedule selects afresh each run (no warm start)";
  }

  LibraryScheduleReport& r = o.library;
  r.used = true;
  r.automatic = options.align.schedule == align::Schedule::Fast;
  r.library_frames = original.frames();
  r.frames = sel.frames;
  r.segments = static_cast<int>(sel.segments.size());
  r.candidates = sel.candidates;
  r.clusters = sel.clusters;
  r.seconds = sel.seconds;
  for (const align::Segment& s : sel.segments) {
    for (int f = s.first; f < s.first + s.frames; ++f) r.frame_of.push_back(f);
  }
  r.note =
      std::string("library schedule") +
      (r.automatic ? " (the fast schedule switches to it above " +
                         std::to_string(kLibraryAutoFrames) + " frames)"
                   : "") +
      ": kept " + std::to_string(r.frames) + " of " + std::to_string(r.library_frames) +
      " frames in " + std::to_string(r.segments) + " segments" +
      (r.candidates > 0 ? ", chosen through " + std::to_string(r.clusters) +
                              " representatives of " + std::to_string(r.candidates) + " patches"
                        : " (every usable frame fits the budget)") +
      ", in " + format_number(std::round(r.seconds * 10.0) / 10.0) + " s";
  if (!o.ok()) return o;

  // Provenance over the real clips: the segments of one clip (adjacent in the sub-library) form one
  // group, so a frame's clip and its share add over all that clip's segments.
  std::vector<int> group_first, group_clip;
  for (size_t s = 0; s < sel.segments.size(); ++s) {
    const int c = original.clip_of(sel.segments[s].first);
    if (group_clip.empty() || group_clip.back() != c) {
      group_first.push_back(sub.clips[s].first);
      group_clip.push_back(c);
    }
  }
  const Provenance g = provenance(o.result.plan, group_first, sub.frames(), control.frames(), patch,
                                  options.align.loop);
  Provenance p;
  const size_t fy = g.clip.size();
  p.clip.resize(fy);
  p.frame.resize(fy);
  p.weight = g.weight;
  p.share.assign(original.clips.size(), 0.0);
  for (size_t f = 0; f < fy; ++f) {
    const int grp = g.clip[f];
    const int c = group_clip[static_cast<size_t>(grp)];
    const int at = group_first[static_cast<size_t>(grp)] + g.frame[f];  // frame of the sub-library
    const int s = sub.clip_of(at);
    const int x =
        sel.segments[static_cast<size_t>(s)].first + at - sub.clips[static_cast<size_t>(s)].first;
    p.clip[f] = c;
    p.frame[f] = x - original.clips[static_cast<size_t>(c)].first;
  }
  for (size_t grp = 0; grp < group_clip.size(); ++grp)
    p.share[static_cast<size_t>(group_clip[grp])] += g.share[grp];
  o.provenance = std::move(p);
  return o;
}

}  // namespace mamm::pipeline
