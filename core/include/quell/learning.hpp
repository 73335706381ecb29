// Learning from the machine: a measured run of a command refines the plant model (time-domain
// output-error fit) and corrects the next command of a repeated job (iterative learning in the
// B-spline parameter space). Pure numerics, no I/O.
#pragma once

#include <optional>
#include <string>

#include <Eigen/Dense>

#include "quell/plant.hpp"

namespace quell {

/// What a measurement measured of the axis.
enum class MeasuredQuantity { kPosition, kAcceleration };
const char* to_string(MeasuredQuantity quantity);

/// A constant delay between command and measurement: measured(k + samples) belongs to command
/// sample k. Taken as latency of the measurement chain: the data are aligned, the command is
/// not shifted for it.
struct DelayEstimate {
  long samples = 0;
  /// Normalized cross-correlation of the increments of prediction and aligned measurement
  /// (1: same shape); low values mean the model or the data do not fit the command.
  double correlation = 0;
};

/// The delay D in 0..max_delay that best aligns `measured` with `predicted` (the model's
/// prediction of the same quantity from the executed command): cross-correlation of their
/// increments (so that slow drifts do not dominate), refined by the least squares error over
/// D - 2 .. D + 2. Both series have the same length > max_delay + 8.
DelayEstimate estimate_delay(const Eigen::VectorXd& predicted, const Eigen::VectorXd& measured,
                             long max_delay);

struct RefineOptions {
  MeasuredQuantity quantity = MeasuredQuantity::kPosition;
  /// Keep the warm start's static gain sum alpha_i / w_i^2 (a linear equality on the residues):
  /// right for position loops with integral action, whose static gain is exactly 1.
  bool keep_dc_gain = true;
  int max_iterations = 60;  ///< Levenberg-Marquardt steps over frequencies and dampings
  /// Known delay (measured(k + D) belongs to command sample k); estimated when empty.
  std::optional<long> delay_samples;
  long max_delay_samples = 200;  ///< search range when the delay is estimated
  /// Also fit the modes' free response from an unknown state at the record's first sample
  /// (two linear parameters per mode): for records that start mid-motion (a window of a
  /// stream). False: the axis rests in equilibrium with command(0) when the record starts.
  bool estimate_initial_state = false;
};

/// Prediction error of a model on a measured run (same quantity as the measurement).
struct PredictionError {
  double rms = 0;       ///< RMS of measured - predicted over the aligned samples
  double max = 0;       ///< max |measured - predicted|
  double relative = 0;  ///< rms / RMS of the measured deviation from its first sample
};

struct ModelRefinement {
  ModalModel model;     ///< refined (modes in the warm start's order); the warm start if not better
  DelayEstimate delay;  ///< used to align the data
  bool delay_estimated = false;  ///< not given: estimated (then see message)
  /// The cross-correlation's delay before the fit checked it: a model error looks like a delay
  /// to it, so `delay` keeps it only when the model fits the data clearly better with it.
  long correlated_delay_samples = 0;
  PredictionError before;  ///< of the warm-start model (its free response fitted too when
                           ///< estimate_initial_state, as the refined model's is)
  PredictionError after;   ///< of `model`
  /// The measurement noise, estimated from the second differences of the residual (what the
  /// model misses is smooth, noise is not): LearningStep::noise_rms. Position units.
  double noise_rms = 0;
  int iterations = 0;
  bool converged = false;
  long samples_used = 0;  ///< aligned samples the fit used
  std::string message;    ///< why the refinement stopped early or kept the warm start
};

/// Refines the modal model `start` from a run: `command` (the executed command, position units,
/// sampled at `sample_time_s`) and `measured` (same length). The fit minimizes the squared
/// output error over the frequencies and damping ratios of all modes by Levenberg-Marquardt,
/// with the residues (alpha_i, beta_i) solved exactly for every trial (variable projection),
/// so the warm start matters only for the nonlinear parameters. Deviation form as in
/// compensate(): the axis rests at command(0) when the run starts. Throws InvalidInput naming
/// the field ("command", "measured[17]", "delay_samples", "model.modes") for mismatched
/// lengths, non-finite samples, a delay that leaves too few samples, or an empty model.
/// Limit of one run: a modal model absorbs a measurement latency of a few ms almost exactly
/// (0.01 um residual on the seed's 1 s motion), so latency and dynamics cannot be told apart
/// from the data; an estimated delay is kept only where the fit needs it (noise-free data, or a
/// model already close). Give `delay_samples` when the latency is known.
/// The refined model replaces the start only when it predicts the run better than noise
/// alone would explain (`message` says when it was kept).
ModelRefinement refine_modal_model(const ModalModel& start, const Eigen::VectorXd& command,
                                   const Eigen::VectorXd& measured, double sample_time_s,
                                   const RefineOptions& options = {});

/// The RMS of white measurement noise in a residual (measured - predicted), from its second
/// differences: what a model misses on a sampled motion is smooth and has almost none.
double measurement_noise_rms(const Eigen::VectorXd& residual);

/// The model's prediction of `quantity` for a command (deviation form, from rest at
/// command(0)); for acceleration the central second difference of the position (0 at the ends).
Eigen::VectorXd predict_measurement(const PlantModel& plant, const Eigen::VectorXd& command,
                                    double sample_time_s, MeasuredQuantity quantity);

/// measured(k + delay) for k = 0 .. size - 1 - delay; the last `delay` samples (not yet
/// measured when the record ended) are taken from `predicted` (the model's prediction from the
/// executed command). Used to form the tracking error x_d - aligned for learning.
Eigen::VectorXd align_measurement(const Eigen::VectorXd& measured, const Eigen::VectorXd& predicted,
                                  long delay);

/// Iterative learning step of one axis, added to an AxisJob (quell/job.hpp). The next control
/// points minimize ||N~ (p - p_k) - L e_k||^2 + lambda s ||p - p_k||^2 under the job's initial
/// conditions and limits (s: mean diagonal of N~^T N~), i.e.
/// p_{k+1} = p_k + L (N~^T N~ + lambda s I)^-1 N~^T e_k without limits.
struct LearningStep {
  Eigen::VectorXd previous_control_points;  ///< p_k, absolute (as in the C3 result)
  Eigen::VectorXd tracking_error;  ///< e_k = x_d - aligned measured output, with settle hold
  /// L in (0, 1]; empty: chosen from the noise (see `noise_rms`) so that a step made mostly of
  /// measurement noise is shrunk towards 0 (L = max(0, 1 - 2 dof sigma^2 / ||P e_k||^2), P the
  /// projection onto the filtered basis, dof its free coefficients).
  std::optional<double> gain;
  /// lambda >= 0, relative to s; empty: 1e-6 (conditioning only: with the refined model the
  /// step needs no damping).
  std::optional<double> regularization;
  double noise_rms = 0;  ///< sigma, position units: RMS measurement noise (0: noise-free)
};

/// What compensate() chose and saw for a LearningStep (C3 axes[i].learning).
struct LearningReport {
  double gain = 0;            ///< L used
  double regularization = 0;  ///< lambda used (relative)
  double noise_rms = 0;       ///< sigma used
  double error_rms = 0;       ///< RMS of e_k
  double step_rms = 0;        ///< RMS of the predicted output change N~ (p_{k+1} - p_k)
  double projected_rms = 0;   ///< RMS of P e_k: the part of e_k the spline can correct
};

}  // namespace quell
