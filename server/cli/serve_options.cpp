#include "serve_options.hpp"

#include <cmath>
#include <cstdlib>
#include <fstream>
#include <functional>
#include <map>
#include <sstream>
#include <thread>

#include <nlohmann/json.hpp>

#include "arguments.hpp"

#ifndef QUELL_SOURCE_DIR
#define QUELL_SOURCE_DIR ""
#endif
#ifndef QUELL_INSTALL_DATA_DIR
#define QUELL_INSTALL_DATA_DIR ""
#endif

namespace quell::cli {
namespace {

namespace fs = std::filesystem;
using nlohmann::json;

// share/quell beside the running program's bin/ (an installed prefix, wherever it was
// installed to), or empty when the program does not run from such a prefix.
fs::path installed_beside_program() {
  std::error_code error;
  const fs::path program = fs::read_symlink("/proc/self/exe", error);
  if (error) return {};
  const fs::path share = program.parent_path().parent_path() / "share" / "quell";
  return fs::is_directory(share, error) ? share : fs::path{};
}

long long parse_integer(const std::string& name, const std::string& text, long long min,
                        long long max) {
  std::size_t used = 0;
  long long value = 0;
  try {
    value = std::stoll(text, &used);
  } catch (const std::exception&) {
    used = 0;
  }
  if (used != text.size() || text.empty()) {
    throw UsageError(name + " needs a whole number, got '" + text + "'");
  }
  if (value < min || value > max) {
    throw UsageError(name + " must be in [" + std::to_string(min) + ", " + std::to_string(max) +
                     "], got " + text);
  }
  return value;
}

double parse_seconds(const std::string& name, const std::string& text, double max = 86400) {
  std::size_t used = 0;
  double value = -1;
  try {
    value = std::stod(text, &used);
  } catch (const std::exception&) {
    used = 0;
  }
  if (used != text.size() || !(value >= 0) || value > max) {
    throw UsageError(name + " needs seconds in [0, " + std::to_string(std::llround(max)) +
                     "], got '" + text + "'");
  }
  return value;
}

// One setting, as set by either a config key or a command-line option (same name with '_'
// for '-'). Values arrive as text so that both sources share the checks.
using Setter = std::function<void(ServeOptions&, const std::string& name, const std::string&)>;

const std::map<std::string, Setter>& setters() {
  static const std::map<std::string, Setter> table{
      {"listen",
       [](ServeOptions& o, const std::string&, const std::string& v) { parse_listen(v, o); }},
      {"data", [](ServeOptions& o, const std::string&, const std::string& v) { o.data_dir = v; }},
      {"store",
       [](ServeOptions& o, const std::string& n, const std::string& v) {
         if (!v.empty() && !v.starts_with("postgresql://") && !v.starts_with("postgres://")) {
           throw UsageError(n + " needs a postgresql://... URI");
         }
         o.store = v;
       }},
      {"replica_id",
       [](ServeOptions& o, const std::string& n, const std::string& v) {
         if (v.empty() || v.size() > 128) throw UsageError(n + " needs 1..128 characters");
         o.replica_id = v;
       }},
      {"lease_s",
       [](ServeOptions& o, const std::string& n, const std::string& v) {
         o.lease_seconds = parse_seconds(n, v, 3600);
         if (o.lease_seconds < 0.3) throw UsageError(n + " needs at least 0.3 seconds");
       }},
      {"workers",
       [](ServeOptions& o, const std::string& n, const std::string& v) {
         o.workers = static_cast<int>(parse_integer(n, v, 0, 1024));
       }},
      {"queue_capacity",
       [](ServeOptions& o, const std::string& n, const std::string& v) {
         o.queue_capacity = static_cast<std::size_t>(parse_integer(n, v, 1, 1'000'000));
       }},
      {"token_file",
       [](ServeOptions& o, const std::string&, const std::string& v) { o.token_file = v; }},
      {"tls_cert",
       [](ServeOptions& o, const std::string&, const std::string& v) { o.tls_cert = v; }},
      {"tls_key", [](ServeOptions& o, const std::string&, const std::string& v) { o.tls_key = v; }},
      {"tokens", [](ServeOptions& o, const std::string&, const std::string& v) { o.tokens = v; }},
      {"max_connections",
       [](ServeOptions& o, const std::string& n, const std::string& v) {
         o.max_connections = static_cast<std::size_t>(parse_integer(n, v, 1, 1'000'000));
       }},
      {"web_root",
       [](ServeOptions& o, const std::string&, const std::string& v) { o.web_root = v; }},
      {"grace_seconds", [](ServeOptions& o, const std::string& n,
                           const std::string& v) { o.grace_seconds = parse_seconds(n, v); }},
      {"max_body_bytes",
       [](ServeOptions& o, const std::string& n, const std::string& v) {
         o.max_body_bytes = static_cast<std::size_t>(parse_integer(n, v, 1024, 1LL << 32));
       }},
      {"max_samples",
       [](ServeOptions& o, const std::string& n, const std::string& v) {
         o.max_samples = static_cast<std::size_t>(parse_integer(n, v, 1, 10'000'000));
       }},
      {"max_job_bytes",
       [](ServeOptions& o, const std::string& n, const std::string& v) {
         o.max_job_bytes = static_cast<std::uint64_t>(parse_integer(n, v, 1 << 20, 1LL << 50));
       }},
      {"retention_max_jobs",
       [](ServeOptions& o, const std::string& n, const std::string& v) {
         o.retention_max_jobs = static_cast<std::size_t>(parse_integer(n, v, 0, 100'000'000));
       }},
      {"retention_max_bytes",
       [](ServeOptions& o, const std::string& n, const std::string& v) {
         o.retention_max_bytes = static_cast<std::uint64_t>(parse_integer(n, v, 0, 1LL << 50));
       }},
      {"retention_max_age",
       [](ServeOptions& o, const std::string& n, const std::string& v) {
         o.retention_max_age_seconds = parse_seconds(n, v, 1e9);  // ~30 years
       }},
      {"io_threads",
       [](ServeOptions& o, const std::string& n, const std::string& v) {
         o.io_threads = static_cast<int>(parse_integer(n, v, 1, 64));
       }},
      {"handler_threads",
       [](ServeOptions& o, const std::string& n, const std::string& v) {
         o.handler_threads = static_cast<int>(parse_integer(n, v, 1, 64));
       }},
      {"seed_plants",
       [](ServeOptions& o, const std::string&, const std::string& v) { o.seed_plants = v; }},
      {"seed_job",
       [](ServeOptions& o, const std::string&, const std::string& v) { o.seed_job = v; }},
      {"dds_domain",
       [](ServeOptions& o, const std::string& n, const std::string& v) {
         o.dds_domain = static_cast<int>(parse_integer(n, v, 0, 232));  // RTPS port mapping
       }},
      {"dds_qos", [](ServeOptions& o, const std::string&, const std::string& v) { o.dds_qos = v; }},
      {"dds_profile",
       [](ServeOptions& o, const std::string&, const std::string& v) { o.dds_profile = v; }},
      {"dds_security",
       [](ServeOptions& o, const std::string&, const std::string& v) { o.dds_security = v; }},
      {"dds_stream_timeout",
       [](ServeOptions& o, const std::string& n, const std::string& v) {
         o.dds_stream_timeout_seconds = parse_seconds(n, v);
       }},
  };
  return table;
}

// Flags without a value; in a config file they are JSON booleans.
const std::map<std::string, bool ServeOptions::*>& flags() {
  static const std::map<std::string, bool ServeOptions::*> table{
      {"allow_remote_without_token", &ServeOptions::allow_remote_without_token},
      {"preload_seed", &ServeOptions::preload_seed},
      {"no_fsync", &ServeOptions::no_fsync},
  };
  return table;
}

void apply_config(const fs::path& path, ServeOptions& options) {
  std::ifstream file(path);
  if (!file) throw UsageError("cannot read config file " + path.string());
  std::ostringstream text;
  text << file.rdbuf();
  json config;
  try {
    config = json::parse(text.str());
  } catch (const json::exception& error) {
    throw UsageError("config file " + path.string() + " is not valid JSON: " + error.what());
  }
  if (!config.is_object())
    throw UsageError("config file " + path.string() + " must hold an object");
  for (const auto& [key, value] : config.items()) {
    const std::string name = "config key '" + key + "'";
    if (const auto flag = flags().find(key); flag != flags().end()) {
      if (!value.is_boolean()) throw UsageError(name + " must be true or false");
      options.*(flag->second) = value.get<bool>();
      continue;
    }
    const auto setter = setters().find(key);
    if (setter == setters().end()) throw UsageError("unknown " + name + " in " + path.string());
    std::string text_value;
    if (value.is_string()) {
      text_value = value.get<std::string>();
    } else if (value.is_number()) {
      text_value = value.dump();
    } else {
      throw UsageError(name + " must be a string or a number");
    }
    // Relative paths in a config file are relative to the file, not to the working directory.
    const bool is_path = key == "data" || key == "token_file" || key == "tokens" ||
                         key == "tls_cert" || key == "tls_key" || key == "web_root" ||
                         key == "seed_plants" || key == "seed_job" || key == "dds_qos" ||
                         key == "dds_security";
    if (is_path && fs::path(text_value).is_relative()) {
      text_value = (path.parent_path() / text_value).string();
    }
    setter->second(options, name, text_value);
  }
}

}  // namespace

void parse_listen(const std::string& listen, ServeOptions& options) {
  const std::size_t colon = listen.rfind(':');
  if (colon == std::string::npos) {
    throw UsageError("--listen needs HOST:PORT, got '" + listen + "'");
  }
  std::string host = listen.substr(0, colon);
  if (host.size() >= 2 && host.front() == '[' && host.back() == ']') {
    host = host.substr(1, host.size() - 2);
  }
  options.host = host.empty() ? "127.0.0.1" : host;
  options.port = static_cast<std::uint16_t>(
      parse_integer("--listen port", listen.substr(colon + 1), 0, 65535));
}

ServeOptions default_serve_options() {
  ServeOptions options;
  if (const char* state = std::getenv("XDG_STATE_HOME"); state && *state) {
    options.data_dir = fs::path(state) / "quell";
  } else if (const char* home = std::getenv("HOME"); home && *home) {
    options.data_dir = fs::path(home) / ".local" / "state" / "quell";
  } else {
    options.data_dir = "quell-data";
  }
  options.workers = static_cast<int>(std::max(1u, std::thread::hardware_concurrency()));
  const fs::path source = QUELL_SOURCE_DIR;
  const fs::path installed = QUELL_INSTALL_DATA_DIR;
  // A program run from an installed prefix uses that prefix's files first (wherever it was
  // installed to); one in the build tree has none and uses the source tree's.
  const fs::path beside = installed_beside_program();
  const auto find = [&](std::initializer_list<fs::path> in_source, const fs::path& name) {
    std::error_code error;
    if (!beside.empty() && fs::exists(beside / name, error)) return beside / name;
    for (const fs::path& candidate : in_source) {
      if (fs::exists(candidate, error)) return candidate;
    }
    return fs::exists(installed / name, error) ? installed / name : *in_source.begin();
  };
  options.web_root = find({source / "web"}, "web");
  options.seed_plants =
      find({source / ".." / "shared" / "data" / "seed_table1_plants.json",
            source / "tests" / "integration" / "data" / "seed_table1_plants.json"},
           "seed_table1_plants.json");
  options.seed_job =
      find({source / "tests" / "data" / "seed_butterfly_job.json"}, "seed_butterfly_job.json");
  options.dds_qos = find({source / "proto" / "quell_qos.xml"}, "quell_qos.xml");
  return options;
}

ServeOptions parse_serve_options(std::span<const std::string> args) {
  ServeOptions options = default_serve_options();
  // The config file first, wherever --config appears, so that the command line wins.
  for (std::size_t i = 0; i < args.size(); ++i) {
    if (args[i] == "--config") {
      if (i + 1 >= args.size()) throw UsageError("option --config needs a value");
      apply_config(args[i + 1], options);
    } else if (args[i].starts_with("--config=")) {
      apply_config(args[i].substr(9), options);
    }
  }
  for (std::size_t i = 0; i < args.size(); ++i) {
    const std::string& word = args[i];
    if (!word.starts_with("--")) throw UsageError("serve takes no argument '" + word + "'");
    std::string name = word.substr(2);
    std::optional<std::string> value;
    if (const std::size_t equals = name.find('='); equals != std::string::npos) {
      value = name.substr(equals + 1);
      name.resize(equals);
    }
    std::string key = name;
    for (char& c : key) {
      if (c == '-') c = '_';
    }
    if (key == "max_samples_per_axis") key = "max_samples";
    if (key == "config") {
      if (!value) ++i;
      continue;
    }
    if (const auto flag = flags().find(key); flag != flags().end()) {
      if (value) throw UsageError("option --" + name + " takes no value");
      options.*(flag->second) = true;
      continue;
    }
    const auto setter = setters().find(key);
    if (setter == setters().end()) {
      throw UsageError("unknown option '" + word + "' for serve (see quell --help)");
    }
    if (!value) {
      if (i + 1 >= args.size()) throw UsageError("option --" + name + " needs a value");
      value = args[++i];
    }
    setter->second(options, "--" + name, *value);
  }
  return options;
}

}  // namespace quell::cli
