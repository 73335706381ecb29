#include "identify_command.hpp"

#include <cerrno>
#include <charconv>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <functional>
#include <iterator>
#include <optional>
#include <sstream>
#include <stdexcept>

#include "exit_codes.hpp"
#include "progress_bar.hpp"
#include "quell/codec/frf_codec.hpp"
#include "quell/codec/json_codec.hpp"
#include "quell/codec/mimo_codec.hpp"
#include "quell/error.hpp"

namespace quell::cli {
namespace {

// Bad command line or unreadable file: exit 2.
struct IdentifyUsageError {
  std::string message;
};

struct IdentifyOptions {
  std::string path;                        ///< "-" reads standard input
  std::optional<std::string> output_path;  ///< empty: standard output
  std::optional<int> modes;                ///< CSV input: required; JSON: overrides "modes"
  std::optional<std::pair<double, double>> band_hz;  ///< CSV input only
  bool unity_dc_gain = false;                        ///< CSV input only
  codec::CsvColumns columns = codec::CsvColumns::kAuto;
  std::optional<bool> csv;  ///< default: by the file name's extension
  std::string name;         ///< CSV input: the plant's name (default: file stem)
  bool pretty = false;
  bool measurement = false;  ///< also print the measurement (and coherence)
  bool help = false;
};

double parse_number(const std::string& text, const std::string& option) {
  double value = 0;
  const auto [end, error] = std::from_chars(text.data(), text.data() + text.size(), value);
  if (error != std::errc() || end != text.data() + text.size()) {
    throw IdentifyUsageError{"option " + option + " needs a number, got '" + text + "'"};
  }
  return value;
}

IdentifyOptions parse_identify(std::span<const std::string> args) {
  IdentifyOptions options;
  std::optional<std::string> path;
  for (std::size_t i = 0; i < args.size(); ++i) {
    const std::string& word = args[i];
    const auto value = [&]() -> const std::string& {
      if (i + 1 >= args.size()) throw IdentifyUsageError{"option " + word + " needs a value"};
      return args[++i];
    };
    if (word == "-h" || word == "--help") {
      options.help = true;
    } else if (word == "-o" || word == "--output") {
      options.output_path = value();
    } else if (word == "--modes") {
      const double modes = parse_number(value(), word);
      if (modes != static_cast<int>(modes) || modes < 1 || modes > kMaxFitModes) {
        throw IdentifyUsageError{"option --modes needs an integer from 1 to " +
                                 std::to_string(kMaxFitModes)};
      }
      options.modes = static_cast<int>(modes);
    } else if (word == "--band-hz") {
      const std::string& band = value();
      const auto comma = band.find_first_of(",:");
      if (comma == std::string::npos) {
        throw IdentifyUsageError{"option --band-hz needs LOW,HIGH in Hz, got '" + band + "'"};
      }
      options.band_hz = {parse_number(band.substr(0, comma), word),
                         parse_number(band.substr(comma + 1), word)};
    } else if (word == "--unity-dc-gain") {
      options.unity_dc_gain = true;
    } else if (word == "--columns") {
      const std::string& columns = value();
      if (columns == "real_imag") {
        options.columns = codec::CsvColumns::kRealImag;
      } else if (columns == "magnitude_phase") {
        options.columns = codec::CsvColumns::kMagnitudePhase;
      } else {
        throw IdentifyUsageError{"option --columns takes real_imag or magnitude_phase, got '" +
                                 columns + "'"};
      }
    } else if (word == "--csv") {
      options.csv = true;
    } else if (word == "--name") {
      options.name = value();
    } else if (word == "--pretty") {
      options.pretty = true;
    } else if (word == "--measurement") {
      options.measurement = true;
    } else if (word.size() > 1 && word.front() == '-') {
      throw IdentifyUsageError{"unknown option '" + word +
                               "' for identify (see quell identify --help)"};
    } else {
      if (path) throw IdentifyUsageError{"identify takes one file, got '" + word + "' as well"};
      path = word;
    }
  }
  if (options.help) return options;
  if (!path) throw IdentifyUsageError{"identify needs a plant file (or - for standard input)"};
  options.path = *path;
  if (!options.csv) options.csv = std::filesystem::path(options.path).extension() == ".csv";
  if (*options.csv && !options.modes) {
    throw IdentifyUsageError{"CSV input needs --modes N (the number of modes to fit)"};
  }
  return options;
}

std::string read_text(const std::string& path, std::istream& in) {
  if (path == "-") {
    return std::string(std::istreambuf_iterator<char>(in), std::istreambuf_iterator<char>());
  }
  std::ifstream file(path, std::ios::binary);
  if (!file) throw IdentifyUsageError{path + ": cannot open (" + std::strerror(errno) + ")"};
  std::ostringstream text;
  text << file.rdbuf();
  if (file.bad()) throw IdentifyUsageError{path + ": read error"};
  return std::move(text).str();
}

std::string stem(const std::string& path) {
  return path == "-" ? "" : std::filesystem::path(path).stem().string();
}

// A C1 plant object {"name", "model"} or a bare model object: the measured plant and its name.
codec::FrfPlant identify_json(const nlohmann::json& document, const IdentifyOptions& options,
                              std::string& name, const std::function<void(double)>& progress) {
  if (!document.is_object()) throw InvalidInput("", "expected a C1 plant or model object");
  const bool is_plant = document.contains("model");
  std::string prefix = is_plant ? "model" : "";
  nlohmann::json model = is_plant ? document.at("model") : document;
  if (is_plant) {
    for (const auto& [key, value] : document.items()) {
      if (key != "name" && key != "model") {
        throw InvalidInput(key, "unknown field; allowed fields: name, model");
      }
    }
    if (document.contains("name")) {
      if (!document["name"].is_string()) throw InvalidInput("name", "expected a string");
      name = document["name"].get<std::string>();
    }
  }
  if (!codec::is_measured_model(model)) {
    const std::string field = prefix.empty() ? "type" : prefix + ".type";
    std::string got = "no type";
    if (model.is_object() && model.contains("type")) got = model["type"].dump();
    throw InvalidInput(
        field, "quell identify needs a measured model, type 'frf' or 'io_data' (got " + got + ")");
  }
  if (options.modes) model["modes"] = *options.modes;
  try {
    codec::MeasuredModel measured = codec::read_measured_model(model);
    measured.options.progress = progress;
    codec::FrfPlant plant = codec::fit_frf_plant(std::move(measured.measurement), measured.options);
    plant.source = measured.source;
    return plant;
  } catch (const InvalidInput& error) {
    if (prefix.empty()) throw;
    throw error.at(prefix);
  }
}

// An FRF matrix ("frf_matrix", plant or bare model object): the coupled group's mimo_modal
// plant, or nullopt when the document is something else.
std::optional<nlohmann::json> identify_matrix(const nlohmann::json& document,
                                              const IdentifyOptions& options,
                                              const std::string& fallback_name) {
  if (!document.is_object()) return std::nullopt;
  const bool is_plant = document.contains("model");
  nlohmann::json model = is_plant ? document.at("model") : document;
  if (!codec::is_frf_matrix_model(model)) return std::nullopt;
  if (options.modes) model["modes"] = *options.modes;
  std::string name = options.name.empty() ? fallback_name : options.name;
  if (is_plant && document.contains("name") && document["name"].is_string())
    name = document["name"].get<std::string>();
  try {
    const codec::FrfMatrixInput input = codec::read_frf_matrix(model);
    return codec::identified_mimo_plant_to_json(
        name, fit_mimo_modal_model(input.measurement, input.options));
  } catch (const InvalidInput& error) {
    if (!is_plant) throw;
    throw error.at("model");
  }
}

void write_output(const IdentifyOptions& options, const std::string& text, std::ostream& out) {
  if (!options.output_path) {
    out << text << '\n' << std::flush;
    return;
  }
  const std::string temporary = *options.output_path + ".tmp";
  {
    std::ofstream file(temporary, std::ios::binary | std::ios::trunc);
    if (!file) {
      throw std::runtime_error(*options.output_path + ": cannot write (" + std::strerror(errno) +
                               ")");
    }
    file << text << '\n';
    file.close();
    if (!file) throw std::runtime_error(*options.output_path + ": write error");
  }
  std::error_code error;
  std::filesystem::rename(temporary, *options.output_path, error);
  if (error) {
    std::filesystem::remove(temporary, error);
    throw std::runtime_error(*options.output_path + ": cannot write (" + error.message() + ")");
  }
}

}  // namespace

std::string identify_usage_text() {
  return R"(Usage: quell identify PLANT.json [options]
       quell identify FRF.csv --modes N [options]

Fits the modal model of Eq. 1 to a measured plant and prints the C1 plant (type modal) with
its fit quality ("fit": relative_rms_error, band_hz, per_mode, ...). PLANT.json is a C1 plant
or model object of type "frf" (frequency_hz, real, imag, modes, band_hz?, weights?,
unity_dc_gain?) or "io_data" (sample_time_s, input, output, modes, segment_length?, ...);
'-' reads standard input. A .csv file holds frequency,real,imag or
frequency,magnitude_db,phase_deg rows (header optional). A model of type "frf_matrix"
(frequency_hz, real[i][j], imag[i][j] for output i and input j, modes) gives a coupled axis
group's plant of type mimo_modal with its fit per channel.

Options:
  -o, --output FILE     Write the plant to FILE instead of standard output.
  --modes N             Number of modes (required for CSV; overrides "modes" in JSON).
  --band-hz LOW,HIGH    Fit only this band (CSV input).
  --unity-dc-gain       Constrain sum alpha_i / w_i^2 = 1 (CSV input).
  --columns KIND        CSV columns without a header: real_imag (default) or magnitude_phase.
  --csv                 Read the file as CSV whatever its name.
  --name NAME           The plant's name (CSV input; default: the file's stem).
  --measurement         Also print the measurement (and coherence for io_data).
  --pretty              Indent the JSON.

Exit status: 0 fitted; 2 invalid input ("error: <field>: <problem>"); 1 other failure.
)";
}

