// C2 "coupled" -> quell::CoupledGroup, and CoupledGroupResult -> C3 "coupled".
#include "coupled_codec.hpp"

#include <string>

#include "quell/codec/enums.hpp"
#include "quell/codec/limits.hpp"
#include "quell/error.hpp"

namespace quell::codec::detail {
namespace {

using nlohmann::json;

Eigen::VectorXd read_vector(const JsonNode& node, std::size_t max_size) {
  const std::size_t size = node.expect_array(max_size);
  Eigen::VectorXd v(static_cast<Eigen::Index>(size));
  for (std::size_t i = 0; i < size; ++i) v(static_cast<Eigen::Index>(i)) = node.number_at(i);
  return v;
}

MimoStateSpaceModel read_mimo_state_space(const JsonNode& model) {
  model.expect_object({"type", "a", "b", "c", "d", "sample_time_s"});
  MimoStateSpaceModel ss;
  ss.a = read_matrix(model.required("a"));
  ss.b = read_matrix(model.required("b"));
  ss.c = read_matrix(model.required("c"));
  if (const auto d = model.optional("d")) ss.d = read_matrix(*d);  // absent: zero
  if (const auto ts = model.optional("sample_time_s")) ss.sample_time_s = ts->positive_number();
  return ss;
}

MimoModalModel read_mimo_modal(const JsonNode& model) {
  model.expect_object({"type", "modes"});
  const JsonNode modes = model.required("modes");
  const std::size_t count = modes.expect_array(kMaxPlantOrder / 2);
  MimoModalModel modal;
  for (std::size_t i = 0; i < count; ++i) {
    const JsonNode mode = modes.element(i);
    mode.expect_object({"frequency_hz", "damping_ratio", "input_shape", "output_shape",
                        "output_velocity_shape", "input_velocity_shape"});
    MimoMode m;
    m.frequency_hz = mode.required("frequency_hz").number();
    m.damping_ratio = mode.required("damping_ratio").number();
    m.input_shape = read_vector(mode.required("input_shape"), kMaxAxes);
    m.output_shape = read_vector(mode.required("output_shape"), kMaxAxes);
    if (const auto v = mode.optional("output_velocity_shape"))
      m.output_velocity_shape = read_vector(*v, kMaxAxes);
    if (const auto v = mode.optional("input_velocity_shape"))
      m.input_velocity_shape = read_vector(*v, kMaxAxes);
    modal.modes.push_back(std::move(m));
  }
  return modal;
}

}  // namespace

MimoPlantModel read_mimo_model(const JsonNode& model) {
  model.expect_object();
  const JsonNode type_node = model.required("type");
  const std::string type = type_node.string(kMaxNameLength);
  if (type == "mimo_state_space") return read_mimo_state_space(model);
  if (type == "mimo_modal") return read_mimo_modal(model);
  type_node.fail("unknown coupled model type '" + type +
                 "' (allowed: mimo_state_space, mimo_modal)");
}

namespace {

MimoPlantModel read_mimo_plant(const JsonNode& plant) {
  plant.expect_object({"name", "model", "fit"});  // "fit": as quell identify prints it
  if (const auto name = plant.optional("name")) name->string(kMaxNameLength);
  return read_mimo_model(plant.required("model"));
}

// coupled[g].plant_id (+ plant_version): a stored MIMO plant, as axes[].plant_id finds theirs.
MimoPlantModel read_stored_mimo_plant(const JsonNode& group, const MimoPlantResolver& resolve) {
  const JsonNode plant_id = group.required("plant_id");
  PlantReference reference{.id = plant_id.string(kMaxNameLength)};
  const auto plant_version = group.optional("plant_version");
  if (plant_version) reference.version = static_cast<int>(plant_version->integer(1, 1'000'000'000));
  std::optional<MimoPlantModel> stored;
  try {
    if (resolve) stored = resolve(reference);
  } catch (const InvalidInput& error) {
    plant_id.fail(error.problem());  // e.g. a single-axis plant
  }
  if (!stored && plant_version)
    plant_version->fail("plant '" + reference.id + "' has no version " +
                        std::to_string(*reference.version));
  if (!stored) plant_id.fail("unknown plant id '" + reference.id + "'");
  return std::move(*stored);
}

json series_json(const Eigen::VectorXd& v) {
  return json(std::vector<double>(v.data(), v.data() + v.size()));
}

}  // namespace

std::vector<CoupledGroup> read_coupled(const JsonNode& coupled, const MimoPlantResolver& resolve) {
  const std::size_t count = coupled.expect_array(kMaxAxes / 2, /*allow_empty=*/true);
  std::vector<CoupledGroup> groups;
  for (std::size_t g = 0; g < count; ++g) {
    const JsonNode group = coupled.element(g);
    group.expect_object({"axes", "plant", "plant_id", "plant_version"});
    const auto plant = group.optional("plant");
    if (plant && group.has("plant_id")) group.fail("give either plant or plant_id, not both");
    if (group.has("plant_version") && !group.has("plant_id"))
      group.required("plant_version").fail("only used with plant_id");
    if (!plant && !group.has("plant_id"))
      throw InvalidInput(join_path(group.path(), "plant"),
                         "missing required field (or give plant_id)");
    CoupledGroup out;
    const JsonNode axes = group.required("axes");
    const std::size_t n = axes.expect_array(kMaxAxes);
    for (std::size_t k = 0; k < n; ++k) out.axes.push_back(axes.element(k).string(kMaxNameLength));
    out.plant = plant ? read_mimo_plant(*plant) : read_stored_mimo_plant(group, resolve);
    groups.push_back(std::move(out));
  }
  return groups;
}

std::string coupled_group_path(const std::vector<CoupledGroup>& groups, const std::string& name) {
  for (std::size_t g = 0; g < groups.size(); ++g)
    for (const std::string& axis : groups[g].axes)
      if (axis == name) return indexed("coupled", g);
  return {};
}

json coupled_to_json(const std::vector<CoupledGroupResult>& groups) {
  json out = json::array();
  for (const CoupledGroupResult& g : groups) {
    json per_axis = json::array();
    for (const PerAxisFbsMetrics& m : g.per_axis_fbs)
      per_axis.push_back(
          {{"axis", m.axis}, {"rms_error", m.rms_error}, {"max_error", m.max_error}});
    json cross = json::array();
    for (const CouplingTerm& t : g.cross_coupling)
      cross.push_back({{"output", t.output},
                       {"input", t.input},
                       {"rms", t.rms},
                       {"peak", t.peak},
                       {"series", series_json(t.series)}});
    json object = {{"axes", g.axes},
                   {"per_axis_fbs", std::move(per_axis)},
                   {"cross_coupling", std::move(cross)}};
    if (!g.per_axis_fbs_message.empty()) object["per_axis_fbs_message"] = g.per_axis_fbs_message;
    json lookahead = {{"mode", enum_to_string(g.lookahead.mode)}};
    if (g.lookahead.mode == LookaheadMode::kLimited) {
      lookahead["window_samples"] = g.lookahead.window_samples;
      lookahead["commit_samples"] = g.lookahead.commit_samples;
      lookahead["windows"] = g.windows;
    }
    object["lookahead"] = std::move(lookahead);
    out.push_back(std::move(object));
  }
  return out;
}

}  // namespace quell::codec::detail
