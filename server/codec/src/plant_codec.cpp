// C1 plant model JSON <-> quell::PlantModel.
#include <complex>
#include <string>
#include <vector>

#include "coupled_codec.hpp"
#include "json_node.hpp"
#include "quell/codec/enums.hpp"
#include "quell/codec/frf_codec.hpp"
#include "quell/codec/json_codec.hpp"
#include "quell/codec/limits.hpp"
#include "quell/codec/mimo_codec.hpp"
#include "quell/error.hpp"

namespace quell::codec {
namespace {

using detail::JsonNode;
using nlohmann::json;

// A polynomial of order kMaxPlantOrder has one coefficient more.
constexpr std::size_t kMaxCoefficients = kMaxPlantOrder + 1;

std::vector<double> read_numbers(const JsonNode& node, std::size_t max_size,
                                 bool allow_empty = false) {
  const std::size_t size = node.expect_array(max_size, allow_empty);
  std::vector<double> values;
  values.reserve(size);
  for (std::size_t i = 0; i < size; ++i) values.push_back(node.number_at(i));
  return values;
}

std::complex<double> read_complex_pair(const JsonNode& node) {
  const json& value = node.value();
  if (!value.is_array()) {
    node.fail("expected a [re, im] pair, got " + std::string(detail::json_type_name(value)));
  }
  if (value.size() != 2) {
    node.fail("expected a [re, im] pair, got an array of " + std::to_string(value.size()) +
              " entries");
  }
  return {node.element(0).number(), node.element(1).number()};
}

std::vector<std::complex<double>> read_roots(const JsonNode& node, bool allow_empty) {
  const std::size_t size = node.expect_array(kMaxPlantOrder, allow_empty);
  std::vector<std::complex<double>> roots;
  roots.reserve(size);
  for (std::size_t i = 0; i < size; ++i) roots.push_back(read_complex_pair(node.element(i)));
  return roots;
}

}  // namespace

// Row-major nested arrays [[a00, a01], [a10, a11]]; every row as long as the first.
Eigen::MatrixXd detail::read_matrix(const JsonNode& node) {
  const std::size_t rows = node.expect_array(kMaxPlantOrder);
  const std::size_t cols = node.element(0).expect_array(kMaxPlantOrder);
  Eigen::MatrixXd matrix(rows, cols);
  for (std::size_t i = 0; i < rows; ++i) {
    const JsonNode row = node.element(i);
    const std::size_t size = row.expect_array(kMaxPlantOrder);
    if (size != cols) {
      row.fail("row has " + std::to_string(size) + " entries, row 0 has " + std::to_string(cols));
    }
    for (std::size_t j = 0; j < cols; ++j) {
      matrix(static_cast<Eigen::Index>(i), static_cast<Eigen::Index>(j)) = row.element(j).number();
    }
  }
  return matrix;
}

json detail::matrix_to_json(const Eigen::MatrixXd& matrix) {
  json rows = json::array();
  for (Eigen::Index i = 0; i < matrix.rows(); ++i) {
    json row = json::array();
    for (Eigen::Index j = 0; j < matrix.cols(); ++j) row.push_back(matrix(i, j));
    rows.push_back(std::move(row));
  }
  return rows;
}

namespace {

using detail::read_matrix;

void expect_shape(const JsonNode& node, const Eigen::MatrixXd& matrix, Eigen::Index rows,
                  Eigen::Index cols, const char* shape) {
  if (matrix.rows() == rows && matrix.cols() == cols) return;
  node.fail("must be " + std::to_string(rows) + "x" + std::to_string(cols) + " (" + shape +
            "), got " + std::to_string(matrix.rows()) + "x" + std::to_string(matrix.cols()));
}

ModalModel read_modal(const JsonNode& model) {
  model.expect_object({"type", "modes"});
  const JsonNode modes = model.required("modes");
  const std::size_t count = modes.expect_array(kMaxPlantOrder / 2);
  ModalModel modal;
  modal.modes.reserve(count);
  for (std::size_t i = 0; i < count; ++i) {
    const JsonNode mode = modes.element(i);
    mode.expect_object({"frequency_hz", "damping_ratio", "alpha", "beta"});
    modal.modes.push_back({.frequency_hz = mode.required("frequency_hz").number(),
                           .damping_ratio = mode.required("damping_ratio").number(),
                           .alpha = mode.required("alpha").number(),
                           .beta = mode.required("beta").number()});
  }
  return modal;
}

TransferFunctionModel read_transfer_function(const JsonNode& model) {
  model.expect_object({"type", "numerator", "denominator"});
  return {.numerator = read_numbers(model.required("numerator"), kMaxCoefficients),
          .denominator = read_numbers(model.required("denominator"), kMaxCoefficients)};
}

ZpkModel read_zpk(const JsonNode& model) {
  model.expect_object({"type", "zeros", "poles", "gain"});
  ZpkModel zpk;
  // A plant without finite zeros is common: "zeros" may be empty or left out.
  if (const auto zeros = model.optional("zeros")) zpk.zeros = read_roots(*zeros, true);
  zpk.poles = read_roots(model.required("poles"), false);
  zpk.gain = model.required("gain").number();
  return zpk;
}

StateSpaceModel read_state_space(const JsonNode& model) {
  model.expect_object({"type", "a", "b", "c", "d"});
  const JsonNode a_node = model.required("a");
  StateSpaceModel ss;
  ss.a = read_matrix(a_node);
  const Eigen::Index nx = ss.a.rows();
  expect_shape(a_node, ss.a, nx, nx, "square, nx x nx");
  const JsonNode b_node = model.required("b");
  ss.b = read_matrix(b_node);
  expect_shape(b_node, ss.b, nx, 1, "nx x 1, one input");
  const JsonNode c_node = model.required("c");
  ss.c = read_matrix(c_node);
  expect_shape(c_node, ss.c, 1, nx, "1 x nx, one output");
  // A strictly proper plant is the usual case: "d" defaults to [[0]].
  ss.d = Eigen::MatrixXd::Zero(1, 1);
  if (const auto d_node = model.optional("d")) {
    ss.d = read_matrix(*d_node);
    expect_shape(*d_node, ss.d, 1, 1, "1 x 1");
  }
  return ss;
}

DiscreteTransferFunctionModel read_discrete_transfer_function(const JsonNode& model) {
  model.expect_object({"type", "numerator", "denominator", "sample_time_s"});
  return {.numerator = read_numbers(model.required("numerator"), kMaxCoefficients),
          .denominator = read_numbers(model.required("denominator"), kMaxCoefficients),
          .sample_time_s = model.required("sample_time_s").positive_number()};
}

PlantModel read_model(const JsonNode& model) {
  model.expect_object();
  const JsonNode type_node = model.required("type");
  const std::string type = type_node.string(kMaxNameLength);
  const auto model_type = enum_from_string<ModelType>(type);
  if (!model_type && type.starts_with("mimo_")) {
    type_node.fail("a '" + type +
                   "' model describes a group of axes: give it inline as a job's "
                   "coupled[].plant, not as an axis plant");
  }
  if (!model_type) {
    type_node.fail("unknown model type '" + type + "' (allowed: " + enum_names<ModelType>() + ")");
  }
  switch (*model_type) {
    case ModelType::kModal:
      return read_modal(model);
    case ModelType::kTransferFunction:
      return read_transfer_function(model);
    case ModelType::kZpk:
      return read_zpk(model);
    case ModelType::kStateSpace:
      return read_state_space(model);
    case ModelType::kDiscreteTransferFunction:
      return read_discrete_transfer_function(model);
    case ModelType::kFrf:
    case ModelType::kIoData:
      return parse_frf_plant(model.value()).fitted;  // frf_codec.cpp
  }
  type_node.fail("unknown model type '" + type + "'");
}

using detail::matrix_to_json;

json roots_to_json(const std::vector<std::complex<double>>& roots) {
  json pairs = json::array();
  for (const auto& root : roots) pairs.push_back({root.real(), root.imag()});
  return pairs;
}

json model_to_json(const ModalModel& modal) {
  json modes = json::array();
  for (const Mode& mode : modal.modes) {
    modes.push_back({{"frequency_hz", mode.frequency_hz},
                     {"damping_ratio", mode.damping_ratio},
                     {"alpha", mode.alpha},
                     {"beta", mode.beta}});
  }
  return {{"type", enum_to_string(ModelType::kModal)}, {"modes", std::move(modes)}};
}

json model_to_json(const TransferFunctionModel& tf) {
  return {{"type", enum_to_string(ModelType::kTransferFunction)},
          {"numerator", tf.numerator},
          {"denominator", tf.denominator}};
}

json model_to_json(const ZpkModel& zpk) {
  return {{"type", enum_to_string(ModelType::kZpk)},
          {"zeros", roots_to_json(zpk.zeros)},
          {"poles", roots_to_json(zpk.poles)},
          {"gain", zpk.gain}};
}

json model_to_json(const StateSpaceModel& ss) {
  return {{"type", enum_to_string(ModelType::kStateSpace)},
          {"a", matrix_to_json(ss.a)},
          {"b", matrix_to_json(ss.b)},
          {"c", matrix_to_json(ss.c)},
          {"d", matrix_to_json(ss.d)}};
}

json model_to_json(const DiscreteTransferFunctionModel& dtf) {
  return {{"type", enum_to_string(ModelType::kDiscreteTransferFunction)},
          {"numerator", dtf.numerator},
          {"denominator", dtf.denominator},
          {"sample_time_s", dtf.sample_time_s}};
}

}  // namespace

PlantModel plant_model_from_json(const json& model) {
  PlantModel plant = read_model(JsonNode(model, ""));
  quell::validate(plant);  // core's rules (stability, sizes, damping); paths relative to the model
  return plant;
}

json plant_model_to_json(const PlantModel& model) {
  return std::visit([](const auto& alternative) { return model_to_json(alternative); }, model);
}

PlantRecord plant_from_json(const json& plant) {
  const JsonNode node(plant, "");
  node.expect_object({"name", "model", "fit", "measurement"});  // the last two: quell identify
  PlantRecord record;
  if (const auto name = node.optional("name")) record.name = name->string(kMaxNameLength);
  const JsonNode model = node.required("model");
  try {
    record.model = plant_model_from_json(model.value());
  } catch (const InvalidInput& error) {
    throw error.at("model");
  }
  return record;
}

json plant_to_json(const PlantRecord& plant) {
  json object = json::object();
  if (!plant.name.empty()) object["name"] = plant.name;
  object["model"] =
      plant.mimo ? mimo_plant_model_to_json(*plant.mimo) : plant_model_to_json(plant.model);
  return object;
}

}  // namespace quell::codec
