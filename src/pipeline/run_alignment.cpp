#include "mamm/pipeline/run_alignment.hpp"

#include <algorithm>
#include <future>
#include <numeric>
#include <vector>

#include "mamm/motion/features.hpp"
#include "mamm/motion/foot_lock.hpp"
#include "mamm/motion/pose_speed.hpp"
#include "mamm/patch/patches.hpp"
#include "mamm/pipeline/library_schedule.hpp"
#include "run_dense.hpp"

namespace mamm::pipeline {

std::string check_constraints(const align::Constraints& c, const PreparedOriginal& original,
                              const PreparedControl& control, int patch) {
  const int fx = original.frames();
  if (std::string m = c.validate(fx, control.frames(), control.y.dims()); !m.empty()) return m;
  if (c.negative.empty()) return {};
  // Negative ranges must leave a few whole patches of the original usable.
  std::vector<char> banned(static_cast<size_t>(fx), 0);
  for (const align::NegativeKeyframe& n : c.negative) {
    std::fill(banned.begin() + std::clamp(n.first, 0, fx),
              banned.begin() + std::clamp(n.last + 1, 0, fx), 1);
  }
  int run = 0, best = 0;
  for (const char b : banned) best = std::max(best, run = b ? 0 : run + 1);
  if (best < patch + 2) {
    return "the negative ranges leave no " + std::to_string(patch + 2) +
           " consecutive original frames to use (the longest run is " + std::to_string(best) + ")";
  }
  return {};
}

Eigen::MatrixXd vote_contacts(const Eigen::MatrixXd& plan, const Eigen::MatrixXd& c, int frames_y,
                              int patch, bool loop) {
  const int fx = static_cast<int>(c.rows());
  const int k = static_cast<int>(c.cols());
  const patch::PatchSpec sy{patch, loop}, sx{patch, false};
  Eigen::MatrixXd sum = Eigen::MatrixXd::Zero(frames_y, k);
  Eigen::VectorXd covered = Eigen::VectorXd::Zero(frames_y);
  const int rows = std::min(static_cast<int>(plan.rows()), sy.count(frames_y));
  const int cols = std::min(static_cast<int>(plan.cols()), sx.count(fx));
  Eigen::MatrixXd blended(patch, k);  // the plan-weighted contacts of one output patch, per offset
  for (int i = 0; i < rows; ++i) {
    const double total = plan.row(i).head(cols).sum();
    if (!(total > 0.0)) continue;
    blended.setZero();
    for (int j = 0; j < cols; ++j) {
      const double w = plan(i, j) / total;
      if (w < 1e-9) continue;
      blended += w * c.middleRows(j, patch);  // original patch j: frames j..j+patch-1
    }
    for (int t = 0; t < patch; ++t) {
      const int f = sy.frame(i, t, frames_y);
      if (f < 0 || f >= frames_y) continue;
      sum.row(f) += blended.row(t);
      covered[f] += 1.0;
    }
  }
  for (int f = 0; f < frames_y; ++f) {
    if (covered[f] > 0) sum.row(f) /= covered[f];
  }
  return sum.cwiseMax(0.0).cwiseMin(1.0);
}

Provenance provenance(const Eigen::MatrixXd& plan, const std::vector<int>& clip_first, int frames_x,
                      int frames_y, int patch, bool loop) {
  const patch::PatchSpec sy{patch, loop}, sx{patch, false};
  const int rows = std::min(static_cast<int>(plan.rows()), sy.count(frames_y));
  const int cols = std::min(static_cast<int>(plan.cols()), sx.count(frames_x));
  const int clips = std::max<int>(1, static_cast<int>(clip_first.size()));
  auto clip_of = [&](int j) {
    const auto it = std::upper_bound(clip_first.begin(), clip_first.end(), j);
    return std::max(0, static_cast<int>(it - clip_first.begin()) - 1);
  };
  // The (output patch, offset) pairs covering each output frame.
  std::vector<std::vector<std::pair<int, int>>> covering(static_cast<size_t>(frames_y));
  for (int i = 0; i < rows; ++i) {
    for (int t = 0; t < patch; ++t) {
      const int f = sy.frame(i, t, frames_y);
      if (f >= 0 && f < frames_y) covering[static_cast<size_t>(f)].emplace_back(i, t);
    }
  }
  Eigen::VectorXd total = plan.topLeftCorner(rows, cols).rowwise().sum();
  // A hard keyframe's fixed row is one-hot (ALGORITHM.md §5), and its patch's output frames are
  // the original's frames there exactly (the blend overwrites them): those frames draw all their
  // weight from them, whatever the rows around them blend. -1: a free row.
  std::vector<int> fixed_column(static_cast<size_t>(rows), -1);
  for (int i = 0; i < rows; ++i) {
    int nonzero = 0, at = -1;
    for (int j = 0; j < cols && nonzero < 2; ++j) {
      if (plan(i, j) != 0.0) {
        ++nonzero;
        at = j;
      }
    }
    if (nonzero == 1) fixed_column[static_cast<size_t>(i)] = at;
  }
  Provenance p;
  p.clip.assign(static_cast<size_t>(frames_y), 0);
  p.frame.assign(static_cast<size_t>(frames_y), 0);
  p.weight.assign(static_cast<size_t>(frames_y), 0.0);
  p.share.assign(static_cast<size_t>(clips), 0.0);
  Eigen::VectorXd w = Eigen::VectorXd::Zero(frames_x);  // weight of each original frame
  Eigen::VectorXd per_clip(clips);
  for (int f = 0; f < frames_y; ++f) {
    w.setZero();
    int n = 0;
    bool pinned = false;
    for (const auto& [i, t] : covering[static_cast<size_t>(f)]) {
      if (const int j = fixed_column[static_cast<size_t>(i)]; j >= 0) {  // a pinned frame
        w[j + t] = 1.0;
        n = 1;
        pinned = true;
        break;
      }
    }
    for (const auto& [i, t] : covering[static_cast<size_t>(f)]) {
      if (pinned || !(total[i] > 0.0)) continue;  // a pinned frame draws from its one frame
      ++n;
      for (int j = 0; j < cols; ++j) {
        const double v = plan(i, j) / total[i];
        if (v > 0.0) w[j + t] += v;
      }
    }
    if (n == 0) continue;
    w /= n;
    per_clip.setZero();
    for (int j = 0; j < frames_x; ++j) per_clip[clip_of(j)] += w[j];
    Eigen::Index c = 0;
    per_clip.maxCoeff(&c);
    const int first = clip_first.empty() ? 0 : clip_first[static_cast<size_t>(c)];
    const int end = c + 1 < clips ? clip_first[static_cast<size_t>(c) + 1] : frames_x;
    Eigen::Index best = 0;
    w.segment(first, end - first).maxCoeff(&best);
    p.clip[static_cast<size_t>(f)] = static_cast<int>(c);
    p.frame[static_cast<size_t>(f)] = static_cast<int>(best);
    p.weight[static_cast<size_t>(f)] = per_clip[c];
    for (int k = 0; k < clips; ++k) p.share[static_cast<size_t>(k)] += per_clip[k];
  }
  const double sum = std::accumulate(p.share.begin(), p.share.end(), 0.0);
  for (double& s : p.share) s = sum > 0.0 ? s / sum : 0.0;
  return p;
}

Outcome run_alignment(const PreparedOriginal& original, const PreparedControl& control,
                      const RunOptions& options, const align::Constraints& constraints,
                      const align::ProgressCallback& progress, const align::WarmStart* warm,
                      const align::QualityReference* quality_ref) {
  if (effective_schedule(options, original.frames()) == align::Schedule::Library)
    return run_library_schedule(original, control, options, constraints, progress, warm != nullptr);
  return run_dense_alignment(original, control, options, constraints, progress, warm, quality_ref);
}

namespace {
// Output frames x original frames up to which the report's figures run beside the decoding and
// the foot lock (run_dense_alignment).
constexpr double kQualityBesideFrames = 400.0 * 400.0;
}  // namespace

Outcome run_dense_alignment(const PreparedOriginal& original, const PreparedControl& control,
                            const RunOptions& options, const align::Constraints& constraints,
                            const align::ProgressCallback& progress, const align::WarmStart* warm,
                            const align::QualityReference* quality_ref) {
  Outcome o;
  if (std::string m = check_constraints(constraints, original, control, options.align.patch);
      !m.empty()) {
    o.result.status = align::AlignStatus::InvalidInput;
    o.result.message = "keyframes: " + m;
    return o;
  }
  const Eigen::MatrixXd& Y = control.y.values;
  align::Constraints cons = constraints;
  cons.clips = original.clip_frames();  // empty for a single clip
  o.result = warm != nullptr ? align::realign(original.X, Y, *warm, options.align, cons, progress)
                             : align::align(original.X, Y, options.align, cons, progress);
  if (!o.result.ok()) return o;
  const int threads = options.align.thread_count();  // the figures are the same for any count
  auto report_quality = [&](int t) {
    return quality_ref != nullptr && quality_ref->patch == options.align.patch
               ? align::quality(*quality_ref, o.result.output, Y, options.align.loop, t,
                                &o.result.output_weights)
               : align::quality(align::quality_reference(original.X, options.align.patch, t),
                                o.result.output, Y, options.align.loop, t,
                                &o.result.output_weights);
  };
  // The report's figures read only the aligned features. For a small alignment they run on a
  // thread of their own beside the decoding and the foot lock (mostly one-threaded steps that
  // leave a core idle); a large one's figures take longer than those steps and run after them on
  // every thread.
  const bool beside = threads > 1 && static_cast<double>(o.result.output.rows()) *
                                             static_cast<double>(original.frames()) <=
                                         kQualityBesideFrames;
  std::future<align::Quality> quality_job;
  if (beside) quality_job = std::async(std::launch::async, report_quality, 1);
  std::vector<int> clip_first;
  for (const OriginalClip& c : original.clips) clip_first.push_back(c.first);
  o.provenance = provenance(o.result.plan, clip_first, original.frames(), control.frames(),
                            options.align.patch, options.align.loop);
  o.output = motion::decode(o.result.output, original.layout, original.motion, &o.blend,
                            options.align.thread_count());
  const motion::UpAxis& up = original.layout.up;
  // The pose speed limit before the foot lock, which then plants the feet of the limited poses.
  if (options.speed_limit > 0.0) {
    motion::PoseSpeedResult limited = motion::limit_pose_speed(
        o.output, options.speed_limit * original.largest_step, up, options.align.loop);
    o.output = std::move(limited.motion);
    o.limited_frames = limited.limited_frames;
  }
  if (original.feet.found() && original.contacts.rows() == original.frames()) {
    o.contacts = vote_contacts(o.result.plan, original.contacts, control.frames(),
                               options.align.patch, options.align.loop);
    if (options.foot_lock) {
      motion::FootLockOptions fl;
      fl.loop = options.align.loop;
      fl.swing = original.swing;
      fl.carry_root = options.carry_root;
      fl.glide = options.plant_glides;
      // Hard keyframes win: their patches keep the original's pose exactly, so no lock (nor the
      // fade after one) reaches into them.
      Eigen::MatrixXd lock = o.contacts;
      const int half = options.align.patch / 2, fy = control.frames();
      for (const align::HardKeyframe& h : constraints.hard) {
        for (int f = h.control_frame - half - fl.blend_frames; f <= h.control_frame + half; ++f) {
          const int g = options.align.loop ? ((f % fy) + fy) % fy : f;
          if (g >= 0 && g < fy) lock.row(g).setZero();
        }
      }
      o.output = motion::foot_lock(o.output, original.feet, lock, up, fl);
    }
  }
  o.physical = motion::physical_quality(o.output, original.motion, original.feet, up,
                                        options.align.loop, clip_first);
  o.quality = beside ? quality_job.get() : report_quality(threads);
  return o;
}

}  // namespace mamm::pipeline
