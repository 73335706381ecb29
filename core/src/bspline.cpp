// B-spline / NURBS bases (Eq. 2-4, 7): knot vectors, validation, sampled banded matrices.
#include "quell/bspline.hpp"

#include <algorithm>
#include <cmath>
#include <string>

#include "huge_pages.hpp"
#include "quell/error.hpp"

namespace quell {
namespace {

constexpr int kMaxDegree = 9;

/// Index s with knots[s] <= xi < knots[s+1], s in [m, n]; xi = 1 belongs to the last span.
int find_span(const std::vector<double>& knots, int degree, double xi) {
  const int n = static_cast<int>(knots.size()) - degree - 2;
  if (xi >= knots[n + 1]) {
    int s = n;
    while (s > degree && knots[s] == knots[s + 1]) --s;
    return s;
  }
  const auto it = std::upper_bound(knots.begin() + degree, knots.begin() + n + 2, xi);
  return static_cast<int>(it - knots.begin()) - 1;
}

/// Basis functions and their xi-derivatives at xi (The NURBS Book, algorithm A2.3).
void ders_basis_funs(const std::vector<double>& U, int p, int span, double u, int nd,
                     Eigen::MatrixXd& ders) {
  // Fixed capacity: no heap allocation per sample.
  using Small =
      Eigen::Matrix<double, Eigen::Dynamic, Eigen::Dynamic, 0, kMaxDegree + 1, kMaxDegree + 1>;
  using SmallVec = Eigen::Matrix<double, Eigen::Dynamic, 1, 0, kMaxDegree + 1, 1>;
  Small ndu(p + 1, p + 1), a(2, p + 1);
  SmallVec left(p + 1), right(p + 1);
  ndu(0, 0) = 1.0;
  for (int j = 1; j <= p; ++j) {
    left(j) = u - U[span + 1 - j];
    right(j) = U[span + j] - u;
    double saved = 0.0;
    for (int r = 0; r < j; ++r) {
      ndu(j, r) = right(r + 1) + left(j - r);
      const double temp = ndu(r, j - 1) / ndu(j, r);
      ndu(r, j) = saved + right(r + 1) * temp;
      saved = left(j - r) * temp;
    }
    ndu(j, j) = saved;
  }
  ders.setZero(nd + 1, p + 1);
  for (int j = 0; j <= p; ++j) ders(0, j) = ndu(j, p);
  for (int r = 0; r <= p; ++r) {
    int s1 = 0, s2 = 1;
    a(0, 0) = 1.0;
    for (int k = 1; k <= std::min(nd, p); ++k) {
      double d = 0.0;
      const int rk = r - k, pk = p - k;
      if (r >= k) {
        a(s2, 0) = a(s1, 0) / ndu(pk + 1, rk);
        d = a(s2, 0) * ndu(rk, pk);
      }
      const int j1 = rk >= -1 ? 1 : -rk;
      const int j2 = (r - 1 <= pk) ? k - 1 : p - r;
      for (int j = j1; j <= j2; ++j) {
        a(s2, j) = (a(s1, j) - a(s1, j - 1)) / ndu(pk + 1, rk + j);
        d += a(s2, j) * ndu(rk + j, pk);
      }
      if (r <= pk) {
        a(s2, k) = -a(s1, k - 1) / ndu(pk + 1, r);
        d += a(s2, k) * ndu(r, pk);
      }
      ders(k, r) = d;
      std::swap(s1, s2);
    }
  }
  double factor = p;
  for (int k = 1; k <= std::min(nd, p); ++k) {
    ders.row(k) *= factor;
    factor *= (p - k);
  }
}

/// Rational basis derivatives from the polynomial ones (quotient rule, NURBS Book Eq. 4.8).
void make_rational(const std::vector<double>& weights, int first, Eigen::MatrixXd& ders) {
  const int nd = static_cast<int>(ders.rows()) - 1;
  const int width = static_cast<int>(ders.cols());
  Eigen::MatrixXd A = ders;
  for (int i = 0; i < width; ++i) A.col(i) *= weights[first + i];
  const Eigen::VectorXd W = A.rowwise().sum();
  for (int r = 0; r <= nd; ++r) {
    Eigen::RowVectorXd v = A.row(r);
    double binom = 1.0;
    for (int l = 1; l <= r; ++l) {
      binom = binom * (r - l + 1) / l;
      v -= binom * W(l) * ders.row(r - l);
    }
    ders.row(r) = v / W(0);
  }
}

void validate_knots(const std::vector<double>& g, int m) {
  const int count = static_cast<int>(g.size());
  if (count < 2 * (m + 1))
    throw InvalidInput("knots", "needs at least 2 (degree + 1) = " + std::to_string(2 * (m + 1)) +
                                    " values, got " + std::to_string(count));
  for (int i = 0; i < count; ++i)
    if (!std::isfinite(g[i])) throw InvalidInput(indexed("knots", i), "must be a finite number");
  for (int i = 1; i < count; ++i)
    if (g[i] < g[i - 1])
      throw InvalidInput(indexed("knots", i),
                         "knots must be non-decreasing: " + std::to_string(g[i]) + " < " +
                             std::to_string(g[i - 1]));
  for (int i = 1; i <= m; ++i) {
    if (g[i] != g[0])
      throw InvalidInput(indexed("knots", i), "the first degree + 1 knots must be equal (clamped)");
    if (g[count - 1 - i] != g[count - 1])
      throw InvalidInput(indexed("knots", count - 1 - i),
                         "the last degree + 1 knots must be equal (clamped)");
  }
  if (!(g.back() > g.front())) throw InvalidInput("knots", "first and last knot must differ");
  int run = 1;
  for (int i = m + 2; i < count - m - 1; ++i) {
    run = g[i] == g[i - 1] ? run + 1 : 1;
    if (run > m)
      throw InvalidInput(indexed("knots", i),
                         "interior knot repeated more than degree times: the command would jump");
  }
}

/// Schoenberg-Whitney: every column needs its own sample inside its support, else the least
/// squares problem is rank deficient whatever the plant.
void check_samples_support_columns(const Spline& s, int samples, const std::string& field) {
  const int n1 = s.control_points();
  const int m = s.degree;
  const double E = samples - 1;
  int k = 0;
  for (int j = 0; j < n1; ++j) {
    const double lo = s.knots[j], hi = s.knots[j + m + 1];
    const bool last = j == n1 - 1, first = j == 0;
    while (k < samples) {
      const double xi = k / E;
      const bool inside = (xi > lo || (first && xi >= lo)) && (xi < hi || (last && xi <= hi));
      if (inside) break;
      ++k;
    }
    if (k >= samples)
      throw InvalidInput(field, "too many control points for " + std::to_string(samples) +
                                    " samples: basis function " + std::to_string(j) +
                                    " has no sample of its own (Schoenberg-Whitney condition)");
    ++k;
  }
}

}  // namespace

std::vector<double> uniform_clamped_knots(int m, int control_points) {
  const int n = control_points - 1;
  std::vector<double> g(n + m + 2);
  for (int k = 0; k <= n + m + 1; ++k) {
    if (k <= m)
      g[k] = 0.0;
    else if (k <= n)
      g[k] = static_cast<double>(k - m) / (n - m + 1);  // Eq. 4
    else
      g[k] = 1.0;
  }
  return g;
}

Spline make_spline(const SplineSpec& spec, int samples) {
  if (spec.degree < 1 || spec.degree > kMaxDegree)
    throw InvalidInput("degree", "must be an integer from 1 to " + std::to_string(kMaxDegree) +
                                     ", got " + std::to_string(spec.degree));
  if (samples < 2) throw InvalidInput("samples", "need at least 2 samples");
  const int m = spec.degree;
  const int given = (spec.control_points ? 1 : 0) + (spec.knot_spacing_samples ? 1 : 0) +
                    (spec.knots.empty() ? 0 : 1);
  if (given > 1)
    throw InvalidInput("", "give only one of control_points, knot_spacing_samples or knots");
  Spline s;
  s.degree = m;
  const int E = samples - 1;
  if (!spec.knots.empty()) {
    validate_knots(spec.knots, m);
    const double lo = spec.knots.front(), span = spec.knots.back() - lo;
    s.knots.reserve(spec.knots.size());
    for (double g : spec.knots) s.knots.push_back((g - lo) / span);
  } else if (spec.knot_spacing_samples) {
    const double h = *spec.knot_spacing_samples;
    if (!std::isfinite(h) || h <= 0)
      throw InvalidInput("knot_spacing_samples", "must be a number > 0 samples");
    const int spans = static_cast<int>(std::ceil(E / h - 1e-9));
    s.knots.assign(m + 1, 0.0);
    for (int i = 1; i < spans; ++i) s.knots.push_back(i * h / E);
    s.knots.insert(s.knots.end(), m + 1, 1.0);
  } else {
    const int cp = spec.control_points
                       ? *spec.control_points
                       : std::max(m + 1, (samples + kDefaultSamplesPerControlPoint / 2) /
                                             kDefaultSamplesPerControlPoint);
    if (cp < m + 1)
      throw InvalidInput(
          "control_points",
          "must be at least degree + 1 = " + std::to_string(m + 1) + ", got " + std::to_string(cp));
    if (cp > samples)
      throw InvalidInput("control_points", "must not exceed the number of samples (" +
                                               std::to_string(samples) + "), got " +
                                               std::to_string(cp));
    s.knots = uniform_clamped_knots(m, cp);
  }
  const int n1 = s.control_points();
  if (!spec.weights.empty()) {
    if (static_cast<int>(spec.weights.size()) != n1)
      throw InvalidInput("weights", "needs one weight per control point (" + std::to_string(n1) +
                                        "), got " + std::to_string(spec.weights.size()));
    for (int i = 0; i < n1; ++i)
      if (!std::isfinite(spec.weights[i]) || spec.weights[i] <= 0)
        throw InvalidInput(indexed("weights", i), "must be a finite number > 0");
    s.weights = spec.weights;
  }
  const char* field = !spec.knots.empty()         ? "knots"
                      : spec.knot_spacing_samples ? "knot_spacing_samples"
                                                  : "control_points";
  check_samples_support_columns(s, samples, field);
  return s;
}

BasisPoint evaluate_basis(const Spline& s, double xi, int max_derivative) {
  BasisPoint out;
  const int span = find_span(s.knots, s.degree, xi);
  out.first = span - s.degree;
  ders_basis_funs(s.knots, s.degree, span, xi, max_derivative, out.ders);
  if (!s.weights.empty()) make_rational(s.weights, out.first, out.ders);
  return out;
}

std::vector<double> command_derivative_peaks(const Spline& s, const Eigen::VectorXd& p, int samples,
                                             double sample_time_s, int max_derivative) {
  const int E = samples - 1, m = s.degree, width = m + 1;
  const double duration = E * sample_time_s;
  std::vector<double> peaks(max_derivative, 0.0);
  if (max_derivative < 1) return peaks;
  if (!s.weights.empty()) {
    // A rational spline is no polynomial per span: evaluate the basis at every sample.
    for (int k = 0; k < samples; ++k) {
      const BasisPoint bp = evaluate_basis(s, static_cast<double>(k) / E, max_derivative);
      double scale = 1;
      for (int r = 1; r <= max_derivative; ++r) {
        scale /= duration;
        const double v = bp.ders.row(r).dot(p.segment(bp.first, width)) * scale;
        peaks[r - 1] = std::max(peaks[r - 1], std::abs(v));
      }
    }
    return peaks;
  }
  // Per knot span the command is one polynomial of degree m in h = xi - g_span: its Taylor
  // coefficients a_q = sum_i N_i^(q)(g_span) / q! p_i once per span, then Horner over chunks of
  // the span's samples (innermost over samples, so the compiler vectorizes it).
  const int nd = std::min(max_derivative, m);  // higher derivatives are zero
  double a[kMaxDegree + 1][kMaxDegree + 1];    // a[r][q]: coefficient of h^(q - r) in derivative r
  constexpr int kChunk = 64;
  double h[kChunk], v[kChunk];
  int filled = 0;
  const auto flush = [&] {
    for (int r = 1; r <= nd; ++r) {
      for (int t = 0; t < filled; ++t) v[t] = a[r][m];
      for (int q = m - 1; q >= r; --q)
        for (int t = 0; t < filled; ++t) v[t] = v[t] * h[t] + a[r][q];
      double peak = peaks[r - 1];
      for (int t = 0; t < filled; ++t) peak = std::max(peak, std::abs(v[t]));
      peaks[r - 1] = peak;
    }
    filled = 0;
  };
  Eigen::MatrixXd ders;
  int span = -1;
  double left = 0;
  for (int k = 0; k < samples; ++k) {
    const double xi = static_cast<double>(k) / E;
    const int new_span = span >= 0 && xi < s.knots[span + 1] ? span : find_span(s.knots, m, xi);
    if (new_span != span || filled == kChunk) flush();
    if (new_span != span) {
      span = new_span;
      left = s.knots[span];
      ders_basis_funs(s.knots, m, span, left, m, ders);
      double factorial = 1;
      for (int q = 0; q <= m; ++q) {
        if (q > 0) factorial *= q;
        const double taylor = ders.row(q).dot(p.segment(span - m, width)) / factorial;
        double falling = 1, scale = 1;  // q! / (q - r)! and 1 / T^r
        for (int r = 0; r <= std::min(q, nd); ++r) {
          a[r][q] = taylor * falling * scale;
          falling *= q - r;
          scale /= duration;
        }
      }
    }
    h[filled++] = xi - left;
  }
  flush();
  return peaks;
}

SampledBasis sample_basis(const Spline& s, int samples, double sample_time_s, int max_derivative) {
  SampledBasis out;
  const int E = samples - 1;
  out.duration_s = E * sample_time_s;
  const int width = s.degree + 1;
  out.derivatives.resize(max_derivative + 1);
  for (auto& M : out.derivatives) {
    M.cols = s.control_points();
    M.width = width;
    M.first_col.resize(samples);
    M.values.resize(samples, width);  // not yet touched: advise before the first write
    detail::advise_huge_pages(M.values.data(), sizeof(double) * M.values.size());
  }
  // Within a knot span the basis functions are polynomials of degree m: take their Taylor
  // coefficients once per span (all m derivatives at its left knot) and evaluate by Horner.
  const int m = s.degree;
  const int nd = std::min(max_derivative, m);
  // coef[r][q][i] = N_i^(q)(g_span) / q! * q! / (q - r)!: Horner coefficients of derivative r.
  double coef[kMaxDegree + 1][kMaxDegree + 1][kMaxDegree + 1];
  BasisPoint bp;
  Eigen::MatrixXd ders = Eigen::MatrixXd::Zero(max_derivative + 1, width);
  std::vector<double> time_scale(max_derivative + 1, 1.0);  // d/dt = (1/T) d/dxi
  for (int r = 1; r <= max_derivative; ++r) time_scale[r] = time_scale[r - 1] / out.duration_s;
  const bool rational = !s.weights.empty();
  int span = -1;
  double left = 0;
  for (int k = 0; k < samples; ++k) {
    const double xi = static_cast<double>(k) / E;
    // Samples advance monotonically: move to the next span only when xi leaves this one.
    const int new_span = span >= 0 && xi < s.knots[span + 1] ? span : find_span(s.knots, m, xi);
    if (new_span != span) {
      span = new_span;
      left = s.knots[span];
      ders_basis_funs(s.knots, m, span, left, m, bp.ders);
      double factorial = 1;
      for (int q = 0; q <= m; ++q) {
        if (q > 0) factorial *= q;
        for (int r = 0; r <= std::min(q, nd); ++r) {
          double falling = 1;
          for (int t = 0; t < r; ++t) falling *= q - t;
          // Polynomial: the time scale goes into the coefficients and Horner writes the rows.
          const double scale = falling / factorial * (rational ? 1.0 : time_scale[r]);
          for (int i = 0; i < width; ++i) coef[r][q][i] = bp.ders(q, i) * scale;
        }
      }
    }
    const double h = xi - left;
    for (int r = 0; r <= max_derivative; ++r) out.derivatives[r].first_col[k] = span - m;
    if (!rational) {
      // Innermost over the row's entries: contiguous, so the compiler vectorizes it.
      for (int r = 0; r <= max_derivative; ++r) {
        double* row = out.derivatives[r].values.data() + static_cast<Eigen::Index>(k) * width;
        if (r > nd) {
          std::fill(row, row + width, 0.0);
          continue;
        }
        for (int i = 0; i < width; ++i) row[i] = coef[r][m][i];
        for (int q = m - 1; q >= r; --q)
          for (int i = 0; i < width; ++i) row[i] = row[i] * h + coef[r][q][i];
      }
      continue;
    }
    for (int r = 0; r <= nd; ++r)
      for (int i = 0; i < width; ++i) {
        double v = 0;
        for (int q = m; q >= r; --q) v = v * h + coef[r][q][i];
        ders(r, i) = v;
      }
    make_rational(s.weights, span - m, ders);
    for (int r = 0; r <= max_derivative; ++r) {
      double* row = out.derivatives[r].values.data() + static_cast<Eigen::Index>(k) * width;
      for (int i = 0; i < width; ++i) row[i] = ders(r, i) * time_scale[r];
    }
  }
  return out;
}

Eigen::VectorXd BandedMatrix::operator*(const Eigen::VectorXd& p) const {
  Eigen::VectorXd y(rows());
  for (int k = 0; k < rows(); ++k) y(k) = values.row(k).dot(p.segment(first_col[k], width));
  return y;
}

Eigen::VectorXd BandedMatrix::transpose_times(const Eigen::VectorXd& y) const {
  Eigen::VectorXd z = Eigen::VectorXd::Zero(cols);
  for (int k = 0; k < rows(); ++k)
    z.segment(first_col[k], width) += values.row(k).transpose() * y(k);
  return z;
}

Eigen::MatrixXd BandedMatrix::to_dense() const {
  Eigen::MatrixXd D = Eigen::MatrixXd::Zero(rows(), cols);
  for (int k = 0; k < rows(); ++k) D.row(k).segment(first_col[k], width) = values.row(k);
  return D;
}

}  // namespace quell
