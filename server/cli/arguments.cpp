#include "arguments.hpp"

#include <string>

namespace quell::cli {
namespace {

// "--name=value" or "--name value" / "-o value"; advances `i` past a separate value.
std::optional<std::string> option_value(std::span<const std::string> args, std::size_t& i,
                                        std::string_view short_name, std::string_view long_name) {
  const std::string& word = args[i];
  if (word == short_name || word == long_name) {
    if (i + 1 >= args.size()) throw UsageError("option " + word + " needs a value");
    return args[++i];
  }
  const std::string prefix = std::string(long_name) + "=";
  if (!long_name.empty() && word.starts_with(prefix)) return word.substr(prefix.size());
  return std::nullopt;
}

CompensateOptions parse_compensate(std::span<const std::string> args) {
  CompensateOptions options;
  std::optional<std::string> job_path;
  bool options_done = false;
  for (std::size_t i = 0; i < args.size(); ++i) {
    const std::string& word = args[i];
    const bool is_option = !options_done && word.size() > 1 && word.front() == '-';
    if (!is_option) {
      if (job_path) throw UsageError("compensate takes one job file, got '" + word + "' as well");
      job_path = word;
      continue;
    }
    if (word == "--") {
      options_done = true;
    } else if (auto output = option_value(args, i, "-o", "--output")) {
      options.output_path = *output;
    } else if (auto id = option_value(args, i, "", "--job-id")) {
      options.job_id = *id;
    } else if (word == "--summary") {
      options.summary = true;
    } else if (word == "--pretty") {
      options.pretty = true;
    } else if (word == "--all-series") {
      options.all_series = true;
    } else if (auto machine = option_value(args, i, "", "--machine")) {
      options.machine_path = *machine;
    } else if (auto gcode = option_value(args, i, "", "--gcode")) {
      options.gcode_path = *gcode;
    } else if (auto tolerance = option_value(args, i, "", "--chord-tolerance")) {
      std::size_t used = 0;
      try {
        options.chord_tolerance_mm = std::stod(*tolerance, &used);
      } catch (const std::exception&) {
        used = 0;
      }
      if (used != tolerance->size() || !(options.chord_tolerance_mm > 0))
        throw UsageError("--chord-tolerance needs a number > 0 (mm), got '" + *tolerance + "'");
    } else {
      throw UsageError("unknown option '" + word + "' for compensate (see quell --help)");
    }
  }
  if (!job_path) throw UsageError("compensate needs a job file (or - for standard input)");
  options.job_path = *job_path;
  return options;
}

}  // namespace

Request parse_arguments(std::span<const std::string> args) {
  if (args.empty()) throw UsageError("no command given (see quell --help)");
  const std::string& command = args.front();
  if (command == "-h" || command == "--help" || command == "help") return ShowHelp{};
  if (command == "--version" || command == "version") return ShowVersion{};
  const auto rest = args.subspan(1);
  for (const std::string& word : rest) {
    if (word == "-h" || word == "--help") return ShowHelp{};
  }
  if (command == "compensate") return parse_compensate(rest);
  if (command == "serve") return ServeCommand{{rest.begin(), rest.end()}};
  if (command == "identify") return UnavailableCommand{command};
  throw UsageError("unknown command '" + command + "' (see quell --help)");
}

std::string usage_text() {
  return R"(Usage: quell <command> [options]

Commands:
  compensate JOB.json [options]   Compensate the C2 job in JOB.json ('-' reads standard
                                  input) and print the C3 result JSON on standard output.
      -o, --output FILE           Write the result to FILE instead.
      --summary                   Print the RMS and max errors per axis, before and after
                                  compensation, on standard error.
      --pretty                    Indent the result JSON.
      --job-id ID                 The result's job_id (default: the job file's name).
      --all-series                Also give each axis' desired and uncompensated output.
  compensate PART.gcode --machine MACHINE.json [options]
                                  Plan the G-code on the machine (C2 "machine", or a C2 job
                                  with "machine" and other options) and compensate it; the
                                  result has a "toolpath" section.
      --gcode FILE                Also write the compensated command as G-code (toolpath jobs).
      --chord-tolerance MM        Its chord tolerance (default 0.001 mm).
  identify PLANT.json [options]   Fit a modal model to a measured FRF or excitation record
                                  (frf, io_data or CSV; see quell identify --help).
  serve [options]                 Run the REST service (contract C5).
      --listen HOST:PORT          Address to listen on (default 127.0.0.1:8080; port 0 picks
                                  a free one). The bound URL is printed on standard output.
      --data DIR                  Plants, jobs and results (default $XDG_STATE_HOME/quell or
                                  ~/.local/state/quell).
      --store URI                 Keep plants, jobs and results in PostgreSQL instead
                                  (postgresql://user@host:port/db; --data then holds only a
                                  cache of results to stream). Replicas on one database
                                  share its job queue (server/README.md).
      --replica-id NAME           This replica's name in job leases (default hostname-pid).
      --lease-s S                 A claimed job's lease, renewed every third (default 10);
                                  a dead replica's jobs run again after it.
      --workers N                 Solver threads (default: hardware threads; 0 runs no job).
      --queue-capacity N          Queued jobs before POST /jobs answers 503 (default 64).
      --tokens FILE               Tenants with tokens and scopes (read, submit, admin), JSON:
                                  {"tenants": [{"name", "token_sha256", "scopes"}]}; every
                                  route but the health check and the dashboard's files then
                                  needs "Authorization: Bearer <token>".
      --token-file FILE           One token (plain text) for a tenant "admin" with every scope.
      --allow-remote-without-token  Allow a non-loopback --listen without a token.
      --max-connections N         Open connections; beyond, 503 and close (default 256).
      --tls-cert FILE             Serve HTTPS only, with this PEM certificate chain
      --tls-key FILE              and this PEM private key (both or neither).
      --web-root DIR              Dashboard files served at / (default: the source tree's web/).
      --grace-seconds S           How long SIGTERM waits for running jobs (default 30).
      --max-body-bytes N          Largest request body (default 67108864).
      --max-samples N             Largest desired series per axis of a REST job (default 2000000).
      --max-job-bytes B           Largest estimated memory of one job (default: physical memory
                                  / (workers + 1)); larger jobs get 413 with the field.
      --retention-max-jobs N      Keep at most N finished jobs (the oldest are deleted; default:
      --retention-max-bytes B     all), at most B bytes of their stored records and results,
      --retention-max-age S       and none finished more than S seconds ago.
      --no-fsync                  Do not fsync stored files: still safe if the process
                                  crashes, not if the machine loses power.
      --preload-seed              Store the seed's Table 1 plants and queue the seed job.
      --seed-plants FILE          Plants for --preload-seed (C1 list file).
      --seed-job FILE             Job for --preload-seed (C2).
      --dds-domain N              Also serve DDS (contract C6) on domain N (off by default).
      --dds-qos FILE              DDS QoS profiles (default: proto/quell_qos.xml).
      --dds-profile NAME          Participant profile: quell_loopback (default, this machine
                                  only) or quell_network.
      --dds-security DIR          DDS Security (authentication, access control, encryption)
                                  with the identity in DIR (proto/security/make_identities.sh).
      --dds-stream-timeout S      Close a stream that sent nothing for S seconds (default 10).
      --config FILE               JSON file with the same settings (keys: listen, data, store, replica_id, lease_s, workers,
                                  queue_capacity, tokens, token_file, max_connections, tls_cert,
                                  tls_key,
                                  allow_remote_without_token,
                                  web_root, grace_seconds, max_body_bytes, max_samples,
                                  max_job_bytes, retention_max_jobs, retention_max_bytes,
                                  retention_max_age,
                                  io_threads, handler_threads, preload_seed, seed_plants,
                                  seed_job, no_fsync, dds_domain, dds_qos, dds_profile,
                                  dds_security, dds_stream_timeout); command-line options win.

Options:
  -h, --help                      Show this help.
  --version                       Show the version.

Exit status: 0 success; 1 failure, including a job whose solver status is not optimal (its
result, with status "failed", is still written); 2 invalid input ("error: <field>: <problem>").
)";
}

}  // namespace quell::cli
