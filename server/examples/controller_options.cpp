#include "controller_options.hpp"

#include <cstdlib>

namespace quell::examples {

namespace {

double number(const std::string& name, const std::string& text, double min, double max) {
  char* end = nullptr;
  const double value = std::strtod(text.c_str(), &end);
  if (text.empty() || *end != '\0' || !(value >= min) || !(value <= max)) {
    throw UsageError(name + " needs a number in [" + std::to_string(min) + ", " +
                     std::to_string(max) + "], got '" + text + "'");
  }
  return value;
}

long whole(const std::string& name, const std::string& text, long min, long max) {
  const double value = number(name, text, static_cast<double>(min), static_cast<double>(max));
  if (value != static_cast<double>(static_cast<long>(value))) {
    throw UsageError(name + " needs a whole number, got '" + text + "'");
  }
  return static_cast<long>(value);
}

}  // namespace

std::string controller_usage() {
  return R"(Usage: quell-controller --dds-domain N [options]

Streams the desired path of a C2 job (default: the seed butterfly, 10 kHz) to a Quell service
over DDS in fixed-size segments, receives the compensated command, writes it to CSV and prints
per-segment latency statistics. With --request, sends the job as one CompensationRequest
instead and writes the C3 result.

  --dds-domain N          DDS domain of the service (required).
  --dds-qos FILE          QoS profiles (default: proto/quell_qos.xml).
  --dds-profile NAME      quell_loopback (default) or quell_network.
  --dds-security DIR      DDS Security with the identity in DIR (as quell serve's).
  --job FILE              C2 job whose axes (desired, plant) are sent.
  --request OUT.json      Request/reply: write the C3 result to OUT.json.
  --stream-id ID          Stream id (default quell-controller; with --streams K, ID-0..K-1).
  --window N, --commit N  Limited look-ahead window W and commit length B, samples
                          (default 2000 and 1000; W is the command's delay).
  --knot-spacing N        Uniform knot spacing, samples (default 100).
  --degree N              Spline degree (default 5).
  --options JSON          Further stream settings as C2 JSON, e.g.
                          '{"limits": {"command": {"velocity": 100, "acceleration": 8000}}}'.
  --segment-samples N     Samples per segment (default 100).
  --rate-hz R             Send samples at this rate (default 10000; 0: as fast as possible).
  --streams K             Run K streams of the same path at once (default 1).
  --csv FILE              Write sample, t_s, <axis>_desired, <axis>_command (stream 0).
  --stats-json FILE       Write the latency statistics as JSON.
  --stop-after N          Leave after N segments without sending the end (tests).
  --wait S                Seconds to wait for the service and for each reply (default 10).
  --simulate-plant FILE   Execute the returned command on these "true" plants (C1 JSON: one
                          plant, or {"plants": [...]} matched to the axes in order), from rest
                          at the first command sample. Streams that opted into online
                          learning (--options '{"learning": {"online": true}}') get the
                          measured output back as MeasurementSegments after each command
                          segment. Adds <axis>_true and <axis>_measured to --csv and the
                          tracking error (desired - true output) to --stats-json.
  --noise STD             Gaussian measurement noise, position units (default 0).
  --delay-samples D       The measurement of command sample k is the output at k - D.
  --noise-seed S          Seed of the noise (default 1).

A learning series over REST (instead of DDS; needs --simulate-plant):
  --rest HOST:PORT        The service's REST address, e.g. 127.0.0.1:8080. Run 0 posts the
                          --job file; each run's command is executed on the true plants and
                          the measured output posted as a measurement; run k posts
                          {"learn_from": run k-1}. Prints the true RMS error of every run.
  --runs N                Learning runs after run 0 (default 5).
  --plant-ids A,B         Run 0 uses these stored plants for its axes (in order): the
                          refined models become new versions of them.
  --report-delay          Measurements state their delay (--delay-samples) instead of
                          leaving it to the service's estimate.
  --series-json FILE      Write the runs (job and measurement ids, errors) as JSON.
  With QUELL_TOKEN set in the environment, REST requests carry it as the bearer token (a
  tenant with the read and submit scopes of quell serve --tokens).
)";
}

ControllerOptions parse_controller_options(std::span<const std::string> args) {
  ControllerOptions options;
  options.job = QUELL_DEFAULT_JOB;
  bool have_domain = false;
  for (std::size_t i = 0; i < args.size(); ++i) {
    const std::string& name = args[i];
    if (name == "-h" || name == "--help") throw UsageError(controller_usage());
    if (name == "--report-delay") {  // the one flag without a value
      options.report_delay = true;
      continue;
    }
    if (i + 1 >= args.size()) throw UsageError("option " + name + " needs a value");
    const std::string& value = args[++i];
    if (name == "--dds-domain") {
      options.dds.domain = static_cast<int>(whole(name, value, 0, 232));
      have_domain = true;
    } else if (name == "--dds-qos") {
      options.dds.qos_file = value;
    } else if (name == "--dds-profile") {
      options.dds.participant_profile = value;
    } else if (name == "--dds-security") {
      options.dds.security_dir = value;
    } else if (name == "--job") {
      options.job = value;
    } else if (name == "--request") {
      options.request_output = value;
    } else if (name == "--stream-id") {
      options.stream_id = value;
    } else if (name == "--options") {
      options.options_json = value;
    } else if (name == "--window") {
      options.window_samples = whole(name, value, 1, 10'000'000);
    } else if (name == "--commit") {
      options.commit_samples = whole(name, value, 1, 10'000'000);
    } else if (name == "--knot-spacing") {
      options.knot_spacing_samples = whole(name, value, 1, 10'000'000);
    } else if (name == "--degree") {
      options.degree = whole(name, value, 1, 9);
    } else if (name == "--segment-samples") {
      options.segment_samples = whole(name, value, 1, 1'000'000);
    } else if (name == "--rate-hz") {
      options.rate_hz = number(name, value, 0, 1e7);
    } else if (name == "--streams") {
      options.streams = static_cast<int>(whole(name, value, 1, 64));
    } else if (name == "--csv") {
      options.csv = value;
    } else if (name == "--stats-json") {
      options.stats_json = value;
    } else if (name == "--stop-after") {
      options.stop_after_segments = whole(name, value, 0, 1'000'000'000);
    } else if (name == "--simulate-plant") {
      options.simulate_plant = value;
    } else if (name == "--noise") {
      options.noise_std = number(name, value, 0, 1e6);
    } else if (name == "--delay-samples") {
      options.delay_samples = whole(name, value, 0, 100'000);
    } else if (name == "--noise-seed") {
      options.noise_seed = static_cast<std::uint64_t>(whole(name, value, 0, 1L << 52));
    } else if (name == "--rest") {
      options.rest = value;
    } else if (name == "--runs") {
      options.runs = static_cast<int>(whole(name, value, 0, 1000));
    } else if (name == "--plant-ids") {
      options.plant_ids.clear();
      for (std::size_t at = 0; at <= value.size();) {
        const std::size_t comma = std::min(value.find(',', at), value.size());
        options.plant_ids.push_back(value.substr(at, comma - at));
        at = comma + 1;
      }
    } else if (name == "--series-json") {
      options.series_json = value;
    } else if (name == "--wait") {
      options.wait_s = number(name, value, 0.1, 3600);
    } else {
      throw UsageError("unknown option '" + name + "' (see --help)");
    }
  }
  if (options.rest && !options.simulate_plant)
    throw UsageError("--rest needs --simulate-plant (the machine that runs the series)");
  if (!have_domain && !options.rest) throw UsageError("--dds-domain is required (see --help)");
  options.dds.name = "quell-controller";
  return options;
}

}  // namespace quell::examples
