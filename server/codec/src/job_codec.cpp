// C2 job JSON -> quell::CompensationJob.
#include <algorithm>
#include <cmath>
#include <string>

#include "coupled_codec.hpp"
#include "job_sections.hpp"
#include "json_node.hpp"
#include "quell/codec/json_codec.hpp"
#include "quell/codec/limits.hpp"
#include "quell/codec/toolpath_codec.hpp"
#include "quell/error.hpp"

namespace quell::codec {
namespace {

using detail::JsonNode;
using nlohmann::json;

Eigen::VectorXd read_desired(const JsonNode& desired) {
  const std::size_t size = desired.expect_array(kMaxSamplesPerAxis);
  Eigen::VectorXd samples(static_cast<Eigen::Index>(size));
  for (std::size_t i = 0; i < size; ++i) {
    samples[static_cast<Eigen::Index>(i)] = desired.number_at(i);
  }
  return samples;
}

}  // namespace

namespace detail {

PlantModel read_axis_plant(const JsonNode& axis, const VersionedPlantResolver& resolve) {
  const auto plant = axis.optional("plant");
  const auto plant_id = axis.optional("plant_id");
  if (plant && plant_id) axis.fail("give either plant or plant_id, not both");
  const auto plant_version = axis.optional("plant_version");
  if (plant_version && !plant_id) plant_version->fail("only used with plant_id");
  if (plant) {
    try {
      return plant_from_json(plant->value()).model;
    } catch (const InvalidInput& error) {
      throw error.at(plant->path());
    }
  }
  if (!plant_id) {
    throw InvalidInput(detail::join_path(axis.path(), "plant"),
                       "missing required field (or give plant_id)");
  }
  PlantReference reference{.id = plant_id->string(kMaxNameLength)};
  if (plant_version) {
    reference.version = static_cast<int>(plant_version->integer(1, 1'000'000'000));
  }
  const std::string& id = reference.id;
  std::optional<PlantModel> stored;
  try {
    if (resolve) stored = resolve(reference);
  } catch (const InvalidInput& error) {
    plant_id->fail(error.problem());  // e.g. a MIMO plant, which belongs to a coupled group
  }
  if (!stored && plant_version) {
    plant_version->fail("plant '" + id + "' has no version " + std::to_string(*reference.version));
  }
  if (!stored) plant_id->fail("unknown plant id '" + id + "'");
  try {
    quell::validate(*stored);
  } catch (const InvalidInput& error) {
    plant_id->fail("stored plant '" + id + "' is invalid: " + error.what());
  }
  return std::move(*stored);
}

}  // namespace detail

namespace {

AxisJob read_axis(const JsonNode& axis, const VersionedPlantResolver& resolve,
                  const std::vector<CoupledGroup>& coupled) {
  axis.expect_object({"name", "desired", "plant", "plant_id", "plant_version"});
  AxisJob result;
  result.name = axis.required("name").string(kMaxNameLength);
  result.desired = read_desired(axis.required("desired"));
  // A grouped axis' dynamics are its group's MIMO plant (per-axis comparisons take its
  // diagonal channel): a plant of its own would be ignored, so it is refused.
  if (const std::string group = detail::coupled_group_path(coupled, result.name); !group.empty()) {
    for (const char* key : {"plant", "plant_id", "plant_version"})
      if (const auto node = axis.optional(key))
        node->fail("axis '" + result.name + "' is in " + group + ", whose plant it uses; leave " +
                   key + " out");
    return result;
  }
  result.plant = detail::read_axis_plant(axis, resolve);
  return result;
}

std::vector<AxisJob> read_axes(const JsonNode& axes, const VersionedPlantResolver& resolve,
                               const std::vector<CoupledGroup>& coupled) {
  const std::size_t count = axes.expect_array(kMaxAxes);
  std::vector<AxisJob> result;
  result.reserve(count);
  for (std::size_t i = 0; i < count; ++i) {
    const JsonNode axis = axes.element(i);
    result.push_back(read_axis(axis, resolve, coupled));
    // Names key the result's axes and the CSV columns: they must be unique.
    for (std::size_t j = 0; j < i; ++j) {
      if (result[j].name == result[i].name) {
        throw InvalidInput(detail::join_path(axis.path(), "name"),
                           "duplicate axis name '" + result[i].name + "' (also axes[" +
                               std::to_string(j) + "].name)");
      }
    }
  }
  return result;
}

}  // namespace

namespace detail {

// Size checks that need the whole job: the settle hold and the knot spacing both grow the
// problem beyond what the arrays themselves show.
void check_problem_size(const JsonNode& root, const CompensationJob& job) {
  std::size_t samples = 0;
  for (const AxisJob& axis : job.axes) {
    samples = std::max(samples, static_cast<std::size_t>(axis.desired.size()));
  }
  const double hold = std::ceil(job.settle_s / job.sample_time_s);
  if (hold > static_cast<double>(kMaxSamplesPerAxis - samples)) {
    throw InvalidInput(detail::join_path(root.path(), "settle_s"),
                       "the settle hold makes more than the maximum " +
                           std::to_string(kMaxSamplesPerAxis) + " samples per axis (" +
                           std::to_string(samples) + " desired + hold of " +
                           json(job.settle_s).dump() + " s)");
  }
  if (job.spline.knot_spacing_samples) {
    const double total = static_cast<double>(samples) + hold;
    const double control_points = std::ceil(total / *job.spline.knot_spacing_samples) +
                                  static_cast<double>(job.spline.degree);
    if (control_points > static_cast<double>(kMaxControlPoints)) {
      throw InvalidInput("spline.knot_spacing_samples",
                         "gives more than the maximum " + std::to_string(kMaxControlPoints) +
                             " control points for " +
                             std::to_string(static_cast<std::size_t>(total)) + " samples");
    }
  }
}

void read_job_options(const JsonNode& root, CompensationJob& result) {
  if (const auto spline = root.optional("spline")) result.spline = detail::read_spline(*spline);
  if (const auto limits = root.optional("limits")) result.limits = detail::read_limits(*limits);
  if (const auto objective = root.optional("objective")) {
    result.objective = detail::read_objective(*objective);
  }
  if (const auto initial = root.optional("initial_conditions")) {
    result.initial_derivatives = detail::read_initial_conditions(*initial);
  }
  if (const auto weights = root.optional("tracking_weights")) {
    result.tracking_weights = detail::read_tracking_weights(*weights);
  }
  if (const auto settle = root.optional("settle_s")) {
    result.settle_s = settle->non_negative_number();
  }
  if (const auto lookahead = root.optional("lookahead")) {
    result.lookahead = detail::read_lookahead(*lookahead);
  }
  if (const auto compare = root.optional("compare")) {
    // Names are checked by quell::validate ("compare[2]", with the allowed list).
    const std::size_t count = compare->expect_array(kMaxBaselines, /*allow_empty=*/true);
    for (std::size_t i = 0; i < count; ++i)
      result.compare.push_back(compare->element(i).string(kMaxNameLength));
  }
}

}  // namespace detail

CompensationJob read_job(const json& job, const VersionedPlantResolver& resolve) {
  return read_job(job, resolve, MimoPlantResolver{});
}

CompensationJob read_job(const json& job, const VersionedPlantResolver& resolve,
                         const MimoPlantResolver& resolve_mimo) {
  if (is_toolpath_job(job)) return read_toolpath_job(job, resolve).job;
  const JsonNode root(job, "");
  root.expect_object({"sample_time_s", "axes", "spline", "limits", "initial_conditions",
                      "tracking_weights", "settle_s", "lookahead", "compare", "objective",
                      "coupled"});
  CompensationJob result;
  result.sample_time_s = root.required("sample_time_s").positive_number();
  if (const auto coupled = root.optional("coupled"))
    result.coupled = detail::read_coupled(*coupled, resolve_mimo);
  result.axes = read_axes(root.required("axes"), resolve, result.coupled);
  detail::read_job_options(root, result);
  detail::check_problem_size(root, result);
  return result;
}

CompensationJob job_from_json(const json& job, const VersionedPlantResolver& resolve) {
  return job_from_json(job, resolve, MimoPlantResolver{});
}

CompensationJob job_from_json(const json& job, const VersionedPlantResolver& resolve,
                              const MimoPlantResolver& resolve_mimo) {
  CompensationJob result = read_job(job, resolve, resolve_mimo);
  quell::validate(result);  // core's rules; its field paths are C2 paths already
  return result;
}

namespace {

// A plain resolver knows one version of each plant: a job asking for a version is refused by
// read_axis_plant ("has no version").
VersionedPlantResolver without_versions(const PlantResolver& resolve) {
  return [&resolve](const PlantReference& reference) -> std::optional<PlantModel> {
    if (reference.version || !resolve) return std::nullopt;
    return resolve(reference.id);
  };
}

}  // namespace

CompensationJob read_job(const json& job, const PlantResolver& resolve) {
  return read_job(job, without_versions(resolve));
}

CompensationJob job_from_json(const json& job, const PlantResolver& resolve) {
  return job_from_json(job, without_versions(resolve));
}

PlantResolver no_stored_plants() {
  return [](const std::string&) -> std::optional<PlantModel> { return std::nullopt; };
}

}  // namespace quell::codec
