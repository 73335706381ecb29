#include "serve_command.hpp"

#include <unistd.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdlib>
#include <fstream>
#include <map>
#include <sstream>

#include "arguments.hpp"
#include "exit_codes.hpp"
#include "quell/codec/json_codec.hpp"
#include "quell/dds/front.hpp"
#include "quell/http/server.hpp"
#include "quell/service/log.hpp"
#include "quell/service/service.hpp"
#include "serve_options.hpp"

namespace quell::cli {
namespace {

namespace fs = std::filesystem;
using nlohmann::json;

std::string read_text(const fs::path& path, const char* what) {
  std::ifstream file(path, std::ios::binary);
  if (!file) throw UsageError(std::string("cannot read ") + what + " " + path.string());
  std::ostringstream text;
  text << file.rdbuf();
  return text.str();
}

std::string read_token(const fs::path& path) {
  std::string token = read_text(path, "token file");
  // Files usually end in a newline; the token is the text without surrounding whitespace.
  const auto first = token.find_first_not_of(" \t\r\n");
  const auto last = token.find_last_not_of(" \t\r\n");
  if (first == std::string::npos) throw UsageError("token file " + path.string() + " is empty");
  token = token.substr(first, last - first + 1);
  if (token.find_first_of(" \t\r\n") != std::string::npos) {
    throw UsageError("token file " + path.string() + " must hold one token without spaces");
  }
  return token;
}

// --preload-seed: the seed's plants under their names as ids, and the seed job (referring to
// them by plant_id) queued once, when the service has no job yet.
void preload_seed(const ServeOptions& options, service::Service& service) {
  const json plants = json::parse(read_text(options.seed_plants, "seed plants"));
  std::map<std::string, std::string> ids;  // plant name -> id
  for (const json& plant : plants.at("plants")) {
    codec::PlantRecord record = codec::plant_from_json(plant);
    const std::string id = record.name;
    service.plants().add(std::move(record), id);
    ids[id] = id;
  }
  if (!service.jobs().list(1).empty()) return;
  json job = json::parse(read_text(options.seed_job, "seed job"));
  for (json& axis : job.at("axes")) {
    const std::string name = axis.contains("plant") ? axis["plant"].value("name", "") : "";
    if (ids.count(name) != 0) {
      axis.erase("plant");
      axis["plant_id"] = name;
    }
  }
  service::HttpRequest request{.method = "POST", .target = "/api/v1/jobs", .body = job.dump()};
  request.headers.emplace_back("content-type", "application/json");
  const service::HttpResponse response = service.handle_as(request, service::Caller{});
  if (response.status != 202) {
    throw std::runtime_error("the seed job was refused: " + response.body);
  }
  service::log_line("info", {{"event", "preloaded"},
                             {"plants", plants.at("plants").size()},
                             {"job", json::parse(response.body).at("id")}});
}

}  // namespace

int run_serve(std::span<const std::string> args, std::ostream& out, std::ostream& err) {
  ServeOptions options;
  service::ServiceConfig config;
  try {
    options = parse_serve_options(args);
    if (options.tokens) {
      try {
        config.tenants = service::load_tenants(*options.tokens);
      } catch (const std::invalid_argument& error) {
        throw UsageError(std::string("--tokens: ") + error.what());
      }
    }
    if (options.token_file) {
      // The single token of older setups: a tenant "admin" with every scope.
      service::Tenant admin = service::admin_tenant(read_token(*options.token_file));
      for (const service::Tenant& tenant : config.tenants) {
        if (tenant.name == admin.name || tenant.token_sha256 == admin.token_sha256) {
          throw UsageError("--token-file: its tenant 'admin' (or its token) is also in --tokens");
        }
      }
      config.tenants.push_back(std::move(admin));
    }
    if (options.tls_cert.empty() != options.tls_key.empty()) {
      throw UsageError("--tls-cert and --tls-key go together");
    }
    bool loopback = false;
    try {
      loopback = http::is_loopback_host(options.host);
    } catch (const std::invalid_argument& error) {
      throw UsageError(std::string("--listen: ") + error.what());
    }
    if (!loopback && config.tenants.empty()) {
      if (!options.allow_remote_without_token) {
        throw UsageError("refusing to listen on non-loopback address " + options.host +
                         " without --tokens or --token-file (override with "
                         "--allow-remote-without-token)");
      }
      service::log_line("warning",
                        {{"event", "open_to_network"},
                         {"message", "serving " + options.host +
                                         " without a token: anyone who reaches the port can "
                                         "read, submit and delete every job and plant"}});
    }
  } catch (const UsageError& error) {
    err << "error: " << error.what() << '\n';
    return kExitInvalidInput;
  }
  config.data_dir = options.data_dir;
  config.store = options.store;
  config.replica_id = options.replica_id;
  config.lease = std::chrono::milliseconds(std::llround(options.lease_seconds * 1e3));
  config.web_root = options.web_root;
  config.workers = options.workers;
  config.queue_capacity = options.queue_capacity;
  config.fsync = !options.no_fsync;
  config.limits.max_body_bytes = options.max_body_bytes;
  config.limits.max_samples_per_axis = options.max_samples;
  // Every worker may hold a job at its peak; one share is left for everything else.
  const auto physical = static_cast<std::uint64_t>(sysconf(_SC_PHYS_PAGES)) *
                        static_cast<std::uint64_t>(sysconf(_SC_PAGE_SIZE));
  config.limits.max_job_bytes =
      options.max_job_bytes > 0
          ? options.max_job_bytes
          : physical / static_cast<std::uint64_t>(std::max(1, options.workers) + 1);
  config.retention = {.max_jobs = options.retention_max_jobs,
                      .max_bytes = options.retention_max_bytes,
                      .max_age = std::chrono::milliseconds(
                          static_cast<std::int64_t>(options.retention_max_age_seconds * 1000))};

  try {
    service::Service service(config);
    for (const std::string& message : service.start()) {
      service::log_line("warning", {{"event", "startup"}, {"message", message}});
    }
    if (options.preload_seed) preload_seed(options, service);
    http::ServerOptions server_options{
        .host = options.host,
        .port = options.port,
        .io_threads = options.io_threads,
        .handler_threads = options.handler_threads,
        .grace = std::chrono::milliseconds(static_cast<long long>(options.grace_seconds * 1e3))};
    server_options.limits.max_body_bytes = options.max_body_bytes;
    server_options.limits.max_connections = options.max_connections;
    server_options.tls_cert = options.tls_cert;
    server_options.tls_key = options.tls_key;
    http::Server server(server_options, service);
    // After the HTTP server (which owns the signal handling), so that it is deleted first:
    // SIGINT/SIGTERM delete the DDS participant and leave nothing in /dev/shm.
    std::unique_ptr<dds::DdsFront> dds_front;
    if (options.dds_domain) {
      dds_front = std::make_unique<dds::DdsFront>(
          dds::DdsConfig{.domain = *options.dds_domain,
                         .qos_file = options.dds_qos,
                         .participant_profile = options.dds_profile,
                         .security_dir = options.dds_security},
          service,
          dds::DdsFrontOptions{.stream_timeout = std::chrono::milliseconds(static_cast<long long>(
                                   options.dds_stream_timeout_seconds * 1e3))});
      service::log_line("info", {{"event", "dds_serving"},
                                 {"domain", *options.dds_domain},
                                 {"profile", options.dds_profile},
                                 {"security", !options.dds_security.empty()},
                                 {"qos", options.dds_qos.string()}});
    }
    service::log_line("info", {{"event", "listening"},
                               {"url", server.url()},
                               {"data", config.data_dir.string()},
                               {"store", config.store.empty() ? "files" : "postgresql"},
                               {"web_root", config.web_root.string()},
                               {"workers", config.workers},
                               {"queue_capacity", config.queue_capacity},
                               {"tenants", config.tenants.size()},
                               {"max_connections", options.max_connections}});
    out << "quell: listening on " << server.url() << std::endl;
    const bool drained = server.run();
    dds_front.reset();  // before a possible _Exit below
    service::log_line("info", {{"event", "stopped"}, {"drained", drained}});
    if (!drained) {
      // Jobs still running past the grace period stay unfinished on disk and are re-queued on
      // the next start; their threads cannot be joined, so leave without destructors.
      out.flush();
      std::_Exit(kExitSuccess);
    }
    return kExitSuccess;
  } catch (const UsageError& error) {
    err << "error: " << error.what() << '\n';
    return kExitInvalidInput;
  } catch (const std::exception& error) {
    err << "error: " << error.what() << '\n';
    return kExitFailure;
  }
}

}  // namespace quell::cli
