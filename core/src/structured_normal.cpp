// Stage form of the full look-ahead normal matrix and its O(n) factorization (see the header).
#include "structured_normal.hpp"

#include <algorithm>
#include <cmath>
#include <limits>
#include <map>

namespace quell::detail {
namespace {

constexpr int kProgressBlock = 256;  // stages between progress/cancel checks

/// Whether stage rows [a, a + h) and [b, b + h) carry the same basis values in every term, to
/// rounding. The basis is evaluated at xi = k / E, so shifted copies differ by about
/// 0.2 eps E / h (measured: 1.7e-14, 2.6e-13, 2.2e-12 at E / h = 500, 5000, 50000); a fixed
/// 1e-12 (gram.cpp) would give every span of a 10^7-sample job a shape of its own.
bool same_rows(const std::vector<const BandedMatrix*>& bases, int a, int b, int h) {
  const double E = bases.front()->rows();
  const double tolerance =
      std::max(1e-12, 4 * std::numeric_limits<double>::epsilon() * E / std::max(h, 1));
  for (const BandedMatrix* N : bases)
    for (int k = 0; k < h; ++k)
      for (int i = 0; i < N->width; ++i)
        if (std::abs(N->values(a + k, i) - N->values(b + k, i)) > tolerance) return false;
  return true;
}

Eigen::MatrixXd matrix_power(const Eigen::MatrixXd& A, int h) {
  Eigen::MatrixXd result = Eigen::MatrixXd::Identity(A.rows(), A.cols()), base = A;
  for (int e = h; e > 0; e >>= 1) {
    if (e & 1) result = (result * base).eval();
    if (e > 1) base = (base * base).eval();
  }
  return result;
}

/// Hager's 1-norm estimate with Higham's extra test vector, for a symmetric operator.
template <class Apply>
double one_norm_estimate(Eigen::Index n, const Apply& apply) {
  Eigen::VectorXd x = Eigen::VectorXd::Constant(n, 1.0 / static_cast<double>(n));
  double estimate = 0;
  for (int it = 0; it < 5; ++it) {
    const Eigen::VectorXd y = apply(x);
    estimate = std::max(estimate, y.lpNorm<1>());
    const Eigen::VectorXd sign = y.unaryExpr([](double v) { return v >= 0 ? 1.0 : -1.0; });
    const Eigen::VectorXd z = apply(sign);
    Eigen::Index j = 0;
    const double zmax = z.cwiseAbs().maxCoeff(&j);
    if (zmax <= z.dot(x)) break;
    x.setZero();
    x(j) = 1;
  }
  Eigen::VectorXd alt(n);
  for (Eigen::Index i = 0; i < n; ++i)
    alt(i) = (i % 2 ? -1.0 : 1.0) * (1.0 + static_cast<double>(i) / std::max<double>(1, n - 1));
  const Eigen::VectorXd y = apply(alt);
  return std::max(estimate, 2.0 * y.lpNorm<1>() / (3.0 * static_cast<double>(n)));
}

}  // namespace

bool structured_form_applies(const std::vector<TrackingTerm>& terms) {
  const BandedMatrix* first = nullptr;
  for (const TrackingTerm& t : terms) {
    if (t.weight == 0.0) continue;
    if (!first) {
      first = t.basis;
      if (first->cols <= first->width - 1 || first->rows() == 0) return false;
      continue;
    }
    if (t.basis->first_col != first->first_col || t.basis->width != first->width) return false;
  }
  return first != nullptr;
}

StructuredNormal::StructuredNormal(const LinearSystem& plant,
                                   const std::vector<TrackingTerm>& terms,
                                   const std::function<bool(double)>& progress) {
  if (!build_stages(plant, terms, progress)) return;
  compute_diagonal();
  scale_from_diagonal();
  if (!factor(progress)) return;
  rcond_ = estimate_rcond();
  ok_ = std::isfinite(rcond_) && rcond_ >= kMinReciprocalCondition;
}

void StructuredNormal::scale_from_diagonal() {
  d_.resize(n_);
  for (Eigen::Index j = 0; j < n_; ++j) d_(j) = diag_(j) > 0 ? 1.0 / std::sqrt(diag_(j)) : 1.0;
}

bool StructuredNormal::refactor(const Eigen::MatrixXd& stage_terms, bool estimate_condition) {
  terms_ = stage_terms;
  compute_diagonal();
  scale_from_diagonal();
  ok_ = factor({});
  if (ok_ && estimate_condition) {
    rcond_ = estimate_rcond();
    ok_ = std::isfinite(rcond_) && rcond_ >= kMinReciprocalCondition;
  } else if (!ok_ && estimate_condition) {
    rcond_ = 0;
  }
  return ok_;
}

Eigen::VectorXd StructuredNormal::multiply_with_terms(const Eigen::VectorXd& p) const {
  Eigen::VectorXd out = multiply(p);
  const int w = m_ + 1;
  if (terms_.size() > 0)
    for (int g = 0; g < G_; ++g)
      out.segment(g, w).noalias() +=
          Eigen::Map<const Eigen::MatrixXd>(terms_.col(g).data(), w, w) * p.segment(g, w);
  return out;
}

bool StructuredNormal::build_stages(const LinearSystem& plant,
                                    const std::vector<TrackingTerm>& terms,
                                    const std::function<bool(double)>& progress) {
  std::vector<const BandedMatrix*> bases;
  std::vector<double> w2;
  for (const TrackingTerm& t : terms) {
    if (t.weight == 0.0) continue;
    bases.push_back(t.basis);
    w2.push_back(t.weight * t.weight);
  }
  const BandedMatrix& N0 = *bases.front();
  const int nx = plant.order(), w = N0.width, T = static_cast<int>(bases.size());
  n_ = N0.cols;
  m_ = w - 1;
  S_ = T * nx;
  nz_ = S_ + m_;
  dx_ = nz_ + 1;
  G_ = static_cast<int>(n_) - m_;
  // Stage g: the rows whose first column is g (first_col is non-decreasing; a span without
  // samples is a stage without cost).
  std::vector<int> begin(G_ + 1, 0);
  for (int k = 0; k < N0.rows(); ++k) ++begin[N0.first_col[k] + 1];
  for (int g = 0; g < G_; ++g) begin[g + 1] += begin[g];
  std::map<int, Eigen::MatrixXd> powers;  // A^h per span length
  shape_of_.assign(G_, 0);
  Eigen::MatrixXd O, F, Sx;
  for (int g = 0; g < G_; ++g) {
    if (progress && g % kProgressBlock == 0 && !progress(0.3 * g / G_)) {
      cancelled_ = true;
      return false;
    }
    const int a = begin[g], h = begin[g + 1] - a;
    if (g > 0 && h == begin[g] - begin[g - 1] && same_rows(bases, a, begin[g - 1], h)) {
      shape_of_[g] = shape_of_[g - 1];
      continue;
    }
    shape_of_[g] = static_cast<int>(shapes_.size());
    Shape& sh = shapes_.emplace_back();
    sh.W = Eigen::MatrixXd::Zero(dx_, dx_);
    sh.M = Eigen::MatrixXd::Zero(nz_, dx_);
    auto power = powers.find(h);
    if (power == powers.end()) power = powers.emplace(h, matrix_power(plant.A, h)).first;
    // Free response of each unit state over the span, C A^k: shared by the terms.
    O.resize(h, nx);
    Eigen::RowVectorXd c = plant.C;
    for (int k = 0; k < h; ++k) {
      O.row(k) = c;
      c = (c * plant.A).eval();
    }
    const Eigen::MatrixXd OtO = O.transpose() * O;
    for (int t = 0; t < T; ++t) {
      // Forced responses of the span's m + 1 basis pieces from rest, and the states they leave.
      F.resize(h, w);
      Sx = Eigen::MatrixXd::Zero(nx, w);
      for (int k = 0; k < h; ++k) {
        const auto u = bases[t]->values.row(a + k);
        F.row(k) = plant.C * Sx + plant.D * u;
        Sx = (plant.A * Sx + plant.B * u).eval();
      }
      const int s = t * nx;
      sh.W.block(s, s, nx, nx) = w2[t] * OtO;
      sh.W.block(s, S_, nx, w) = w2[t] * (O.transpose() * F);
      sh.W.block(S_, s, w, nx) = sh.W.block(s, S_, nx, w).transpose();
      sh.W.block(S_, S_, w, w) += w2[t] * (F.transpose() * F);
      sh.M.block(s, s, nx, nx) = power->second;
      sh.M.block(s, S_, nx, w) = Sx;
    }
    sh.M.block(S_, S_ + 1, m_, m_).setIdentity();
  }
  return true;
}

/// H_jj: column j through the stages it touches, then its free response through the tail
/// Gramian Gamma_g = Wss_g + (A^h)^T Gamma_g+1 A^h, built backwards with the columns.
void StructuredNormal::compute_diagonal() {
  diag_ = Eigen::VectorXd::Zero(n_);
  Eigen::MatrixXd Gamma = Eigen::MatrixXd::Zero(S_, S_);
  Eigen::VectorXd x(dx_), s(S_);
  const auto column = [&](int j) {
    const int first = std::max(0, j - m_), last = std::min(j, G_ - 1);
    s.setZero();
    double sum = 0;
    for (int g = first; g <= last; ++g) {
      const Shape& sh = shapes_[shape_of_[g]];
      x.setZero();
      x.head(S_) = s;
      x(S_ + j - g) = 1.0;
      sum += x.dot(sh.W * x);
      s = sh.M.topRows(S_) * x;
    }
    diag_(j) = sum + s.dot(Gamma * s);
    const int w = m_ + 1;
    if (terms_.size() > 0)
      for (int g = first; g <= last; ++g) diag_(j) += terms_((j - g) * (w + 1), g);
  };
  for (int g = G_ - 1; g >= 0; --g) {
    if (g == G_ - 1) {
      for (int j = G_ - 1; j < n_; ++j) column(j);
    } else {
      column(g);
    }
    const Shape& sh = shapes_[shape_of_[g]];
    const auto Ah = sh.M.topLeftCorner(S_, S_);
    Gamma = (sh.W.topLeftCorner(S_, S_) + Ah.transpose() * Gamma * Ah).eval();
  }
}

/// Backward Riccati: Q = W_g + M^T P M in x_g = [z_g; v_g], v_g = p_g+m eliminated:
/// P_g = Qzz - Qzv Qvz / Qvv. The pivots are those of a reverse Cholesky of H.
bool StructuredNormal::factor(const std::function<bool(double)>& progress) {
  K_.resize(nz_, G_);
  Qvv_.resize(G_);
  Eigen::MatrixXd P = Eigen::MatrixXd::Zero(nz_, nz_), PM(nz_, dx_), Q(dx_, dx_);
  for (int g = G_ - 1; g >= 0; --g) {
    const int done = G_ - 1 - g;
    if (progress && done % kProgressBlock == 0 && !progress(0.3 + 0.7 * done / G_)) {
      cancelled_ = true;
      return false;
    }
    const Shape& sh = shapes_[shape_of_[g]];
    PM.noalias() = P * sh.M;
    Q = sh.W;
    if (terms_.size() > 0)
      Q.bottomRightCorner(m_ + 1, m_ + 1) +=
          Eigen::Map<const Eigen::MatrixXd>(terms_.col(g).data(), m_ + 1, m_ + 1);
    Q.noalias() += sh.M.transpose() * PM;
    const double qvv = Q(nz_, nz_);
    const double dj = d_(g + m_);
    if (!(qvv * dj * dj > 0) || !std::isfinite(qvv)) return false;  // as LLT: not positive
    Qvv_(g) = qvv;
    K_.col(g) = Q.col(nz_).head(nz_) / qvv;
    P = Q.topLeftCorner(nz_, nz_);
    P.noalias() -= K_.col(g) * Q.row(nz_).head(nz_);
    P = (0.5 * (P + P.transpose())).eval();
  }
  // s_0 = 0: what remains is the Hessian in p_0..p_m-1, factored in scaled form.
  const auto d0 = d_.head(m_);
  first_.compute(d0.asDiagonal() * P.block(S_, S_, m_, m_) * d0.asDiagonal());
  return first_.info() == Eigen::Success;
}

Eigen::VectorXd StructuredNormal::solve(const Eigen::VectorXd& b) const {
  Eigen::VectorXd lv(G_), q = Eigen::VectorXd::Zero(nz_), r(dx_);
  for (int g = G_ - 1; g >= 0; --g) {
    r.noalias() = shapes_[shape_of_[g]].M.transpose() * q;
    r(nz_) += b(g + m_);
    lv(g) = r(nz_);
    q = r.head(nz_) - K_.col(g) * r(nz_);
  }
  Eigen::VectorXd p(n_);
  const auto d0 = d_.head(m_);
  Eigen::VectorXd first = d0.cwiseProduct(q.segment(S_, m_) + b.head(m_));
  first_.solveInPlace(first);
  p.head(m_) = d0.cwiseProduct(first);
  Eigen::VectorXd z = Eigen::VectorXd::Zero(nz_), x(dx_);
  z.segment(S_, m_) = p.head(m_);
  for (int g = 0; g < G_; ++g) {
    const double v = lv(g) / Qvv_(g) - K_.col(g).dot(z);
    p(g + m_) = v;
    x.head(nz_) = z;
    x(nz_) = v;
    z.noalias() = shapes_[shape_of_[g]].M * x;
  }
  return p;
}

void StructuredNormal::solve_scaled_in_place(Eigen::Ref<Eigen::VectorXd> x) const {
  // (D H D)^-1 = D^-1 H^-1 D^-1.
  const Eigen::VectorXd y = solve(x.cwiseQuotient(d_));
  x = y.cwiseQuotient(d_);
}

Eigen::VectorXd StructuredNormal::multiply(const Eigen::VectorXd& p) const {
  Eigen::MatrixXd s(S_, G_ + 1);
  s.col(0).setZero();
  Eigen::VectorXd x(dx_);
  for (int g = 0; g < G_; ++g) {
    x.head(S_) = s.col(g);
    x.tail(m_ + 1) = p.segment(g, m_ + 1);
    s.col(g + 1).noalias() = shapes_[shape_of_[g]].M.topRows(S_) * x;
  }
  // Adjoint pass: a_g = d(cost from stage g on) / d s_g, halved.
  Eigen::VectorXd out = Eigen::VectorXd::Zero(n_), a = Eigen::VectorXd::Zero(S_), y(dx_);
  for (int g = G_ - 1; g >= 0; --g) {
    const Shape& sh = shapes_[shape_of_[g]];
    x.head(S_) = s.col(g);
    x.tail(m_ + 1) = p.segment(g, m_ + 1);
    y.noalias() = sh.W * x;
    y.noalias() += sh.M.topRows(S_).transpose() * a;
    out.segment(g, m_ + 1) += y.tail(m_ + 1);
    a = y.head(S_);
  }
  return out;
}

double StructuredNormal::estimate_rcond() const {
  const auto scaled_h = [&](const Eigen::VectorXd& v) -> Eigen::VectorXd {
    return d_.cwiseProduct(multiply_with_terms(d_.cwiseProduct(v)));
  };
  const auto scaled_inverse = [&](const Eigen::VectorXd& v) -> Eigen::VectorXd {
    Eigen::VectorXd y = v;
    solve_scaled_in_place(y);
    return y;
  };
  const double norm = one_norm_estimate(n_, scaled_h);
  const double inverse_norm = one_norm_estimate(n_, scaled_inverse);
  return norm > 0 && inverse_norm > 0 ? 1.0 / (norm * inverse_norm) : 0.0;
}

std::size_t StructuredNormal::bytes() const {
  std::size_t b =
      sizeof(double) * static_cast<std::size_t>(K_.size() + Qvv_.size() + diag_.size() + d_.size());
  for (const Shape& sh : shapes_)
    b += sizeof(double) * static_cast<std::size_t>(sh.W.size() + sh.M.size());
  return b + sizeof(int) * shape_of_.size();
}

}  // namespace quell::detail
