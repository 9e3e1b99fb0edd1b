#include "mamm/motion/foot_lock.hpp"

#include <Eigen/Geometry>
#include <algorithm>
#include <cmath>
#include <limits>
#include <stdexcept>
#include <string>
#include <vector>

#include "mamm/motion/forward_kinematics.hpp"
#include "mamm/motion/physical_quality.hpp"

namespace mamm::motion {

namespace {

using Eigen::Matrix3d;
using Eigen::Quaterniond;
using Eigen::Vector3d;

/// Over how many frames next to a contact the swing clearance's lift is faded (smoothstep: half
/// the lift in the first frame off the floor, all of it in the second; the same before a landing).
/// A foot leaves the floor at once and comes down onto it; fading the lift over the blend-out's 5
/// frames had left a blend's toes sliding along the floor at up to 2 skeleton heights per second
/// in the frames beside each contact, the larger part of the foot skate that was left
/// (bench_clean_motion: outputs within 1.2x the original's skate 508 -> 563 of 600 on the default
/// schedule, 430 -> 542 at --quick; at --quick 3 frames gave 510, 1 frame, a step, 556; fading in
/// after lift-off over 2 and out before landing over 5 frames, 503; no case gained pops).
constexpr double kSwingFadeFrames = 2.0;

Vector3d at(const Eigen::MatrixXd& fk, int f, int j) {
  return fk.block<1, 3>(f, 3 * j).transpose();
}

/// `v` without its component along the unit vector `up`.
Vector3d ground(const Vector3d& v, const Vector3d& up) { return v - v.dot(up) * up; }

/// Global rotation of every joint of frame f (G_j = G_parent R_j).
void global_rotations(const Motion& m, int f, std::vector<Quaterniond>& g) {
  const int nj = m.joints();
  g.resize(static_cast<size_t>(nj));
  for (int j = 0; j < nj; ++j) {
    const int p = m.skeleton.joints[static_cast<size_t>(j)].parent;
    g[static_cast<size_t>(j)] =
        p < 0 ? m.rotation(f, j) : Quaterniond(g[static_cast<size_t>(p)] * m.rotation(f, j));
  }
}

bool descends_from(const Skeleton& s, int j, int ancestor) {
  for (int p = s.joints[static_cast<size_t>(j)].parent; p >= 0;
       p = s.joints[static_cast<size_t>(p)].parent) {
    if (p == ancestor) return true;
  }
  return false;
}

int parent_of(const Motion& m, int j) { return m.skeleton.joints[static_cast<size_t>(j)].parent; }

/// Throws std::invalid_argument (prefixed by `who`) unless every leg of `feet` is a chain of
/// `motion`'s joints below the root (hip above knee above ankle).
void check_legs(const Motion& motion, const Feet& feet, const char* who) {
  const int nj = motion.joints();
  for (const Leg& leg : feet.legs) {
    for (const int j : {leg.hip, leg.knee, leg.ankle}) {
      if (j < 0 || j >= nj)
        throw std::invalid_argument(std::string(who) + ": leg '" + leg.side + "' has no joint " +
                                    std::to_string(j));
    }
    if (parent_of(motion, leg.hip) < 0 || !descends_from(motion.skeleton, leg.knee, leg.hip) ||
        !descends_from(motion.skeleton, leg.ankle, leg.knee)) {
      throw std::invalid_argument(std::string(who) + ": leg '" + leg.side +
                                  "' is not a chain below the root (hip above knee above ankle)");
    }
  }
}

/// A run of planted frames: frames start .. start + length - 1, unwrapped (indices past the last
/// frame continue into the first with options.loop).
struct Run {
  int start = 0;
  int length = 0;
};

/// `planted` (one leg's frames) with every stretch of at most `longest` unplanted frames between
/// two planted ones set planted (circularly with `loop`): foot_lock's "Short gaps".
void bridge_gaps(std::vector<char>& planted, int longest, bool loop) {
  const int nf = static_cast<int>(planted.size());
  if (longest < 1 || nf < 3) return;
  const std::vector<char> was = planted;
  int last = -1;  // unwrapped index of the last planted frame seen
  for (int u = 0; u < (loop ? 2 : 1) * nf; ++u) {
    if (!was[static_cast<size_t>(u % nf)]) continue;
    const int gap = u - last - 1;
    if (last >= 0 && gap > 0 && gap <= longest) {
      for (int k = last + 1; k < u; ++k) planted[static_cast<size_t>(k % nf)] = 1;
    }
    last = u;
  }
}

double smoothstep(double x) {
  x = std::clamp(x, 0.0, 1.0);
  return x * x * (3.0 - 2.0 * x);
}

/// The blend-out weight `k` frames after the last frame a correction applies fully (k = 0: 1),
/// a smoothstep falling to 0 at k = blend + 1: a run's lock after it ends, the heading hold's turn
/// after its flat frames.
double blend_out(int k, int blend) {
  return smoothstep(1.0 - static_cast<double>(k) / static_cast<double>(blend + 1));
}

/// How a run holds one frame: the run, the frame of the run that the hold is measured at (the
/// frame itself inside the run; the run's last frame after it) and the weight (1 inside the run).
struct Hold {
  int run = -1;
  int anchor = -1;
  double weight = 0.0;
};

/// The runs of planted frames of one column, and for each planted frame its run and unwrapped
/// index (at or past #frames where a loop's run has crossed the seam).
std::vector<Run> find_runs(const std::vector<char>& planted, bool loop, std::vector<int>& run_of,
                           std::vector<int>& unwrapped) {
  const int nf = static_cast<int>(planted.size());
  run_of.assign(static_cast<size_t>(nf), -1);
  unwrapped.assign(static_cast<size_t>(nf), 0);
  std::vector<Run> runs;
  const auto first_free = std::find(planted.begin(), planted.end(), char{0});
  if (first_free == planted.end()) {
    // Planted throughout: one run from the first frame (a loop has no seam-free place to start).
    if (nf > 0) runs.push_back({0, nf});
    for (int f = 0; f < nf; ++f)
      run_of[static_cast<size_t>(f)] = 0, unwrapped[static_cast<size_t>(f)] = f;
    return runs;
  }
  // A loop is scanned from just after an unplanted frame, so that a run across the seam is one.
  const int z = loop ? static_cast<int>(first_free - planted.begin()) : -1;
  bool inside = false;
  for (int i = 1; i <= nf; ++i) {
    const int u = z + i;
    const int f = u % nf;
    if (!planted[static_cast<size_t>(f)]) {
      inside = false;
      continue;
    }
    if (!inside) runs.push_back({f, 0});
    inside = true;
    Run& r = runs.back();
    run_of[static_cast<size_t>(f)] = static_cast<int>(runs.size()) - 1;
    unwrapped[static_cast<size_t>(f)] = r.start + r.length;
    ++r.length;
  }
  return runs;
}

/// How frame f is held: by the run it lies in, else by the nearest run that ended at most `blend`
/// frames before it (circularly with `loop`), else not at all (run -1).
Hold hold_of(int f, const std::vector<int>& run_of, int blend, bool loop) {
  const int nf = static_cast<int>(run_of.size());
  if (run_of[static_cast<size_t>(f)] >= 0) return {run_of[static_cast<size_t>(f)], f, 1.0};
  for (int k = 1; k <= blend && k < nf; ++k) {
    int g = f - k;
    if (g < 0) {
      if (!loop) break;
      g += nf;
    }
    const int r = run_of[static_cast<size_t>(g)];
    if (r < 0) continue;
    return {r, g, blend_out(k, blend)};
  }
  return {};
}

/// The bend plane's unit normal n = (K - H) x (A - K) / |..|, oriented as the knee bends; `w` is
/// the unit hip-to-ankle direction and n is made perpendicular to it. Where the leg is (nearly)
/// straight the sign, or the whole normal, comes from `hint`.
Vector3d bend_normal(const Vector3d& hk, const Vector3d& ka, const Vector3d& w,
                     const Vector3d& hint) {
  const Vector3d raw = hk.cross(ka);
  const double scale = hk.norm() * ka.norm();
  const double sine = raw.norm() / scale;
  if (sine > 1e-3) return raw.normalized();
  Vector3d h = ground(hint, w);
  if (h.norm() < 1e-9) h = w.unitOrthogonal();
  h.normalize();
  if (sine > 1e-12) {
    // Straight but for noise: the plane is still the knee's, the side the hint's.
    const Vector3d n = raw.normalized();
    return n.dot(h) >= 0.0 ? n : Vector3d(-n);
  }
  return h;
}

/// The leg's bend normal frame by frame, each frame's side taken from the last one's (kept in the
/// hip's frame, so that it turns with the hip): where the knee is straight, it bends on to the side
/// it bent to before.
class BendTracker {
 public:
  BendTracker() = default;
  /// Continues from a state saved by state() (FootLockStream, between chunks).
  BendTracker(bool have_previous, const Vector3d& previous_normal)
      : have_previous_(have_previous), previous_normal_(previous_normal) {}
  void state(bool& have_previous, Vector3d& previous_normal) const {
    have_previous = have_previous_;
    previous_normal = previous_normal_;
  }
  /// The unit bend normal at frame f of `base` (positions fk, global rotations g at f); false
  /// where the leg has a zero-length bone (nothing to solve).
  bool next(const Motion& base, const Eigen::MatrixXd& fk, const std::vector<Quaterniond>& g, int f,
            const Leg& leg, Vector3d& n) {
    const Matrix3d gh = g[static_cast<size_t>(leg.hip)].toRotationMatrix();
    const Vector3d H = at(fk, f, leg.hip), K = at(fk, f, leg.knee), A = at(fk, f, leg.ankle);
    const Vector3d hk = K - H, ka = A - K, ha = A - H;
    if (hk.norm() < 1e-12 || ka.norm() < 1e-12 || ha.norm() < 1e-12) return false;
    const Vector3d w = ha.normalized();
    Vector3d hint;
    if (have_previous_) {
      hint = gh * previous_normal_;
    } else if (leg.toe >= 0 && leg.toe < base.joints()) {
      hint = ground(at(fk, f, leg.toe) - A, w).cross(w);  // the knee bends towards the toes
    } else {
      hint = w.unitOrthogonal();
    }
    n = bend_normal(hk, ka, w, hint);
    previous_normal_ = gh.transpose() * n;
    have_previous_ = true;
    return true;
  }

