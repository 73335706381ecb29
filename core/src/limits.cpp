// Kinematic limit rows for the QP. Constraint ids encode (limit, sign, sample).
#include "quell/limits.hpp"

#include <cstdio>

#include "band_search.hpp"
#include "quell/filter.hpp"

namespace quell {

struct KinematicLimitConstraints::CommandBands {
  std::vector<std::vector<detail::BandGroup>> groups;  // per command limit
  std::vector<Eigen::MatrixXd> bounds;
  std::vector<std::size_t> limit;  // index into limits_ per band
  detail::BandedLimitSearch search;
};

KinematicLimitConstraints::KinematicLimitConstraints(const SampledBasis& basis,
                                                     const LinearSystem& plant,
                                                     const Limits& limits, double sample_time_s,
                                                     long first_sample)
    : basis_(basis), plant_(plant), ts_(sample_time_s), first_sample_(first_sample) {
  for (int r = 1; r <= 3; ++r) {
    if (limits.command.by_order[r - 1])
      limits_.push_back({false, r, *limits.command.by_order[r - 1]});
    if (limits.output.by_order[r - 1]) limits_.push_back({true, r, *limits.output.by_order[r - 1]});
  }
  // Command rows are N_r's banded rows: grouped by knot span once, searched by drift bound.
  bands_ = std::make_unique<CommandBands>();
  bands_->groups.reserve(limits_.size());  // the search keeps pointers into these
  bands_->bounds.reserve(limits_.size());
  for (std::size_t l = 0; l < limits_.size(); ++l) {
    if (limits_[l].output) continue;
    const BandedMatrix& Nr = basis_.N(limits_[l].order);
    auto& groups = bands_->groups.emplace_back();
    auto& bound = bands_->bounds.emplace_back();
    detail::group_band_rows(
        Nr.rows(), Nr.width, [&](long k) { return Nr.first_col[k]; },
        [&](long k) { return Nr.first_col[k]; }, Nr.values.data(), Nr.width, true, groups, bound);
    bands_->search.add(
        {Nr.values.data(), Nr.width, true, Nr.width, &groups, &bound, nullptr, limits_[l].value});
    bands_->limit.push_back(l);
  }
}

KinematicLimitConstraints::~KinematicLimitConstraints() = default;

long KinematicLimitConstraints::id(std::size_t limit, bool upper, long sample) const {
  return (static_cast<long>(limit) * 2 + (upper ? 0 : 1)) * basis_.N(0).rows() + sample;
}

Eigen::VectorXd KinematicLimitConstraints::signal(const Limit& limit,
                                                  const Eigen::VectorXd& p) const {
  const Eigen::VectorXd command = basis_.N(limit.order) * p;  // N_r p (Eq. 7)
  return limit.output ? simulate(plant_, command) : command;  // N~_r p = G N_r p
}

long KinematicLimitConstraints::most_violated(const Eigen::VectorXd& p, double tolerance) {
  long worst_id = -1;
  double worst = tolerance;
  for (std::size_t l = 0; l < limits_.size(); ++l) {
    if (!limits_[l].output) continue;
    // Output rows are dense (G N_r p): one simulation per limit gives them all.
    const Eigen::VectorXd s = signal(limits_[l], p);
    Eigen::Index k = 0;
    const double excess = (s.cwiseAbs().maxCoeff(&k) - limits_[l].value) / limits_[l].value;
    if (excess > worst) worst = excess, worst_id = id(l, s(k) > 0, k);
  }
  detail::BandedLimitSearch::Hit hit;
  if (bands_->search.search(p.data(), worst, hit))
    worst_id = id(bands_->limit[hit.band], hit.upper, hit.row);
  return worst_id;
}

LinearConstraint KinematicLimitConstraints::constraint(long id) {
  const long rows = basis_.N(0).rows();
  const long k = id % rows;
  const bool upper = (id / rows) % 2 == 0;
  const Limit& limit = limits_[id / rows / 2];
  const BandedMatrix& Nr = basis_.N(limit.order);
  Eigen::VectorXd row = Eigen::VectorXd::Zero(Nr.cols);
  if (limit.output) {
    // Row k of G N_r is N_r^T G^T e_k: one adjoint pass of a unit impulse.
    Eigen::VectorXd e = Eigen::VectorXd::Zero(rows);
    e(k) = 1.0;
    row = Nr.transpose_times(simulate_adjoint(plant_, e));
  } else {
    row.segment(Nr.first_col[k], Nr.width) = Nr.values.row(k).transpose();
  }
  // upper: -row p >= -L; lower: row p >= -L.
  return {upper ? Eigen::VectorXd(-row) : row, -limit.value};
}

std::string KinematicLimitConstraints::describe(long id) const {
  const long rows = basis_.N(0).rows();
  const long k = id % rows;
  const Limit& limit = limits_[id / rows / 2];
  static const char* names[] = {"velocity", "acceleration", "jerk"};
  char buf[200];
  std::snprintf(buf, sizeof buf, "limits.%s.%s (%g) at t = %.6g s (sample %ld)",
                limit.output ? "output" : "command", names[limit.order - 1], limit.value,
                (k + first_sample_) * ts_, k + first_sample_);
  return buf;
}

double KinematicLimitConstraints::worst_ratio(const Eigen::VectorXd& p) const {
  double worst = 0;
  for (const Limit& limit : limits_)
    worst = std::max(worst, signal(limit, p).cwiseAbs().maxCoeff() / limit.value);
  return worst;
}

}  // namespace quell
