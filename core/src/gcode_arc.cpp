// G2/G3 geometry: centre from I J K or R, radius check, sweep, helix rise, extent.
#include <cmath>
#include <cstdio>
#include <numbers>

#include "toolpath_detail.hpp"

namespace quell {

Eigen::Vector3d ArcGeometry::at(double fraction) const {
  const double phi = start_angle + sweep * fraction;
  return center + radius * (std::cos(phi) * u + std::sin(phi) * v) + w * (rise * fraction);
}

double ArcGeometry::length() const {
  return std::hypot(radius * sweep, rise);
}

namespace detail {
namespace {

constexpr double kTwoPi = 2 * std::numbers::pi;

struct PlaneAxes {
  Eigen::Vector3d u, v, w;
};

PlaneAxes plane_axes(ArcPlane plane) {
  const Eigen::Vector3d x = Eigen::Vector3d::UnitX(), y = Eigen::Vector3d::UnitY(),
                        z = Eigen::Vector3d::UnitZ();
  switch (plane) {
    case ArcPlane::kXY:
      return {x, y, z};
    case ArcPlane::kZX:
      return {z, x, y};
    case ArcPlane::kYZ:
      return {y, z, x};
  }
  return {x, y, z};
}

/// Angle in (0, 2 pi] from `from` to `to` counter-clockwise; 2 pi when they are equal.
double ccw_angle(double from, double to) {
  double d = std::fmod(to - from, kTwoPi);
  if (d <= 0) d += kTwoPi;
  return d;
}

}  // namespace

std::string format_mm(double value) {
  char buffer[32];
  std::snprintf(buffer, sizeof buffer, "%.6g", value);
  return buffer;
}

ArcGeometry make_arc(const ArcRequest& request) {
  const PlaneAxes axes = plane_axes(request.plane);
  const char* word = request.clockwise ? "G2" : "G3";
  const Eigen::Vector2d s(request.start.dot(axes.u), request.start.dot(axes.v));
  const Eigen::Vector2d e(request.end.dot(axes.u), request.end.dot(axes.v));
  const double chord = (e - s).norm();
  Eigen::Vector2d c;
  if (request.center_offset) {
    const Eigen::Vector3d& o = *request.center_offset;
    c = s + Eigen::Vector2d(o.dot(axes.u), o.dot(axes.v));
    const double r0 = (s - c).norm();
    const double r1 = (e - c).norm();
    if (r0 <= 0) throw ArcProblem{word, "the centre is the start point (radius 0)"};
    const double miss = std::abs(r1 - r0);
    if (miss > request.tolerance_mm && miss > request.relative_tolerance * r0) {
      throw ArcProblem{word, "radius to the end point (" + format_mm(r1) +
                                 " mm) differs from the radius to the start (" + format_mm(r0) +
                                 " mm) by " + format_mm(miss) + " mm; allowed " +
                                 format_mm(request.tolerance_mm) + " mm or " +
                                 format_mm(request.relative_tolerance * 100) + " %"};
    }
    if (chord > 0) {  // centre onto the bisector, so both radii are equal
      const Eigen::Vector2d m = 0.5 * (s + e);
      const Eigen::Vector2d d = (e - s) / chord;
      const Eigen::Vector2d off = c - m;
      c = m + (off - off.dot(d) * d);
    }
  } else {
    const double r = *request.radius;
    if (chord == 0) throw ArcProblem{"R", "an R-form arc cannot be a full circle (use I J K)"};
    const double half = 0.5 * chord;
    if (std::abs(r) < half - request.tolerance_mm) {
      throw ArcProblem{"R", "radius " + format_mm(std::abs(r)) +
                                " mm is less than half the distance to the end point (" +
                                format_mm(half) + " mm)"};
    }
    const double h = std::sqrt(std::max(0.0, r * r - half * half));
    const Eigen::Vector2d d = (e - s) / chord;
    const Eigen::Vector2d right(d.y(), -d.x());
    const double side = (request.clockwise == (r > 0)) ? 1.0 : -1.0;
    c = 0.5 * (s + e) + side * h * right;
  }
  ArcGeometry arc;
  arc.u = axes.u;
  arc.v = axes.v;
  arc.w = axes.w;
  arc.radius = (s - c).norm();
  arc.start_angle = std::atan2(s.y() - c.y(), s.x() - c.x());
  const double end_angle = std::atan2(e.y() - c.y(), e.x() - c.x());
  const bool full = chord <= 1e-12 * std::max(1.0, arc.radius);
  double sweep = full ? kTwoPi
                      : (request.clockwise ? ccw_angle(end_angle, arc.start_angle)
                                           : ccw_angle(arc.start_angle, end_angle));
  sweep += kTwoPi * (request.turns - 1);
  arc.sweep = request.clockwise ? -sweep : sweep;
  arc.rise = (request.end - request.start).dot(axes.w);
  arc.center = c.x() * axes.u + c.y() * axes.v + request.start.dot(axes.w) * axes.w;
  return arc;
}

std::pair<double, double> arc_extent(const ArcGeometry& arc, int axis) {
  const double a = arc.at(0)(axis), b = arc.at(1)(axis);
  double lo = std::min(a, b), hi = std::max(a, b);
  const double ui = arc.u(axis), vi = arc.v(axis);
  const double amplitude = arc.radius * std::hypot(ui, vi);
  if (amplitude == 0) return {lo, hi};
  const double peak = std::atan2(vi, ui);  // the coordinate is largest at this angle
  const double from = arc.sweep > 0 ? arc.start_angle : arc.start_angle + arc.sweep;
  const double span = std::abs(arc.sweep);
  for (const double target : {peak, peak + std::numbers::pi}) {
    double d = std::fmod(target - from, kTwoPi);
    if (d < 0) d += kTwoPi;
    if (d <= span) {
      const double value =
          arc.center(axis) + arc.radius * (std::cos(target) * ui + std::sin(target) * vi);
      lo = std::min(lo, value);
      hi = std::max(hi, value);
    }
  }
  return {lo, hi};
}

}  // namespace detail
}  // namespace quell