int run_identify(std::span<const std::string> args, std::istream& in, std::ostream& out,
                 std::ostream& err) {
  IdentifyOptions options;
  codec::FrfPlant plant;
  std::string name;
  try {
    options = parse_identify(args);
    if (options.help) {
      out << identify_usage_text();
      return kExitSuccess;
    }
    const std::string text = read_text(options.path, in);
    ProgressBar bar(err, "identify", stderr_is_terminal());
    const auto progress = [&bar](double fraction) { bar.update(fraction); };
    if (*options.csv) {
      FrfData frf = codec::frf_from_csv(text, options.columns);
      frf.band_hz = options.band_hz;
      plant = codec::fit_frf_plant(
          std::move(frf),
          {.modes = *options.modes, .unity_dc_gain = options.unity_dc_gain, .progress = progress});
      name = options.name.empty() ? stem(options.path) : options.name;
    } else {
      if (options.band_hz || options.unity_dc_gain) {
        throw IdentifyUsageError{
            "--band-hz and --unity-dc-gain are for CSV input; give band_hz "
            "and unity_dc_gain in the JSON model"};
      }
      const nlohmann::json document = codec::parse_json(text);
      if (const auto matrix = identify_matrix(document, options, "")) {
        write_output(options, matrix->dump(options.pretty ? 2 : -1), out);
        return kExitSuccess;
      }
      plant = identify_json(document, options, name, progress);
    }
  } catch (const IdentifyUsageError& error) {
    err << "error: " << error.message << '\n';
    return kExitInvalidInput;
  } catch (const InvalidInput& error) {
    err << "error: " << error.what() << '\n';
    return kExitInvalidInput;
  }
  const nlohmann::json result = codec::identified_plant_to_json(name, plant, options.measurement);
  write_output(options, result.dump(options.pretty ? 2 : -1), out);
  return kExitSuccess;
}

}  // namespace quell::cli