 private:
  bool have_previous_ = false;
  Vector3d previous_normal_ = Vector3d::Zero();
};

/// How far the heading hold turns a flat foot from the blend's own heading at most (radians, 30
/// degrees): a body that turns on flat feet drags their held heading along beyond it, as
/// within_reach drags a spot, so the leg never twists further than that about the ankle.
constexpr double kHeadingHoldMax = 0.5235987755982988;

/// The signed angle (radians) about the unit vector `up` that turns ground-plane vector a onto b.
double signed_angle(const Vector3d& a, const Vector3d& b, const Vector3d& up) {
  return std::atan2(up.dot(a.cross(b)), a.dot(b));
}

/// The heading hold of a flat foot, one frame (foot_lock's header: "Flat feet"): `flat` whether
/// the leg's ankle and toe are both planted at this frame, `foot` the input's ankle-to-toe vector
/// (file units, any frame of reference the caller keeps from frame to frame). Returns the turn
/// about `up` (radians, counter-clockwise seen from above) to put in front of the ankle's global
/// orientation: while flat, the one that keeps the heading the foot had at the stretch's first
/// frame (at most kHeadingHoldMax from the input's, the held heading dragged along beyond it);
/// after a stretch, the last turn faded out by a smoothstep over `blend` frames; else 0.
double heading_turn(HeadingHoldState& s, bool flat, const Vector3d& foot, const Vector3d& up,
                    int blend) {
  Vector3d dir = ground(foot, up);
  const double length = dir.norm();
  if (flat && length > 1e-12) {
    dir /= length;
    double a = 0.0;
    if (s.holding) {
      a = signed_angle(dir, s.held, up);
    } else if (s.since >= 0 && s.since <= blend) {
      // A new stretch while the last one's turn fades: it starts from the turn reached, so nothing
      // jumps.
      a = s.angle * blend_out(s.since, blend);
    }
    a = std::clamp(a, -kHeadingHoldMax, kHeadingHoldMax);
    s.held = Eigen::AngleAxisd(a, up) * dir;
    s.holding = true;
    s.angle = a;
    s.since = 0;
    return a;
  }
  s.holding = false;
  if (s.since < 0) return 0.0;
  ++s.since;
  if (s.since > blend) return 0.0;
  return s.angle * blend_out(s.since, blend);
}

/// foot_lock's heading hold of one leg (heading_turn) over every frame: flat[f] whether its ankle
/// and toe are both planted at f; fk the input's positions. A loop is held from just after a frame
/// that is not flat, once round and on over the next blend + 1 frames (so a stretch across the
/// seam is one and its fade reaches past it), each round's foot turned by `seam_turn` as playback
/// turns it; a loop flat on every frame is not held (no one heading fits both sides of a seam
/// that turns).
std::vector<double> heading_turns(const Eigen::MatrixXd& fk, const Leg& leg,
                                  const std::vector<char>& flat, const Vector3d& up, int blend,
                                  bool loop, const Matrix3d& seam_turn) {
  const int nf = static_cast<int>(flat.size());
  std::vector<double> out(static_cast<size_t>(nf), 0.0);
  int start = 0, end = nf;
  if (loop) {
    start = -1;
    for (int f = 0; f < nf && start < 0; ++f) {
      if (!flat[static_cast<size_t>(f)]) start = f;
    }
    if (start < 0) return out;
    end = start + nf + blend + 1;
  }
  HeadingHoldState state;
  for (int u = start; u < end; ++u) {
    const int f = u % nf;
    Vector3d foot = at(fk, f, leg.toe) - at(fk, f, leg.ankle);
    for (int k = 0; k < u / nf; ++k) foot = seam_turn * foot;
    out[static_cast<size_t>(f)] =
        heading_turn(state, flat[static_cast<size_t>(f)] != 0, foot, up, blend);
  }
  return out;
}

/// How far the ankle moves when the heading hold turns the foot by `q` about its pin, `arm` being
/// the input's pin minus its ankle: the pin stays where it was (0 for an ankle pin).
Vector3d turned_about_pin(const Vector3d& arm, const Quaterniond& q) { return arm - q * arm; }

/// The two-bone IK of one leg at frame f of `base` (positions fk, global rotations g at f, bend
/// normal n): the hip and knee rotations that put the ankle on `target` (as near as the leg
/// reaches: the leg straightens, never flips), bone lengths kept, the knee bending in the plane it
/// bends in, the ankle's global orientation kept (turned by `turn` first: HeadingHold). Slerped
/// with the input's local rotations by `weight` (1: the solution) and written into `out`'s hip,
/// knee and ankle at f.
void solve_leg(const Motion& base, const Eigen::MatrixXd& fk, const std::vector<Quaterniond>& g,
               int f, const Leg& leg, const Vector3d& n, const Vector3d& target, double weight,
               Motion& out, const Quaterniond& turn = Quaterniond::Identity()) {
  const int ph = parent_of(base, leg.hip), pk = parent_of(base, leg.knee);
  const int pa = parent_of(base, leg.ankle);
  const Vector3d H = at(fk, f, leg.hip), K = at(fk, f, leg.knee), A = at(fk, f, leg.ankle);
  const Vector3d hk = K - H, ka = A - K;
  const double l1 = hk.norm(), l2 = ka.norm();
  const Vector3d w = (A - H).normalized();
  const Vector3d ht = target - H;
  const double reach = ht.norm();
  const Vector3d u = reach > 1e-12 * (l1 + l2) ? Vector3d(ht / reach) : w;
  const double eps = 1e-9 * (l1 + l2);
  const double d = std::clamp(reach, std::abs(l1 - l2) + eps, l1 + l2 - eps);
  const double alpha =
      std::acos(std::clamp((l1 * l1 + d * d - l2 * l2) / (2.0 * l1 * d), -1.0, 1.0));
  const Vector3d v0 = w.cross(n);  // in the bend plane, perpendicular to w, towards the knee
  const double alpha0 = std::atan2(hk.dot(v0), hk.dot(w));
  // Hip: swing hip->ankle onto hip->target, then set the hip angle in the swung bend plane.
  const Quaterniond swing = Quaterniond::FromTwoVectors(w, u);
  const Vector3d n1 = swing * n;
  const Quaterniond dh = Quaterniond(Eigen::AngleAxisd(alpha0 - alpha, n1)) * swing;
  // Knee: turn about the plane's normal so that the ankle lands on the (reachable) target.
  const Vector3d from = dh * ka, to = H + d * u - (H + dh * hk);
  const double beta = std::atan2(from.cross(to).dot(n1), from.dot(to));
  const Quaterniond dk(Eigen::AngleAxisd(beta, n1));

  // Back to local rotations, blended with the input's.
  const Quaterniond qph = ph < 0 ? Quaterniond::Identity() : g[static_cast<size_t>(ph)];
  const Quaterniond& qh = g[static_cast<size_t>(leg.hip)];
  const Quaterniond& qk = g[static_cast<size_t>(leg.knee)];
  const Quaterniond& qpk = g[static_cast<size_t>(pk)];
  const Quaterniond& qpa = g[static_cast<size_t>(pa)];
  auto blended = [&](int joint, const Quaterniond& solved) {
    const Quaterniond& input = base.rotation(f, joint);
    Quaterniond q = weight >= 1.0 ? solved : input.slerp(weight, solved);
    if (q.dot(input) < 0.0) q.coeffs() = -q.coeffs();  // the input's hemisphere: tidy curves
    return q;
  };
  const Quaterniond hip = blended(leg.hip, (qph.conjugate() * dh * qh).normalized());
  const Quaterniond knee = blended(leg.knee, ((dh * qpk).conjugate() * dk * dh * qk).normalized());
  // The ankle keeps its global orientation, blend or not. Joints between hip and knee, or knee and
  // ankle, keep their local rotations.
  const Quaterniond new_pk = qph * hip * qh.conjugate() * qpk;
  const Quaterniond new_pa = new_pk * knee * qk.conjugate() * qpa;
  Quaterniond ankle = (new_pa.conjugate() * turn * g[static_cast<size_t>(leg.ankle)]).normalized();
  if (ankle.dot(base.rotation(f, leg.ankle)) < 0.0) ankle.coeffs() = -ankle.coeffs();
  out.rotation(f, leg.hip) = hip;
  out.rotation(f, leg.knee) = knee;
  out.rotation(f, leg.ankle) = ankle;
}

/// The contacts column of `joint` (Feet::contact_joints() order), -1 for none (or joint < 0).
Eigen::Index column_of(const std::vector<int>& columns, int joint) {
  if (joint < 0) return -1;
  const auto it = std::find(columns.begin(), columns.end(), joint);
  return it == columns.end() ? -1 : it - columns.begin();
}

/// Throws std::invalid_argument unless contacts is #frames by #contact joints (`who` names the
/// caller in the message).
void check_contacts(const Eigen::MatrixXd& contacts, int frames, const std::vector<int>& columns,
                    const char* who) {
  if (contacts.rows() != frames || contacts.cols() != static_cast<Eigen::Index>(columns.size())) {
    throw std::invalid_argument(
        std::string(who) + ": contacts is " + std::to_string(contacts.rows()) + " by " +
        std::to_string(contacts.cols()) + ", expected " + std::to_string(frames) + " frames by " +
        std::to_string(columns.size()) + " contact joints");
  }
}

/// A planted foot's spot `held` (ground plane), moved towards `here` (where the input has the
/// pinned joint on the ground plane at frame f, in the same frame of reference) just far enough
/// that the leg reaches it to within `slack` (file units): holding `held` asks for the ankle at
/// A + s d (d = held - here, s = 1); the largest s in [0, 1] with |A - H + s d| <= L, where L is
/// the leg's length (hip to knee plus knee to ankle) plus the slack and |A - H| <= the length
/// always, is the root of a quadratic. An IK target out of reach by e leaves the ankle at most e
/// above it, so the slack bounds how far holding lifts the foot.
Vector3d within_reach(const Eigen::MatrixXd& fk, int f, const Leg& leg, const Vector3d& held,
                      const Vector3d& here, double slack) {
  const Vector3d H = at(fk, f, leg.hip), K = at(fk, f, leg.knee), A = at(fk, f, leg.ankle);
  const Vector3d a = A - H, d = held - here;
  const double L = (K - H).norm() + (A - K).norm() + slack;
  if ((a + d).norm() <= L || d.squaredNorm() == 0.0) return held;
  const double dd = d.squaredNorm(), ad = a.dot(d);
  const double disc = std::max(ad * ad - dd * (a.squaredNorm() - L * L), 0.0);
  return here + std::clamp((-ad + std::sqrt(disc)) / dd, 0.0, 1.0) * d;
}

/// Per frame, the lift (file units, >= 0) that brings one leg's ankle and toe (`joints`) of `fk`
/// up to `swing`'s clearance at their speed, outside the planted frames, spread and faded as
/// foot_lock's comment says.
std::vector<double> swing_lift(const Eigen::MatrixXd& fk, const std::vector<int>& joints,
                               const std::vector<char>& planted, const SwingClearance& swing,
                               const UpAxis& up, double fps, int blend, bool loop) {
  const int nf = static_cast<int>(fk.rows());
  const Vector3d upv = up.vector();
  std::vector<double> need(static_cast<size_t>(nf), 0.0);
  for (int j : joints) {
    const std::vector<double> v = ground_speeds(fk, j, up, fps, loop);
    for (int f = 0; f < nf; ++f) {
      if (planted[static_cast<size_t>(f)]) continue;
      const double h = at(fk, f, j).dot(upv) - swing.floor;
      need[static_cast<size_t>(f)] =
          std::max(need[static_cast<size_t>(f)], swing.at(v[static_cast<size_t>(f)]) - h);
    }
  }
  // The frame's distance to the nearest planted frame (nf + blend when there is none).
  // Two sweeps each way (twice round for a loop, so a run near the seam reaches across it).
  std::vector<int> to_planted(static_cast<size_t>(nf), nf + blend);
  const int laps = loop ? 2 : 1;
  for (int pass = 0; pass < 2; ++pass) {
    int last = -1;  // unwrapped index of the last planted frame seen, -1: none yet
    for (int i = 0; i < laps * nf; ++i) {
      const int u = pass == 0 ? i : laps * nf - 1 - i;
      const int f = u % nf;
      if (planted[static_cast<size_t>(f)]) last = u;
      if (last >= 0) {
        int& d = to_planted[static_cast<size_t>(f)];
        d = std::min(d, std::abs(u - last));
      }
    }
  }
  std::vector<double> lift(static_cast<size_t>(nf), 0.0);
  const double span = static_cast<double>(blend + 1);
  for (int f = 0; f < nf; ++f) {
    double best = 0.0;
    for (int k = -blend; k <= blend; ++k) {
      int g = f + k;
      if (g < 0 || g >= nf) {
        if (!loop) continue;
        g = ((g % nf) + nf) % nf;
      }
      const double fade = smoothstep(1.0 - static_cast<double>(std::abs(k)) / span);
      best = std::max(best, need[static_cast<size_t>(g)] * fade);
    }
    lift[static_cast<size_t>(f)] =
        best *
        smoothstep(static_cast<double>(to_planted[static_cast<size_t>(f)]) / kSwingFadeFrames);
  }
  return lift;
}

/// The ground pass of one leg: at every frame of `base` where the lowest point of the leg's foot
/// (foot_joints and their end sites) is below `ground`, the ankle is lifted straight up by the
/// difference through the two-bone IK (the foot's orientation kept, so every point of it rises as
/// much), written into `out`. `bends` carries the bend plane on from frame to frame (and from
/// chunk to chunk in a stream).
void ground_leg(const Motion& base, const Leg& leg, double ground, const UpAxis& up,
                BendTracker& bends, Motion& out) {
  const Eigen::MatrixXd fk = forward_kinematics(base);
  const std::vector<int> foot = foot_joints(base.skeleton, leg);
  const Vector3d upv = up.vector();
  const double tiny = 1e-9 * base.skeleton.rest_extent();
  std::vector<Quaterniond> g;
  for (int f = 0; f < base.frames(); ++f) {
    global_rotations(base, f, g);
    Vector3d n;
    if (!bends.next(base, fk, g, f, leg, n)) continue;
    const double need = ground - lowest_point(base, fk, f, foot, up);
    if (!(need > tiny)) continue;
    solve_leg(base, fk, g, f, leg, n, at(fk, f, leg.ankle) + need * upv, 1.0, out);
  }
}

/// How far above the original's stance top (SwingClearance::stance_top) the lowest foot of an
/// output frame may be before the feet are brought down (foot_lock: "A foot on the floor"), as a
/// fraction of the skeleton's rest extent: half of ALGORITHM.md §7's 2 % height tolerance.
constexpr double kStanceTopMargin = 0.01;

/// The pass that keeps a foot on the floor: at every frame of `base` whose legs' feet all have
/// their lowest points (foot_joints and their end sites) above `top` (`stance_top` plus
/// kStanceTopMargin skeleton heights), every leg's ankle is lowered
/// straight down by the lowest one's excess through the two-bone IK (as far as the leg reaches),
/// written into `out`. Lowering every leg by the same amount keeps the pass continuous where the
/// lowest foot changes legs. `bends` (one per leg of feet.legs) carries the bend planes on.
void descend_legs(const Motion& base, const Feet& feet, double stance_top, const UpAxis& up,
                  std::vector<BendTracker>& bends, Motion& out) {
  const double top = stance_top + kStanceTopMargin * base.skeleton.rest_extent();
  const Eigen::MatrixXd fk = forward_kinematics(base);
  std::vector<std::vector<int>> foot;
  for (const Leg& leg : feet.legs) foot.push_back(foot_joints(base.skeleton, leg));
  const Vector3d upv = up.vector();
  const double tiny = 1e-9 * base.skeleton.rest_extent();
  std::vector<Quaterniond> g;
  std::vector<Vector3d> n(feet.legs.size());
  std::vector<char> ok(feet.legs.size());
  for (int f = 0; f < base.frames(); ++f) {
    global_rotations(base, f, g);
    double lowest = std::numeric_limits<double>::infinity();
    for (size_t l = 0; l < feet.legs.size(); ++l) {
      ok[l] = bends[l].next(base, fk, g, f, feet.legs[l], n[l]) ? 1 : 0;
      lowest = std::min(lowest, lowest_point(base, fk, f, foot[l], up));
    }
    const double excess = lowest - top;
    if (!(excess > tiny) || !std::isfinite(excess)) continue;
    for (size_t l = 0; l < feet.legs.size(); ++l) {
      if (!ok[l]) continue;
      const Leg& leg = feet.legs[l];
      solve_leg(base, fk, g, f, leg, n[l], at(fk, f, leg.ankle) - excess * upv, 1.0, out);
    }
  }
}

/// Throws std::invalid_argument (prefixed by `who`) unless the root-carrying weights ramp up:
/// 0 <= carry_from < carry_full.
void check_carry(const FootLockOptions& o, const char* who) {
  if (o.carry_root && !(o.carry_from >= 0.0 && o.carry_from < o.carry_full)) {
    throw std::invalid_argument(std::string(who) + ": carry_from must be at least 0 and below " +
                                "carry_full (got " + std::to_string(o.carry_from) + " and " +
                                std::to_string(o.carry_full) + ")");
  }
}

/// Whether the lock plants glides (GlideContacts needs the swing clearance's floor).
bool plants_glides(const FootLockOptions& o) { return o.glide && !o.swing.empty(); }

/// How fast RootCarrier's pace follows the feet: the weight of each carried frame in the running
/// sums of the feet's and the input's step lengths. 0.3, measured on bench_clean_motion --quick
/// (the bench's clean cases: 273 of 600 with the pace held at 1, 296 with this; a smoothed ratio
/// of the two instead of a ratio of smoothed sums, 297, but it let the noise of tiny steps in a
/// stand set the pace).
constexpr double kPaceRate = 0.3;

}  // namespace

RootCarrier::RootCarrier(const Feet& feet, const UpAxis& up, const FootLockOptions& options)
    : feet_(feet), up_(up), carry_from_(options.carry_from), carry_full_(options.carry_full) {
  check_carry(options, "RootCarrier");
}

Motion RootCarrier::carry(const Motion& motion, const Eigen::MatrixXd& contacts) {
  Motion out = motion;
  const int nf = motion.frames();
  if (nf == 0 || motion.joints() == 0) return out;
  const std::vector<int> columns = feet_.contact_joints();
  const Eigen::Index nc = static_cast<Eigen::Index>(columns.size());
  const Vector3d upv = up_.vector();
  const Eigen::MatrixXd fk = forward_kinematics(motion);
  // A contact weight as a number (NaN: not planted).
  auto weight = [](double w) { return std::isnan(w) ? 0.0 : std::clamp(w, 0.0, 1.0); };
  Eigen::MatrixXd relative(3, nc);
  for (int f = 0; f < nf; ++f) {
    const Vector3d root = motion.translation(f, 0);
    for (Eigen::Index k = 0; k < nc; ++k) {
      const Vector3d r = ground(at(fk, f, columns[static_cast<size_t>(k)]) - root, upv);
      for (int a = 0; a < 3; ++a) relative(a, k) = r[a];
    }
    Vector3d carried = ground(root, upv);  // the first frame ever: where the input starts
    if (have_last_) {
      // Each leg's carrying joint (the one of its contact joints planted more over the pair) and
      // weight, then the step.
      Vector3d feet_step = Vector3d::Zero();
      double total = 0.0;
      std::vector<std::pair<double, Vector3d>> legs;
      for (const Leg& leg : feet_.legs) {
        double best = -1.0;
        Eigen::Index col = -1;
        for (const int j : {leg.ankle, leg.toe}) {
          const Eigen::Index k = column_of(columns, j);
          if (k < 0) continue;
          const double w = std::min(weight(last_weights_[k]), weight(contacts(f, k)));
          if (w > best) best = w, col = k;
        }
        if (col < 0) continue;
        const double w = smoothstep((best - carry_from_) / (carry_full_ - carry_from_));
        if (w <= 0.0) continue;
        Vector3d step;
        for (int a = 0; a < 3; ++a) step[a] = last_relative_(a, col) - relative(a, col);
        legs.emplace_back(w, step);
        total += w;
      }
      const double scale = total > 1.0 ? 1.0 / total : 1.0;
      double carried_share = 0.0;
      for (const auto& [w, step] : legs) {
        feet_step += scale * w * step;
        carried_share += scale * w;
      }
      // The input's own step, for the part of the step no foot carries: at the pace the feet
      // set while they carried (how far they took the root over how far the input went, both
      // smoothed over the last few carried frames), so the flight of a slowed jump or run does
      // not glide at the input's speed again. A ratio of smoothed lengths, not a smoothed ratio:
      // the tiny steps of a stand weigh as little as they travel.
      const Vector3d own = ground(root - last_input_root_, upv);
      const double own_length = own.norm();
      if (carried_share > 0.0) {
        pace_feet_ = (1.0 - kPaceRate) * pace_feet_ + kPaceRate * feet_step.norm();
        pace_own_ = (1.0 - kPaceRate) * pace_own_ + kPaceRate * carried_share * own_length;
      }
      const double pace = pace_own_ > 0.0 ? std::min(1.0, pace_feet_ / pace_own_) : 1.0;
      Vector3d step = feet_step + (1.0 - carried_share) * pace * own;
      // Never faster than the input: the feet may slow the root (a time-stretch's glide), but a
      // step longer than the blend's own is a swinging foot the vote calls planted.
      const double length = step.norm();
      if (length > own_length) step *= own_length / length;
      // Kept as an offset from the input, so that frames no foot carries keep the input's
      // position exactly while the offset is 0.
      if (step != own) offset_ += step - own;
      carried = ground(root, upv) + offset_;
    }
    const Vector3d placed = carried + root.dot(upv) * upv;
    for (int a = 0; a < 3; ++a) out.translations(f, a) = placed[a];
    have_last_ = true;
    last_input_root_ = root;
    last_relative_ = relative;
    last_weights_ = contacts.row(f).transpose();
  }
  return out;
}

GlideContacts::GlideContacts(const Feet& feet, const UpAxis& up, double floor, int ramp)
    : columns_(feet.contact_joints()),
      up_(up),
      floor_(floor),
      ramp_(std::max(1, ramp)),
      run_(columns_.size(), 0) {}

Eigen::MatrixXd GlideContacts::raise(const Motion& motion, const Eigen::MatrixXd& contacts) {
  Eigen::MatrixXd out = contacts;
  const int nf = motion.frames();
  const Eigen::Index nc = static_cast<Eigen::Index>(columns_.size());
  if (nf == 0 || nc == 0 || motion.joints() == 0) return out;
  const Vector3d upv = up_.vector();
  const Eigen::MatrixXd fk = forward_kinematics(motion);
  const double extent = motion.skeleton.rest_extent();
  const double band = kContactBand * extent;
  const double slow = kContactSpeed * extent / motion.fps;  // file units a frame
  std::vector<Vector3d> relative(static_cast<size_t>(nc));
  for (int f = 0; f < nf; ++f) {
    const Vector3d root = motion.translation(f, 0);
    const bool travels = have_last_ && ground(root - last_root_, upv).norm() > slow;
    for (Eigen::Index k = 0; k < nc; ++k) {
      const size_t u = static_cast<size_t>(k);
      const Vector3d p = at(fk, f, columns_[u]);
      relative[u] = ground(p - root, upv);
      const bool rides =
          travels && p.dot(upv) - floor_ <= band && (relative[u] - last_relative_[u]).norm() < slow;
      int& run = run_[u];
      run = rides ? run + 1 : 0;
      if (run == 0) continue;
      const double w = smoothstep(static_cast<double>(run) / static_cast<double>(ramp_));
      double& c = out(f, k);
      if (std::isnan(c) || c < w) c = w;
    }
    have_last_ = true;
    last_root_ = root;
    last_relative_ = relative;
  }
  return out;
}

Motion foot_lock(const Motion& motion, const Feet& feet, const Eigen::MatrixXd& votes,
                 const UpAxis& up, const FootLockOptions& options) {
  const int nf = motion.frames();
  const int nj = motion.joints();
  const std::vector<int> columns = feet.contact_joints();
  check_contacts(votes, nf, columns, "foot_lock");
  if (options.blend_frames < 0)
    throw std::invalid_argument("foot_lock: blend_frames must be at least 0");
  if (!(options.lift >= 0.0))
    throw std::invalid_argument("foot_lock: lift must be at least 0 (got " +
                                std::to_string(options.lift) + ")");
  if (!(options.bridge >= 0.0) || !std::isfinite(options.bridge))
    throw std::invalid_argument("foot_lock: bridge must be a finite number of seconds >= 0 (got " +
                                std::to_string(options.bridge) + ")");
  check_legs(motion, feet, "foot_lock");
  check_carry(options, "foot_lock");

  if (nf == 0) return motion;
  // The votes with the glides planted (options.glide), then the root carried by the planted feet
  // (options.carry_root), then the legs locked on it (the legs' IK changes rotations only, so
  // out's root stays the carried one throughout).
  const Eigen::MatrixXd contacts =
      plants_glides(options)
          ? GlideContacts(feet, up, options.swing.floor, options.blend_frames).raise(motion, votes)
          : votes;
  Motion out = options.carry_root ? RootCarrier(feet, up, options).carry(motion, contacts) : motion;
  const Vector3d upv = up.vector();
  const int blend = options.blend_frames;
  const bool loop = options.loop && nf > 1;
  const int bridge = static_cast<int>(std::lround(options.bridge * motion.fps));

  // A loop's next round starts where this one ends, carried on as playback carries it
  // (seam_carry: a turn about up by the loop's heading change and a shift by its ground-plane
  // travel, one step past the last frame; the identity for a loop in place and for two frames,
  // whose seam step is the step back).
  const SeamCarry carry =
      loop && nf > 2 ? seam_carry(out, forward_kinematics(out), up) : SeamCarry{};
  // A point on the ground plane of a frame in round k (unwrapped index / #frames) of a loop, in
  // the first round's frame; and a ground-plane vector of round k back in its frame's own.
  auto carried = [&](Vector3d p, int rounds) {
    for (int k = 0; k < rounds; ++k) p = ground(carry(p), upv);
    return p;
  };
  auto turned_back = [&](Vector3d v, int rounds) {
    for (int k = 0; k < rounds; ++k) v = carry.turn.transpose() * v;
    return v;
  };

  std::vector<Quaterniond> g;
  for (const Leg& leg : feet.legs) {
    const Eigen::Index c = column_of(columns, leg.ankle);
    if (c < 0) continue;
    // The toe's column, when the leg has one: a foot is planted when its ankle or its toe is (a
    // lifted heel on planted toes is the commonest contact of a walk or a jump).
    const Eigen::Index ct = column_of(columns, leg.toe);
    auto weight = [&](int f, Eigen::Index k) { return k < 0 ? 0.0 : contacts(f, k); };
    std::vector<char> planted(static_cast<size_t>(nf));
    for (int f = 0; f < nf; ++f) {
      planted[static_cast<size_t>(f)] =
          std::max(weight(f, c), weight(f, ct)) >= options.threshold ? 1 : 0;
    }
    // The pose this leg starts from (earlier legs already solved, should they share a joint).
    const Motion base = out;
    const Eigen::MatrixXd fk = forward_kinematics(base);
    bridge_gaps(planted, bridge, loop);
    std::vector<int> run_of, unwrapped;
    std::vector<Run> runs;
    // Where each run holds the ankle on the ground plane, and the hold's offset from the input's
    // ankle at a frame of the run (in that frame's own round of a loop).
    // Each run pins the joint that is planted more of the run: the toe (heel lifted or flat foot)
    // or the ankle (heel strike, toes up). The ankle keeps its global orientation, so moving the
    // ankle by the pin's correction moves the pin by the same amount.
    // spot: per planted frame, where its run holds the pin on the ground plane, in the unwrapped
    // frame of a loop (carried on by its rounds), so that the spot stays put across the seam.
    std::vector<Vector3d> spot(static_cast<size_t>(nf), Vector3d::Zero());
    std::vector<int> pin;
    // The input's pin on the ground plane at planted frame f, unwrapped likewise.
    auto input_pin = [&](int f, int joint) {
      return carried(ground(at(fk, f, joint), upv), unwrapped[static_cast<size_t>(f)] / nf);
    };
    // The hold's offset in frame f's own frame: measured in the anchor's round, turned back to
    // the anchor's own frame, and one round further when the hold reaches across the seam.
    auto offset = [&](const Hold& h, int f) {
      const Vector3d d = spot[static_cast<size_t>(h.anchor)] -
                         input_pin(h.anchor, pin[static_cast<size_t>(h.run)]);
      return turned_back(d, unwrapped[static_cast<size_t>(h.anchor)] / nf + (h.anchor > f ? 1 : 0));
    };
    runs = find_runs(planted, loop, run_of, unwrapped);
    pin.assign(runs.size(), leg.ankle);
    const double slack = options.lift * motion.skeleton.rest_extent();
    for (size_t r = 0; r < runs.size(); ++r) {
      double ankle_sum = 0.0, toe_sum = 0.0;
      for (int k = 0; k < runs[r].length; ++k) {
        const int f = (runs[r].start + k) % nf;
        ankle_sum += weight(f, c);
        toe_sum += weight(f, ct);
      }
      if (ct >= 0 && toe_sum > ankle_sum) pin[r] = leg.toe;
      // Planted where the run starts; dragged along where the leg would not reach it.
      Vector3d held = input_pin(runs[r].start, pin[r]);
      for (int k = 0; k < runs[r].length; ++k) {
        const int f = (runs[r].start + k) % nf;
        held = within_reach(fk, f, leg, held, input_pin(f, pin[r]), slack);
        spot[static_cast<size_t>(f)] = held;
      }
      if (loop && runs[r].length == nf) {
        // Planted on every frame of a loop that travels or turns: no one spot can be where the
        // carried next round expects it (a pop at the seam). The spot slides instead, evenly over
        // the loop, from where it was held to that spot carried on.
        const Vector3d seam_gap = ground(carry(spot[0]), upv) - spot[static_cast<size_t>(nf - 1)];
        for (int f = 1; f < nf; ++f)
          spot[static_cast<size_t>(f)] += (static_cast<double>(f) / nf) * seam_gap;
      }
    }

    if (!runs.empty()) {
      // The flat foot's heading hold: per frame the turn about up in front of the ankle's global
      // orientation (0 where the foot is not held).
      std::vector<double> turn(static_cast<size_t>(nf), 0.0);
      if (ct >= 0) {
        std::vector<char> flat(static_cast<size_t>(nf));
        for (int f = 0; f < nf; ++f) {
          flat[static_cast<size_t>(f)] =
              weight(f, c) >= options.threshold && weight(f, ct) >= options.threshold ? 1 : 0;
        }
        turn = heading_turns(fk, leg, flat, upv, blend, loop, carry.turn);
      }
      BendTracker bends;
      for (int f = 0; f < nf; ++f) {
        global_rotations(base, f, g);
        Vector3d n;
        if (!bends.next(base, fk, g, f, leg, n)) continue;
        const Hold hold = hold_of(f, run_of, blend, loop);
        if (hold.run < 0) continue;
        // The target: inside a run the run's spot; after it the input's ankle carried by the
        // offset the run ended with. Either way at the input's height, so heel lifts remain. A
        // turned foot turns about its pin: the ankle moves so that the pin stays on its target.
        Vector3d target = at(fk, f, leg.ankle) + offset(hold, f);
        const double a = turn[static_cast<size_t>(f)];
        const Quaterniond q(Eigen::AngleAxisd(a, upv));
        if (a != 0.0) {
          target += turned_about_pin(
              at(fk, f, pin[static_cast<size_t>(hold.run)]) - at(fk, f, leg.ankle), q);
        }
        solve_leg(base, fk, g, f, leg, n, target, hold.weight, out, q);
      }
    }

    if (!options.swing.empty()) {
      // The locked leg, lifted where it skims the floor between its contacts.
      const Motion locked = out;
      const Eigen::MatrixXd lfk = forward_kinematics(locked);
      std::vector<int> joints = {leg.ankle};
      if (leg.toe >= 0 && leg.toe < nj) joints.push_back(leg.toe);
      const std::vector<double> lift =
          swing_lift(lfk, joints, planted, options.swing, up, motion.fps, blend, loop);
      const double tiny = 1e-9 * motion.skeleton.rest_extent();
      BendTracker bends;
      for (int f = 0; f < nf; ++f) {
        global_rotations(locked, f, g);
        Vector3d n;
        if (!bends.next(locked, lfk, g, f, leg, n)) continue;
        if (lift[static_cast<size_t>(f)] <= tiny) continue;
        solve_leg(locked, lfk, g, f, leg, n,
                  at(lfk, f, leg.ankle) + lift[static_cast<size_t>(f)] * upv, 1.0, out);
      }
    }

    if (std::isfinite(options.swing.ground)) {
      // Ground: no point of the foot lower than the original's feet ever reach.
      const Motion lifted = out;
      BendTracker bends;
      ground_leg(lifted, leg, options.swing.ground, up, bends, out);
    }
  }
  if (std::isfinite(options.swing.stance_top) && !feet.legs.empty()) {
    // A foot on the floor: no frame with every foot higher than the original ever had them all.
    const Motion grounded = out;
    std::vector<BendTracker> bends(feet.legs.size());
    descend_legs(grounded, feet, options.swing.stance_top, up, bends, out);
  }
  return out;
}

FootLockStream::FootLockStream(const Feet& feet, const UpAxis& up, const FootLockOptions& options)
    : feet_(feet),
      up_(up),
      options_(options),
      legs_(feet.legs.size()),
      carrier_(feet, up, options),
      glide_(feet, up, options.swing.floor, options.blend_frames) {
  if (options.blend_frames < 0)
    throw std::invalid_argument("FootLockStream: blend_frames must be at least 0");
  if (options.loop) throw std::invalid_argument("FootLockStream: a stream does not loop");
  if (!(options.lift >= 0.0))
    throw std::invalid_argument("FootLockStream: lift must be at least 0 (got " +
                                std::to_string(options.lift) + ")");
}

Motion FootLockStream::lock(const Motion& motion, const Eigen::MatrixXd& votes) {
  const int nf = motion.frames();
  const std::vector<int> columns = feet_.contact_joints();
  check_contacts(votes, nf, columns, "FootLockStream");
  if (joints_ >= 0 && motion.joints() != joints_) {
    throw std::invalid_argument("FootLockStream: frames of " + std::to_string(motion.joints()) +
                                " joints after frames of " + std::to_string(joints_));
  }
  check_legs(motion, feet_, "FootLockStream");
  joints_ = motion.joints();
  if (nf == 0) return motion;
  // The glides planted and the root carried by the planted feet first, as foot_lock does.
  const Eigen::MatrixXd contacts = plants_glides(options_) ? glide_.raise(motion, votes) : votes;
  Motion out = options_.carry_root ? carrier_.carry(motion, contacts) : motion;
  const Vector3d upv = up_.vector();
  const int blend = options_.blend_frames;
  const double slack = options_.lift * motion.skeleton.rest_extent();

  std::vector<Quaterniond> g;
  for (size_t l = 0; l < feet_.legs.size(); ++l) {
    const Leg& leg = feet_.legs[l];
    LegState& st = legs_[l];
    const Eigen::Index c = column_of(columns, leg.ankle);
    if (c < 0) continue;
    const Eigen::Index ct = column_of(columns, leg.toe);
    auto weight = [&](int f, Eigen::Index k) { return k < 0 ? 0.0 : contacts(f, k); };
    // The pose this leg starts from (earlier legs already solved), as foot_lock.
    const Motion base = out;
    const Eigen::MatrixXd fk = forward_kinematics(base);
    BendTracker bends(st.have_normal, st.normal);
    std::vector<int> since_run(static_cast<size_t>(nf), -1);  // frames since a planted one
    for (int f = 0; f < nf; ++f) {
      const bool planted = std::max(weight(f, c), weight(f, ct)) >= options_.threshold;
      // The flat foot's heading hold, as foot_lock's.
      const Vector3d ankle_in = at(fk, f, leg.ankle);
      const double turn = ct >= 0 ? heading_turn(st.heading,
                                                 weight(f, c) >= options_.threshold &&
                                                     weight(f, ct) >= options_.threshold,
                                                 at(fk, f, leg.toe) - ankle_in, upv, blend)
                                  : 0.0;
      const Quaterniond q(Eigen::AngleAxisd(turn, upv));
      if (planted && !st.in_run) {
        // A run starts: its pin is chosen now (later frames are not known yet), its spot is the
        // pin's ground position here, so the lock starts where the input's foot is.
        st.pin = ct >= 0 && weight(f, ct) > weight(f, c) ? leg.toe : leg.ankle;
        st.spot = ground(at(fk, f, st.pin), upv);
      } else if (planted) {
        // Inside a run the pin passes to the other joint when that one is planted more now (a
        // heel strike rolling onto the toes): its spot is where the lock has it at this frame, so
        // the correction carries on unchanged and nothing jumps.
        const int other = st.pin == leg.ankle ? leg.toe : leg.ankle;
        const Eigen::Index co = st.pin == leg.ankle ? ct : c, cp = st.pin == leg.ankle ? c : ct;
        if (ct >= 0 && weight(f, co) >= options_.threshold && weight(f, co) > weight(f, cp)) {
          if (turn == 0.0) {
            st.spot = ground(at(fk, f, other), upv) + st.end_offset;
          } else {
            // Where the lock has the other joint with the foot turned about the pin.
            const Vector3d arm = at(fk, f, st.pin) - ankle_in, to = at(fk, f, other) - ankle_in;
            st.spot = ground(ankle_in + st.end_offset + arm - q * arm + q * to, upv);
          }
          st.pin = other;
        }
      }
      st.in_run = planted;
      if (planted) {
        // Dragged along where the leg would not reach the spot, as foot_lock does.
        st.spot = within_reach(fk, f, leg, st.spot, ground(at(fk, f, st.pin), upv), slack);
        st.since_run = 0;
        st.end_offset = st.spot - ground(at(fk, f, st.pin), upv);
      } else if (st.since_run >= 0) {
        ++st.since_run;
      }
      since_run[static_cast<size_t>(f)] = st.since_run;
      global_rotations(base, f, g);
      Vector3d n;
      if (!bends.next(base, fk, g, f, leg, n)) continue;
      if (st.since_run < 0 || st.since_run > blend) continue;
      const double w = planted ? 1.0 : blend_out(st.since_run, blend);
      Vector3d target = ankle_in + st.end_offset;
      if (turn != 0.0) target += turned_about_pin(at(fk, f, st.pin) - ankle_in, q);
      solve_leg(base, fk, g, f, leg, n, target, w, out, q);
    }
    bends.state(st.have_normal, st.normal);

    if (!options_.swing.empty()) lift_stream_leg(leg, st, contacts, c, ct, since_run, out);
    if (std::isfinite(options_.swing.ground)) {
      // Ground: no point of the foot lower than the original's feet ever reach (frame by frame).
      const Motion lifted = out;
      BendTracker grounds(st.have_ground_normal, st.ground_normal);
      ground_leg(lifted, leg, options_.swing.ground, up_, grounds, out);
      grounds.state(st.have_ground_normal, st.ground_normal);
    }
  }
  if (std::isfinite(options_.swing.stance_top) && !feet_.legs.empty()) {
    // A foot on the floor, frame by frame, as foot_lock.
    const Motion grounded = out;
    std::vector<BendTracker> bends;
    for (const LegState& st : legs_) bends.emplace_back(st.have_descend_normal, st.descend_normal);
    descend_legs(grounded, feet_, options_.swing.stance_top, up_, bends, out);
    for (size_t l = 0; l < legs_.size(); ++l)
      bends[l].state(legs_[l].have_descend_normal, legs_[l].descend_normal);
  }
  frames_ += nf;
  return out;
}

void FootLockStream::lift_stream_leg(const Leg& leg, LegState& st, const Eigen::MatrixXd& contacts,
                                     Eigen::Index c, Eigen::Index ct,
                                     const std::vector<int>& since_run, Motion& out) {
  const int nf = out.frames();
  const Vector3d upv = up_.vector();
  const int blend = options_.blend_frames;
  auto weight = [&](int f, Eigen::Index k) { return k < 0 ? 0.0 : contacts(f, k); };
  std::vector<Quaterniond> g;
  {
    // The locked leg lifted where it skims the floor, looking back only (the header says how).
    const Motion locked = out;
    const Eigen::MatrixXd lfk = forward_kinematics(locked);
    const bool toe = leg.toe >= 0 && leg.toe < joints_;
    const double tiny = 1e-9 * locked.skeleton.rest_extent();
    const double span = static_cast<double>(blend + 1);
    BendTracker lifts(st.have_lift_normal, st.lift_normal);
    for (int f = 0; f < nf; ++f) {
      const bool planted = std::max(weight(f, c), weight(f, ct)) >= options_.threshold;
      const Vector3d ankle = at(lfk, f, leg.ankle);
      const Vector3d toe_at = toe ? at(lfk, f, leg.toe) : ankle;
      double need = 0.0;
      if (!planted && st.have_last) {
        for (const auto& [now, before] : {std::pair{ankle, st.last_ankle}, {toe_at, st.last_toe}}) {
          const double speed = ground(now - before, upv).norm() * locked.fps;
          const double h = now.dot(upv) - options_.swing.floor;
          need = std::max(need, options_.swing.at(speed) - h);
        }
      }
      st.have_last = true;
      st.last_ankle = ankle;
      st.last_toe = toe_at;
      st.needs.push_back(need);
      if (static_cast<int>(st.needs.size()) > blend + 1) st.needs.erase(st.needs.begin());
      double lift = 0.0;
      for (int k = 0; k < static_cast<int>(st.needs.size()); ++k) {
        const double need_k = st.needs[st.needs.size() - 1 - static_cast<size_t>(k)];
        lift = std::max(lift, need_k * smoothstep(1.0 - static_cast<double>(k) / span));
      }
      // Faded in after a run.
      const int since = since_run[static_cast<size_t>(f)];
      if (planted) lift = 0.0;
      if (since >= 0) lift *= smoothstep(static_cast<double>(since) / kSwingFadeFrames);
      // Faded out as the contact vote rises towards the threshold (the next run is not known
      // yet; the vote of a foot about to land rises over a few frames).
      lift *= smoothstep(1.0 - std::max(weight(f, c), weight(f, ct)) / options_.threshold);
      global_rotations(locked, f, g);
      Vector3d n;
      if (!lifts.next(locked, lfk, g, f, leg, n)) continue;
      if (lift <= tiny) continue;
      solve_leg(locked, lfk, g, f, leg, n, ankle + lift * upv, 1.0, out);
    }
    lifts.state(st.have_lift_normal, st.lift_normal);
  }
}

}  // namespace mamm::motion
