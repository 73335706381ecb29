// Settings of `quell serve`, from a JSON config file and the command line (which wins).
#pragma once

#include <cstddef>
#include <cstdint>
#include <filesystem>
#include <optional>
#include <span>
#include <string>

namespace quell::cli {

struct ServeOptions {
  std::string host = "127.0.0.1";  ///< --listen host part
  std::uint16_t port = 8080;       ///< --listen port part; 0 picks a free port
  std::filesystem::path data_dir;  ///< --data; default from the environment
  /// --store: "" keeps everything in files under --data; "postgresql://..." in that database
  std::string store;
  std::string replica_id;     ///< --replica-id: its name in the shared queue; "": hostname-pid
  double lease_seconds = 10;  ///< --lease-s: a claimed job's lease (shared queue), s
  int workers = 1;            ///< --workers; default: hardware threads
  std::size_t queue_capacity = 64;
  std::optional<std::filesystem::path> token_file;  ///< one admin tenant (access.hpp)
  std::optional<std::filesystem::path> tokens;      ///< --tokens: the tenants file
  std::size_t max_connections = 256;                ///< open connections; beyond: 503 and closed
  std::filesystem::path tls_cert;  ///< --tls-cert: PEM chain; with tls_key, HTTPS only
  std::filesystem::path tls_key;   ///< --tls-key: PEM private key
  bool allow_remote_without_token = false;
  std::filesystem::path web_root;  ///< --web-root; default: the source tree's web/
  double grace_seconds = 30;       ///< SIGTERM waits this long for running jobs, s
  std::size_t max_body_bytes = 64u << 20;
  std::size_t max_samples = 2'000'000;  ///< per axis of a REST job
  /// Estimated memory of one job (core estimate_memory); 0: physical memory / (workers + 1).
  std::uint64_t max_job_bytes = 0;
  /// Retention of finished jobs (0: no limit): the oldest are deleted beyond any of these.
  std::size_t retention_max_jobs = 0;
  std::uint64_t retention_max_bytes = 0;
  double retention_max_age_seconds = 0;
  int io_threads = 1;
  int handler_threads = 2;
  bool preload_seed = false;
  bool no_fsync = false;  ///< skip fsync of stored files (crash-safe, not power-loss-safe)
  std::filesystem::path seed_plants;           ///< C1 list: {"plants": [{"name", "model"}, ...]}
  std::filesystem::path seed_job;              ///< C2 job
  std::optional<int> dds_domain;               ///< --dds-domain: serve DDS (C6) on this domain
  std::filesystem::path dds_qos;               ///< --dds-qos: QoS profiles (proto/quell_qos.xml)
  std::string dds_profile = "quell_loopback";  ///< --dds-profile: participant profile
  std::filesystem::path dds_security;      ///< --dds-security: identity files; empty: no security
  double dds_stream_timeout_seconds = 10;  ///< a silent stream is closed after this
};

/// Where things are when not configured: --data from XDG_STATE_HOME / HOME, --web-root and the
/// seed files from share/quell of the prefix the program is installed in, else from the source
/// tree, else from the configured install prefix.
ServeOptions default_serve_options();

/// Parses the words after "serve". Throws UsageError for unknown options, bad values, or an
/// unreadable / invalid --config file.
ServeOptions parse_serve_options(std::span<const std::string> args);

/// "HOST:PORT" / "[v6]:PORT" / ":PORT" -> host, port. Throws UsageError.
void parse_listen(const std::string& listen, ServeOptions& options);

}  // namespace quell::cli
