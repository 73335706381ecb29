// The feed profile: a grid in arc length, forward and backward passes, sampling in time.
#include <algorithm>
#include <cmath>
#include <limits>

#include "path_segments.hpp"

namespace quell::detail {
namespace {

constexpr double kInf = std::numeric_limits<double>::infinity();

/// One cell of the grid: [s0, s0 + length] of segment `segment`, at constant path
/// acceleration, `scale` of the axes' acceleration allowed.
struct Cell {
  std::size_t segment = 0;
  double s0 = 0;      ///< start within the segment, mm
  double length = 0;  ///< mm
  double scale = 1;
};

struct Grid {
  std::vector<Cell> cells;
  std::vector<double> vmax;                    ///< at the points, cells.size() + 1
  std::vector<double> pause;                   ///< dwell at the points, s
  std::vector<std::size_t> segment_end_point;  ///< per segment, its last point
};

void add_cells(Grid& grid, std::size_t index, const PathSegment& s, double from, double to,
               double scale, double ds) {
  const double span = to - from;
  if (span <= 0) return;
  const int n = std::max(1, static_cast<int>(std::ceil(span / ds)));
  for (int k = 0; k < n; ++k) {
    grid.cells.push_back(
        {.segment = index, .s0 = from + span * k / n, .length = span / n, .scale = scale});
    grid.vmax.push_back(s.cap);
    grid.pause.push_back(0);
  }
}

Grid make_grid(const std::vector<PathSegment>& segments, double ts) {
  Grid grid;
  grid.vmax.push_back(0);
  grid.pause.push_back(0);
  for (std::size_t i = 0; i < segments.size(); ++i) {
    const PathSegment& s = segments[i];
    const std::size_t junction = grid.vmax.size() - 1;
    grid.vmax[junction] = std::min(grid.vmax[junction], s.entry_limit);
    if (s.type == SegmentType::kDwell) {
      grid.pause[junction] += s.dwell_s;
      grid.vmax[junction] = 0;
      grid.segment_end_point.push_back(junction);
      continue;
    }
    // Cells of about one sample's travel at the cap, at least two per segment so that a
    // segment between two stops can move.
    const double ds = std::max(s.length / 2, 1e-12);
    const double step = std::min(ds, std::max(s.cap * ts, s.length * 1e-6));
    const double a = std::min(s.start_zone, s.length), b = std::max(a, s.length - s.end_zone);
    add_cells(grid, i, s, 0, a, 0.5, step);
    add_cells(grid, i, s, a, b, 1.0, step);
    add_cells(grid, i, s, b, s.length, 0.5, step);
    grid.vmax.back() = s.cap;  // the segment's end point: the next junction lowers it
    grid.segment_end_point.push_back(grid.vmax.size() - 1);
  }
  grid.vmax.back() = 0;  // the path ends at rest
  return grid;
}

/// Highest speed at the far end of a cell entered at v0 (forward or backward alike).
double reach(double v0, const Cell& cell, const PathSegment& s, const MachineKinematics& m) {
  double v2 = kInf;
  for (int i = 0; i < kToolpathAxes; ++i) {
    const double t = s.tangent[i];
    if (t <= 0) continue;
    const double a = cell.scale * m.axes[i].acceleration;
    // (v1^2 - v0^2) / (2 ds) <= (a - N_i v1^2) / T_i, solved for v1^2.
    v2 = std::min(v2,
                  (v0 * v0 + 2 * cell.length * a / t) / (1 + 2 * cell.length * s.curvature[i] / t));
  }
  return std::sqrt(v2);
}

}  // namespace

void sample_profile(const std::vector<PathSegment>& segments, const Toolpath& path,
                    const MachineKinematics& machine, PlannedToolpath& plan) {
  const double ts = machine.sample_time_s;
  const Grid grid = make_grid(segments, ts);
  const std::size_t cells = grid.cells.size();
  std::vector<double> v = grid.vmax;
  for (std::size_t k = 0; k < cells; ++k) {
    const Cell& c = grid.cells[k];
    v[k + 1] = std::min(v[k + 1], reach(v[k], c, segments[c.segment], machine));
  }
  for (std::size_t k = cells; k-- > 0;) {
    const Cell& c = grid.cells[k];
    v[k] = std::min(v[k], reach(v[k + 1], c, segments[c.segment], machine));
  }
  // Time at each point (arrival; a pause adds after it).
  std::vector<double> t(cells + 1, 0.0);
  double clock = 0;
  for (std::size_t k = 0; k < cells; ++k) {
    clock += grid.pause[k];
    t[k] = clock;
    const double sum = v[k] + v[k + 1];
    clock += sum > 0 ? 2 * grid.cells[k].length / sum : kInf;
  }
  clock += grid.pause[cells];
  t[cells] = clock;
  if (!std::isfinite(clock)) {
    throw InvalidInput("", "the feed profile did not converge (a segment cannot be traversed)");
  }
  plan.duration_s = clock;
  const double count = std::ceil(clock / ts - 1e-9) + 1;
  if (count > static_cast<double>(machine.max_samples)) {
    throw TooManySamples("", "the plan takes " + std::to_string(clock) + " s, " +
                                 std::to_string(static_cast<std::size_t>(count)) + " samples at " +
                                 std::to_string(ts) + " s; at most " +
                                 std::to_string(machine.max_samples) + " samples are accepted");
  }
  const auto samples = static_cast<Eigen::Index>(count);
  for (auto& axis : plan.position) axis.resize(samples);
  plan.path_speed.resize(samples);
  std::size_t k = 0;  // the cell (or point k's pause) sample n falls in
  Eigen::Vector3d start(path.start[0], path.start[1], path.start[2]);
  double e_start = path.start[3];
  if (!segments.empty() && segments.front().type != SegmentType::kDwell) {
    start = segments.front().position(0);
    e_start = segments.front().extruder(0);
  }
  for (Eigen::Index n = 0; n < samples; ++n) {
    const double time = std::min(static_cast<double>(n) * ts, clock);
    while (k < cells && t[k + 1] - grid.pause[k + 1] < time) ++k;
    Eigen::Vector3d p = start;
    double e = e_start, speed = 0;
    if (cells > 0) {
      const Cell& c = grid.cells[std::min(k, cells - 1)];
      const PathSegment& s = segments[c.segment];
      const double tau = std::max(0.0, time - t[k]);
      const double v0 = v[k], v1 = v[k + 1];
      const double a = (v1 * v1 - v0 * v0) / (2 * c.length);
      const double dt = 2 * c.length / (v0 + v1);
      double along = c.length, u = v1;
      if (k < cells && tau < dt) {
        along = std::min(c.length, v0 * tau + 0.5 * a * tau * tau);
        u = v0 + a * tau;
      }
      const double local = c.s0 + along;
      if (s.type == SegmentType::kExtrude) {
        p = s.p0;
        e = s.e0 + (s.e1 >= s.e0 ? local : -local);
      } else {
        p = s.position(local);
        e = s.extruder(local);
      }
      speed = k < cells ? u : 0;
    }
    for (int i = 0; i < 3; ++i) plan.position[i](n) = p(i);
    plan.position[3](n) = e;
    plan.path_speed(n) = speed;
  }
  // When each source move ends: the end of its last segment (moves without one: the previous).
  std::vector<double> move_end(path.moves.size(), 0.0);
  for (std::size_t i = 0; i < segments.size(); ++i) {
    const std::size_t point = grid.segment_end_point[i];  // its departure minus a later dwell
    const bool dwell = segments[i].type == SegmentType::kDwell;
    move_end[segments[i].move] = dwell ? t[point] : t[point] - grid.pause[point];
  }
  plan.move_end_sample.assign(path.moves.size(), 0);
  double last = 0;
  for (std::size_t i = 0; i < path.moves.size(); ++i) {
    last = std::max(last, move_end[i]);
    plan.move_end_sample[i] = static_cast<std::size_t>(std::ceil(last / ts - 1e-9));
  }
}

}  // namespace quell::detail
