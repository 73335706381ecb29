// Toolpath moves -> planned segments: merging, corner blends, per-axis bounds, junctions.
#include <algorithm>
#include <cmath>
#include <limits>
#include <numbers>
#include <set>

#include "path_segments.hpp"

namespace quell::detail {
namespace {

constexpr double kInf = std::numeric_limits<double>::infinity();
/// Below this a length is zero and two unit tangents are the same, mm and 1.
constexpr double kTinyLength = 1e-9;
constexpr double kTinyAngle = 1e-9;

Eigen::Vector3d xyz(const ToolpathPoint& p) {
  return {p[0], p[1], p[2]};
}

/// The moves as segments: zero-length moves dropped (they map to the previous segment).
std::vector<PathSegment> raw_segments(const Toolpath& path, const MachineKinematics& machine) {
  std::vector<PathSegment> out;
  const double rapid = machine.rapid_feed_mm_s > 0 ? machine.rapid_feed_mm_s : kInf;
  for (std::size_t i = 0; i < path.moves.size(); ++i) {
    const ToolpathMove& m = path.moves[i];
    PathSegment s;
    s.move = i;
    s.e0 = m.start[3];
    s.e1 = m.end[3];
    s.feed = m.kind == MoveKind::kRapid ? rapid : m.feed_mm_s;
    if (m.kind == MoveKind::kDwell) {
      s.type = SegmentType::kDwell;
      s.dwell_s = m.dwell_s;
      s.p0 = s.p1 = xyz(m.start);
      out.push_back(s);
      continue;
    }
    s.p0 = xyz(m.start);
    s.p1 = xyz(m.end);
    if (m.kind == MoveKind::kArc) {
      s.type = SegmentType::kArc;
      s.arc = m.arc;
      s.length = m.arc->length();
    } else {
      s.length = (s.p1 - s.p0).norm();
      if (s.length <= kTinyLength) {
        s.length = std::abs(s.e1 - s.e0);
        if (s.length <= kTinyLength) continue;  // nothing moves
        s.type = SegmentType::kExtrude;
      }
    }
    out.push_back(s);
  }
  return out;
}

/// Runs of short feed lines whose vertices all lie within the tolerance of the run's chord
/// become one line (not across a passthrough command: it is due at its vertex).
std::vector<PathSegment> merge_short_lines(std::vector<PathSegment> in, const Toolpath& path,
                                           const MachineKinematics& machine, std::size_t& merged) {
  std::set<std::size_t> pinned;  // moves a passthrough command stands before
  for (const PassthroughCommand& c : path.passthrough) pinned.insert(c.before_move);
  const auto mergeable = [&](const PathSegment& s) {
    return s.type == SegmentType::kLine && s.length < machine.merge_length_mm &&
           path.moves[s.move].kind == MoveKind::kLinear;
  };
  std::vector<PathSegment> out;
  std::size_t i = 0;
  while (i < in.size()) {
    std::size_t j = i;  // the run is in[i..j]
    if (mergeable(in[i])) {
      while (j + 1 < in.size() && mergeable(in[j + 1]) && in[j + 1].feed == in[i].feed &&
             !pinned.count(in[j + 1].move)) {
        const Eigen::Vector3d a = in[i].p0, b = in[j + 1].p1;
        const double chord = (b - a).norm();
        if (chord <= kTinyLength) break;
        bool within = true;
        for (std::size_t k = i; k <= j && within; ++k) {
          const Eigen::Vector3d p = in[k].p1;
          const double t = std::clamp((p - a).dot(b - a) / (chord * chord), 0.0, 1.0);
          const double e = in[i].e0 + t * (in[j + 1].e1 - in[i].e0);
          within = (a + t * (b - a) - p).norm() <= machine.merge_tolerance_mm &&
                   std::abs(e - in[k].e1) <= machine.merge_tolerance_mm;
        }
        if (!within) break;
        ++j;
      }
    }
    PathSegment s = in[i];
    if (j > i) {
      s.p1 = in[j].p1;
      s.e1 = in[j].e1;
      s.move = in[j].move;
      s.length = (s.p1 - s.p0).norm();
      merged += j - i;
    }
    out.push_back(s);
    i = j + 1;
  }
  return out;
}

/// The junction-deviation blend of the corner between lines a and b (path_planner.hpp), or
/// nullopt for a straight junction or a reversal. Trims a's end and b's start.
std::optional<PathSegment> corner_blend(PathSegment& a, PathSegment& b, double a_length,
                                        double b_length, double delta) {
  const Eigen::Vector3d ta = (a.p1 - a.p0).normalized(), tb = (b.p1 - b.p0).normalized();
  const double cos_phi = std::clamp(ta.dot(tb), -1.0, 1.0);
  const double phi = std::acos(cos_phi);  // turning angle; theta = pi - phi
  if (phi <= kTinyAngle || phi >= std::numbers::pi - 1e-6 || delta <= 0) return std::nullopt;
  const double sin_half_theta = std::cos(phi / 2);
  double radius = delta * sin_half_theta / (1 - sin_half_theta);
  double tangent_length = radius * std::tan(phi / 2);
  const double budget = 0.5 * std::min(a_length, b_length);
  if (tangent_length > budget) {  // not room for the full blend: a tighter one
    tangent_length = budget;
    radius = tangent_length / std::tan(phi / 2);
  }
  const Eigen::Vector3d corner = a.p1;
  const double ea = a.e0 + (a.e1 - a.e0) * (a.length - tangent_length) / a.length;
  const double eb = b.e0 + (b.e1 - b.e0) * tangent_length / b.length;
  PathSegment blend;
  blend.type = SegmentType::kArc;
  blend.blend = true;
  blend.move = a.move;
  blend.feed = std::min(a.feed, b.feed);
  blend.p0 = corner - ta * tangent_length;
  blend.p1 = corner + tb * tangent_length;
  blend.e0 = ea;
  blend.e1 = eb;
  const Eigen::Vector3d inward = (tb - ta).normalized();
  const Eigen::Vector3d center = corner + inward * (radius / std::cos(phi / 2));
  ArcGeometry arc;
  arc.center = center;
  arc.radius = radius;
  arc.u = (blend.p0 - center).normalized();
  arc.v = ta;
  arc.w = arc.u.cross(arc.v);
  arc.start_angle = 0;
  arc.sweep = phi;
  arc.rise = 0;
  blend.arc = arc;
  blend.length = arc.length();
  a.p1 = blend.p0;
  a.e1 = ea;
  a.length -= tangent_length;
  b.p0 = blend.p1;
  b.e0 = eb;
  b.length -= tangent_length;
  return blend;
}

/// True when the machine waits between moves a and b (a < wait <= b): the plan stops there.
bool waits_between(const std::set<std::size_t>& waits, std::size_t a, std::size_t b) {
  const auto next = waits.upper_bound(a);
  return next != waits.end() && *next <= b;
}

std::vector<PathSegment> blend_corners(std::vector<PathSegment> in, double delta,
                                       const std::set<std::size_t>& waits, std::size_t& blends) {
  std::vector<double> original(in.size());
  for (std::size_t i = 0; i < in.size(); ++i) original[i] = in[i].length;
  std::vector<PathSegment> out;
  for (std::size_t i = 0; i < in.size(); ++i) {
    if (i > 0 && in[i - 1].type == SegmentType::kLine && in[i].type == SegmentType::kLine &&
        !waits_between(waits, in[i - 1].move, in[i].move)) {
      PathSegment& previous = out.back();
      if (auto blend = corner_blend(previous, in[i], original[i - 1], original[i], delta)) {
        out.push_back(*blend);
        ++blends;
      }
    }
    out.push_back(in[i]);
  }
  // A line whose two blends took all of it (each may take half): the blends meet tangentially.
  std::erase_if(out, [](const PathSegment& s) {
    return s.type == SegmentType::kLine && s.length <= kTinyLength;
  });
  return out;
}

/// T_i, N_i and the speed cap of a segment.
void set_bounds(PathSegment& s, const MachineKinematics& machine) {
  s.tangent.fill(0);
  s.curvature.fill(0);
  if (s.type == SegmentType::kDwell) return;
  if (s.type == SegmentType::kExtrude) {
    s.tangent[3] = 1;
  } else {
    if (s.type == SegmentType::kLine) {
      const Eigen::Vector3d t = (s.p1 - s.p0) / (s.p1 - s.p0).norm();
      for (int i = 0; i < 3; ++i) s.tangent[i] = std::abs(t(i));
    } else {
      const ArcGeometry& arc = *s.arc;
      const double turn = std::abs(arc.sweep) / s.length;  // d(phi)/ds
      for (int i = 0; i < 3; ++i) {
        const double in_plane = std::hypot(arc.u(i), arc.v(i));
        s.tangent[i] =
            arc.radius * turn * in_plane + std::abs(arc.rise) / s.length * std::abs(arc.w(i));
        s.curvature[i] = arc.radius * turn * turn * in_plane;
      }
    }
    s.tangent[3] = std::abs(s.e1 - s.e0) / s.length;
  }
  s.cap = s.feed;
  for (int i = 0; i < kToolpathAxes; ++i) {
    const AxisKinematics& k = machine.axes[i];
    if (s.tangent[i] > 0) s.cap = std::min(s.cap, k.velocity / s.tangent[i]);
    if (s.curvature[i] > 0) s.cap = std::min(s.cap, std::sqrt(k.acceleration / s.curvature[i]));
  }
}

/// Speed limit at the junction between a and b: 0 at E-only moves, dwells and reversals;
/// otherwise the jump of each axis' velocity there (T_i jumps) is kept to half of what its
/// acceleration allows in one sample, a_i Ts / 2 (the other half is left to the path's own
/// acceleration, which is halved within a zone around such a junction).
double junction_limit(const PathSegment& a, const PathSegment& b, const MachineKinematics& m,
                      bool& jump) {
  jump = false;
  if (a.type == SegmentType::kDwell || b.type == SegmentType::kDwell ||
      a.type == SegmentType::kExtrude || b.type == SegmentType::kExtrude)
    return 0;
  const auto da = a.direction(a.length), db = b.direction(0);
  const Eigen::Vector3d ta(da[0], da[1], da[2]), tb(db[0], db[1], db[2]);
  if (ta.dot(tb) <= -1 + 1e-9) return 0;  // reversal
  double limit = std::min(a.cap, b.cap);
  for (int i = 0; i < kToolpathAxes; ++i) {
    const double step = std::abs(db[i] - da[i]);
    if (step <= 1e-12) continue;
    jump = true;
    limit = std::min(limit, 0.5 * m.axes[i].acceleration * m.sample_time_s / step);
  }
  return limit;
}

}  // namespace

Eigen::Vector3d PathSegment::position(double s) const {
  const double f = length > 0 ? std::clamp(s / length, 0.0, 1.0) : 0.0;
  switch (type) {
    case SegmentType::kLine:
      return p0 + f * (p1 - p0);
    case SegmentType::kArc:
      return arc->at(f);
    default:
      return p0;
  }
}

double PathSegment::extruder(double s) const {
  const double f = length > 0 ? std::clamp(s / length, 0.0, 1.0) : 0.0;
  return e0 + f * (e1 - e0);
}

std::array<double, kToolpathAxes> PathSegment::direction(double s) const {
  std::array<double, kToolpathAxes> d{};
  if (type == SegmentType::kDwell || length <= 0) return d;
  if (type == SegmentType::kExtrude) {
    d[3] = e1 >= e0 ? 1 : -1;
    return d;
  }
  Eigen::Vector3d t;
  if (type == SegmentType::kLine) {
    t = (p1 - p0) / (p1 - p0).norm();
  } else {
    const double f = std::clamp(s / length, 0.0, 1.0);
    const double phi = arc->start_angle + arc->sweep * f;
    t = (arc->radius * arc->sweep * (-std::sin(phi) * arc->u + std::cos(phi) * arc->v) +
         arc->rise * arc->w) /
        length;
  }
  for (int i = 0; i < 3; ++i) d[i] = t(i);
  d[3] = (e1 - e0) / length;
  return d;
}

std::vector<PathSegment> build_segments(const Toolpath& path, const MachineKinematics& machine,
                                        PlannedToolpath& plan) {
  std::vector<PathSegment> segments = raw_segments(path, machine);
  segments = merge_short_lines(std::move(segments), path, machine, plan.merged_moves);
  // The plan stops where the machine waits (M109, G28, ...: PassthroughCommand::waits).
  std::set<std::size_t> waits;
  for (const PassthroughCommand& c : path.passthrough)
    if (c.waits) waits.insert(c.before_move);
  segments = blend_corners(std::move(segments), machine.junction_deviation_mm, waits, plan.blends);
  for (PathSegment& s : segments) set_bounds(s, machine);
  double max_acceleration = 0;
  for (const AxisKinematics& k : machine.axes)
    max_acceleration = std::max(max_acceleration, k.acceleration);
  const double ts = machine.sample_time_s;
  for (std::size_t i = 0; i < segments.size(); ++i) {
    PathSegment& b = segments[i];
    if (i == 0) {
      b.entry_limit = 0;
      ++plan.stops;
      continue;
    }
    PathSegment& a = segments[i - 1];
    bool jump = false;
    b.entry_limit = junction_limit(a, b, machine, jump);
    if (waits_between(waits, a.move, b.move)) {
      b.entry_limit = 0;
      jump = false;
    }
    if (b.entry_limit == 0) ++plan.stops;
    if (jump) {  // two samples either side at half acceleration
      const double zone = 2 * ts * b.entry_limit + 2 * max_acceleration * ts * ts;
      a.end_zone = std::min(zone, 0.5 * a.length);
      b.start_zone = std::min(zone, 0.5 * b.length);
    }
  }
  plan.segments = segments.size();
  return segments;
}

}  // namespace quell::detail
