#include "compensate_command.hpp"

#include <cerrno>
#include <cstdio>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <iostream>
#include <iterator>
#include <sstream>
#include <string>

#include "exit_codes.hpp"
#include "progress_bar.hpp"
#include "quell/codec/enums.hpp"
#include "quell/codec/json_codec.hpp"
#include "quell/codec/toolpath_codec.hpp"
#include "quell/error.hpp"
#include "summary.hpp"

namespace quell::cli {
namespace {

// Thrown for a job file that cannot be read: invalid input, exit 2.
struct UnreadableInput {
  std::string message;
};

std::string read_job_text(const std::string& path, std::istream& in) {
  if (path == "-") {
    return std::string(std::istreambuf_iterator<char>(in), std::istreambuf_iterator<char>());
  }
  std::ifstream file(path, std::ios::binary);
  if (!file) throw UnreadableInput{path + ": cannot open (" + std::strerror(errno) + ")"};
  std::ostringstream text;
  text << file.rdbuf();
  if (file.bad()) throw UnreadableInput{path + ": read error"};
  return std::move(text).str();
}

std::string default_job_id(const std::string& path) {
  if (path == "-") return "stdin";
  return std::filesystem::path(path).stem().string();
}

// Written beside the target and renamed, so a reader never sees half a result.
void write_file_atomically(const std::string& path, const std::string& text) {
  const std::string temporary = path + ".tmp";
  {
    std::ofstream file(temporary, std::ios::binary | std::ios::trunc);
    if (!file) throw std::runtime_error(path + ": cannot write (" + std::strerror(errno) + ")");
    file << text << '\n';
    file.close();
    if (!file) throw std::runtime_error(path + ": write error");
  }
  std::error_code error;
  std::filesystem::rename(temporary, path, error);
  if (error) {
    std::filesystem::remove(temporary, error);
    throw std::runtime_error(path + ": cannot write (" + error.message() + ")");
  }
}

/// `quell compensate PART.gcode --machine MACHINE.json`: the C2 toolpath job they make.
nlohmann::json toolpath_job_json(const CompensateOptions& options, std::string gcode) {
  nlohmann::json machine;
  try {
    machine = codec::parse_json(read_job_text(*options.machine_path, std::cin));
  } catch (const InvalidInput& error) {
    throw InvalidInput("machine", *options.machine_path + ": " + error.what());
  }
  if (!machine.is_object())
    throw InvalidInput("machine", *options.machine_path + ": not an object");
  nlohmann::json job = machine.contains("machine") ? machine : nlohmann::json{{"machine", machine}};
  if (job.contains("toolpath"))
    throw InvalidInput("toolpath", *options.machine_path + " has a toolpath of its own");
  job["toolpath"] = {{"gcode", std::move(gcode)}};
  return job;
}

}  // namespace

int run_compensate(const CompensateOptions& options, std::istream& in, std::ostream& out,
                   std::ostream& err) {
  CompensationResult result;
  std::optional<codec::ToolpathJob> toolpath;
  try {
    const nlohmann::json job_json =
        options.machine_path ? toolpath_job_json(options, read_job_text(options.job_path, in))
                             : codec::parse_json(read_job_text(options.job_path, in));
    // The CLI has no plant store: any plant_id is unknown.
    const codec::VersionedPlantResolver no_plants = [](const codec::PlantReference&) {
      return std::optional<PlantModel>();
    };
    std::optional<CompensationJob> plain;
    if (codec::is_toolpath_job(job_json)) {
      toolpath = codec::read_toolpath_job(job_json, no_plants);
      quell::validate(toolpath->job);
    } else {
      if (options.gcode_path) throw InvalidInput("toolpath", "--gcode needs a toolpath job");
      plain = codec::job_from_json(job_json, codec::no_stored_plants());
    }
    ProgressBar bar(err, "compensate", stderr_is_terminal());
    result = compensate(toolpath ? toolpath->job : *plain, [&bar](double fraction) {
      bar.update(fraction);
      return true;
    });
  } catch (const UnreadableInput& error) {
    err << "error: " << error.message << '\n';
    return kExitInvalidInput;
  } catch (const InvalidInput& error) {
    err << "error: " << error.what() << '\n';
    return kExitInvalidInput;
  }

  const codec::ResultJsonOptions json_options{.include_desired = options.all_series,
                                              .include_uncompensated_output = options.all_series};
  const std::string job_id = options.job_id.value_or(default_job_id(options.job_path));
  std::string text;
  if (toolpath) {  // the toolpath section: the planned axes, path speed, passthrough
    nlohmann::json tree = codec::result_to_json(result, job_id, json_options);
    tree["toolpath"] = codec::toolpath_result_json(*toolpath);
    text = tree.dump(options.pretty ? 2 : -1);
    if (options.gcode_path && result.succeeded()) {
      write_file_atomically(*options.gcode_path,
                            codec::result_to_gcode(tree, job_id, options.chord_tolerance_mm));
    }
  } else {
    text = options.pretty ? codec::result_to_json(result, job_id, json_options).dump(2)
                          : codec::result_to_json_text(result, job_id, json_options);
  }
  if (options.output_path) {
    write_file_atomically(*options.output_path, text);
  } else {
    out << text << '\n' << std::flush;
  }
  if (options.summary) print_summary(result, err);
  if (!result.succeeded()) {
    err << "error: solver status '" << codec::enum_to_string(result.solver.status) << "'";
    if (!result.solver.message.empty()) err << ": " << result.solver.message;
    err << '\n';
    return kExitFailure;
  }
  return kExitSuccess;
}

}  // namespace quell::cli
