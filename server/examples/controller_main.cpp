// quell-controller: the example DDS controller (see controller_usage()).
#include <algorithm>
#include <atomic>
#include <cmath>
#include <csignal>
#include <cstdlib>
#include <fstream>
#include <iomanip>
#include <iostream>
#include <optional>
#include <sstream>
#include <thread>
#include <vector>

#include <nlohmann/json.hpp>

#include "controller_options.hpp"
#include "quell/dds/controller.hpp"
#include "quell/dds/convert.hpp"
#include "rest_series.hpp"
#include "simulated_machine.hpp"

namespace quell::examples {
namespace {

using nlohmann::json;
using Clock = std::chrono::steady_clock;

std::atomic<bool> interrupted{false};

extern "C" void on_signal(int) {
  interrupted = true;
}

json read_json(const std::filesystem::path& path) {
  std::ifstream file(path);
  if (!file) throw UsageError("cannot read " + path.string());
  return json::parse(file);
}

struct Axis {
  std::string name;
  std::vector<double> desired;
  dds::StreamAxis declaration;
};

std::vector<Axis> axes_of(const json& job) {
  std::vector<Axis> axes;
  for (const json& axis : job.at("axes")) {
    Axis a;
    a.name = axis.value("name", "axis" + std::to_string(axes.size()));
    a.desired = axis.at("desired").get<std::vector<double>>();
    a.declaration.name(a.name);
    if (axis.contains("plant_id")) a.declaration.plant_id(axis.at("plant_id").get<std::string>());
    if (axis.contains("plant"))
      a.declaration.plant().push_back(dds::plant_from_c1(axis["plant"], ""));
    axes.push_back(std::move(a));
  }
  return axes;
}

struct StreamOutcome {
  std::string status = "no reply";
  std::string message;
  std::vector<std::vector<double>> commands;  ///< per axis, from sample 0
  std::vector<double> latency_ms;             ///< per answered segment, in sequence order
  std::vector<double> listener_ms;  ///< the same, until the reply reached the DDS listener
  double open_ms = 0;               ///< segment 0: opens the stream
  double end_ms = 0;                ///< the end segment: flushes the rest
  long delay_samples = 0;
  /// --simulate-plant: per axis, the true output and the measurement, by command sample.
  std::vector<std::vector<double>> truth, measured;
  std::uint32_t model_revision = 0;  ///< of the last command segment
  json revisions = json::array();    ///< {revision, first_sample, segment} as they appeared
  long measurements_sent = 0, measurements_refused = 0;
};

std::optional<SimulatedMachine> machine_of(const ControllerOptions& options, std::size_t axes,
                                           double sample_time_s) {
  if (!options.simulate_plant) return std::nullopt;
  return SimulatedMachine(*options.simulate_plant, axes, sample_time_s,
                          {options.noise_std, options.delay_samples, options.noise_seed});
}

// Whether the stream's settings opt into online learning (then measurements are sent).
bool learns_online(const std::string& options_json) {
  if (options_json.empty()) return false;
  const json options = json::parse(options_json, nullptr, false);
  return options.is_object() && options.contains("learning") && options["learning"].is_object() &&
         options["learning"].value("online", false);
}

// Tracking error of the true (noise-free) output: desired - truth, over all samples and over
// the last second.
json tracking_of(const std::vector<Axis>& axes, const std::vector<std::vector<double>>& truth,
                 double sample_time_s) {
  json out = json::array();
  const std::size_t second = static_cast<std::size_t>(std::lround(1.0 / sample_time_s));
  for (std::size_t a = 0; a < axes.size() && a < truth.size(); ++a) {
    const std::size_t n = std::min(truth[a].size(), axes[a].desired.size());
    double all = 0, last = 0, worst = 0;
    for (std::size_t k = 0; k < n; ++k) {
      const double e = axes[a].desired[k] - truth[a][k];
      all += e * e;
      if (k + second >= n) last += e * e;
      worst = std::max(worst, std::abs(e));
    }
    const std::size_t last_count = std::min(n, second);
    out.push_back({{"axis", axes[a].name},
                   {"samples", n},
                   {"rms_error", n ? std::sqrt(all / static_cast<double>(n)) : 0.0},
                   {"last_second_rms_error",
                    last_count ? std::sqrt(last / static_cast<double>(last_count)) : 0.0},
                   {"max_error", worst}});
  }
  return out;
}

StreamOutcome run_stream(dds::Controller& controller, const std::vector<Axis>& axes,
                         double sample_time_s, const std::string& id,
                         const ControllerOptions& options) {
  const long total = static_cast<long>(axes.front().desired.size());
  const long segments = (total + options.segment_samples - 1) / options.segment_samples;
  const long to_send =
      options.stop_after_segments >= 0 ? std::min(segments, options.stop_after_segments) : segments;
  std::vector<Clock::time_point> sent(static_cast<std::size_t>(segments));
  std::mutex sent_mutex;
  StreamOutcome outcome;
  outcome.commands.resize(axes.size());
  std::atomic<bool> opened{false}, receiver_done{false};
  std::optional<SimulatedMachine> machine = machine_of(options, axes.size(), sample_time_s);
  const bool send_measurements = machine && learns_online(options.options_json);

  std::thread receiver([&] {
    struct Done {
      std::atomic<bool>& flag;
      ~Done() { flag = true; }
    } done{receiver_done};
    const auto wait = std::chrono::milliseconds(static_cast<long>(options.wait_s * 1e3));
    for (long answered = 0; answered < to_send && !interrupted; ++answered) {
      Clock::time_point arrived;
      const auto reply = controller.next_command(id, wait, &arrived);
      if (!reply) {
        outcome.status = "no reply";
        outcome.message = "no command segment within " + std::to_string(options.wait_s) + " s";
        return;
      }
      const auto now = Clock::now();
      {
        const std::lock_guard lock(sent_mutex);
        const auto seq = static_cast<std::size_t>(reply->sequence_number());
        if (seq < sent.size()) {
          const double ms = std::chrono::duration<double, std::milli>(now - sent[seq]).count();
          outcome.latency_ms.push_back(ms);
          outcome.listener_ms.push_back(
              std::chrono::duration<double, std::milli>(arrived - sent[seq]).count());
          if (seq == 0) outcome.open_ms = ms;
          if (static_cast<long>(seq) + 1 == segments) outcome.end_ms = ms;
        }
      }
      opened = true;
      outcome.status = reply->status();
      outcome.message = reply->message();
      outcome.delay_samples = reply->delay_samples();
      if (reply->status() != "ok" && reply->status() != "finished") {
        if (!reply->error_field().empty())
          outcome.message = reply->error_field() + ": " + outcome.message;
        return;
      }
      for (std::size_t a = 0; a < axes.size() && a < reply->commands().size(); ++a) {
        const auto& c = reply->commands()[a];
        outcome.commands[a].insert(outcome.commands[a].end(), c.begin(), c.end());
      }
      if (reply->model_revision() != outcome.model_revision || outcome.revisions.empty()) {
        outcome.revisions.push_back({{"revision", reply->model_revision()},
                                     {"segment", reply->sequence_number()},
                                     {"first_sample", reply->first_sample()}});
      }
      outcome.model_revision = reply->model_revision();
      const std::size_t count = reply->commands().empty() ? 0 : reply->commands().front().size();
      if (machine && count > 0 && reply->commands().size() == axes.size()) {
        // The machine runs the command; its measured output goes back to the service.
        dds::MeasurementSegment measurement;
        measurement.stream_id(id);
        measurement.first_sample(reply->first_sample());
        for (std::size_t a = 0; a < axes.size(); ++a) {
          machine->execute(a, reply->commands()[a]);
          const std::vector<double>& m = machine->measured(a);
          measurement.outputs().emplace_back(m.end() - static_cast<long>(count), m.end());
        }
        if (send_measurements && reply->status() != "finished") {
          controller.send_measurement(measurement);
          ++outcome.measurements_sent;
        }
      }
      if (reply->status() == "finished") return;
    }
  });

  Clock::time_point start = Clock::now();
  for (long s = 0; s < to_send && !interrupted; ++s) {
    const long first = s * options.segment_samples;
    const long count = std::min(options.segment_samples, total - first);
    if (s == 1) {
      // Like a machine that opens the stream, waits for the service's answer, then starts the
      // motion: the real-time clock starts with segment 1.
      while (!opened && !receiver_done && !interrupted) {
        std::this_thread::sleep_for(std::chrono::microseconds(100));
      }
      start = Clock::now() -
              std::chrono::duration_cast<Clock::duration>(std::chrono::duration<double>(
                  options.rate_hz > 0 ? static_cast<double>(first) / options.rate_hz : 0.0));
    }
    if (options.rate_hz > 0) {
      // A real controller has the samples of a segment once their time has come.
      std::this_thread::sleep_until(
          start + std::chrono::duration_cast<Clock::duration>(
                      std::chrono::duration<double>(static_cast<double>(first) / options.rate_hz)));
    }
    dds::TrajectorySegment segment;
    segment.stream_id(id);
    segment.sequence_number(static_cast<std::uint64_t>(s));
    segment.sample_time_s(sample_time_s);
    if (s == 0) {
      for (const Axis& axis : axes) segment.axes().push_back(axis.declaration);
      segment.options_json(options.options_json);
      segment.lookahead().degree(static_cast<std::int32_t>(options.degree));
      segment.lookahead().knot_spacing_samples(
          static_cast<std::int32_t>(options.knot_spacing_samples));
      segment.lookahead().window_samples(static_cast<std::int32_t>(options.window_samples));
      segment.lookahead().commit_samples(static_cast<std::int32_t>(options.commit_samples));
    }
    for (const Axis& axis : axes) {
      segment.samples().emplace_back(axis.desired.begin() + first,
                                     axis.desired.begin() + first + count);
    }
    segment.end(s + 1 == segments);
    {
      const std::lock_guard lock(sent_mutex);
      sent[static_cast<std::size_t>(s)] = Clock::now();
    }
    controller.send_segment(segment);
  }
  receiver.join();
  if (machine) {
    for (std::size_t a = 0; a < axes.size(); ++a) {
      outcome.truth.push_back(machine->truth(a));
      outcome.measured.push_back(machine->measured(a));
    }
  }
  while (controller.next_measurement_status(id, std::chrono::milliseconds(0)))
    ++outcome.measurements_refused;
  return outcome;
}

double percentile(std::vector<double> values, double p) {
  if (values.empty()) return 0;
  std::sort(values.begin(), values.end());
  const auto index = static_cast<std::size_t>(p * static_cast<double>(values.size() - 1) + 0.5);
  return values[std::min(index, values.size() - 1)];
}

void write_csv(const std::filesystem::path& path, const std::vector<Axis>& axes,
               const StreamOutcome& outcome, double sample_time_s) {
  std::ofstream csv(path);
  const bool simulated = outcome.truth.size() == axes.size();
  csv << "sample,t_s";
  for (const Axis& axis : axes) {
    csv << ',' << axis.name << "_desired," << axis.name << "_command";
    if (simulated) csv << ',' << axis.name << "_true," << axis.name << "_measured";
  }
  csv << '\n' << std::setprecision(17);
  const std::size_t rows = outcome.commands.front().size();
  for (std::size_t k = 0; k < rows; ++k) {
    csv << k << ',' << static_cast<double>(k) * sample_time_s;
    for (std::size_t a = 0; a < axes.size(); ++a) {
      csv << ',' << axes[a].desired[k] << ',' << outcome.commands[a][k];
      if (simulated) csv << ',' << outcome.truth[a][k] << ',' << outcome.measured[a][k];
    }
    csv << '\n';
  }
}

int run_request(dds::Controller& controller, const json& job, const ControllerOptions& options) {
  const auto wait = std::chrono::milliseconds(static_cast<long>(options.wait_s * 1e3));
  const dds::CompensationRequest request = dds::request_from_c2(job, options.stream_id);
  const Clock::time_point start = Clock::now();
  controller.send_request(request);
  const auto result = controller.wait_for_result(request.request_id(), wait);
  const double ms = std::chrono::duration<double, std::milli>(Clock::now() - start).count();
  if (!result) {
    std::cerr << "error: no result within " << options.wait_s << " s\n";
    return 1;
  }
  std::ofstream(*options.request_output) << dds::result_to_c3(*result).dump() << '\n';
  const std::vector<Axis> axes = axes_of(job);
  const double sample_time_s = job.at("sample_time_s").get<double>();
  if (std::optional<SimulatedMachine> machine = machine_of(options, axes.size(), sample_time_s);
      machine && result->axes().size() == axes.size()) {
    // The machine runs the command of the result; the measurement goes to the CSV and stats
    // (measurements of a request go back over REST, not DDS).
    StreamOutcome executed;
    for (std::size_t a = 0; a < axes.size(); ++a) {
      executed.commands.push_back(result->axes()[a].command());
      machine->execute(a, executed.commands.back());
      executed.truth.push_back(machine->truth(a));
      executed.measured.push_back(machine->measured(a));
    }
    if (!options.csv.empty()) write_csv(options.csv, axes, executed, sample_time_s);
    if (!options.stats_json.empty())
      std::ofstream(options.stats_json)
          << json({{"tracking", tracking_of(axes, executed.truth, sample_time_s)}}).dump(2) << '\n';
  }
  std::cout << "request " << request.request_id() << ": " << result->status() << " (job "
            << result->job_id() << ") round trip " << std::fixed << std::setprecision(2) << ms
            << " ms\n";
  if (result->status() != "succeeded") {
    std::cerr << "error: " << (result->error_field().empty() ? "" : result->error_field() + ": ")
              << result->error_message() << '\n';
    return result->status() == "rejected" ? 2 : 1;
  }
  return 0;
}

int run_rest(const ControllerOptions& options) {
  RestSeriesOptions o;
  const std::string& address = *options.rest;
  const std::size_t colon = address.rfind(':');
  if (colon == std::string::npos) throw UsageError("--rest needs HOST:PORT, got '" + address + "'");
  o.host = address.substr(0, colon);
  const long port = std::stol(address.substr(colon + 1));
  if (port < 1 || port > 65535) throw UsageError("--rest: port must be from 1 to 65535");
  o.port = static_cast<std::uint16_t>(port);
  o.job = options.job;
  o.plant_ids = options.plant_ids;
  o.true_plants = *options.simulate_plant;
  o.simulation = {options.noise_std, options.delay_samples, options.noise_seed};
  o.runs = options.runs;
  o.send_delay = options.report_delay;
  o.report_json = options.series_json;
  o.wait_s = std::max(options.wait_s, 60.0);
  // From the environment, not the command line (which other users can read in ps).
  if (const char* token = std::getenv("QUELL_TOKEN")) o.token = token;
  return run_rest_series(o, std::cout);
}

int run(const ControllerOptions& options) {
  if (options.rest) return run_rest(options);
  const json job = read_json(options.job);
  dds::Controller controller(options.dds);
  const auto wait = std::chrono::milliseconds(static_cast<long>(options.wait_s * 1e3));
  // Matched before the first write (quell.idl): a volatile writer drops what it writes before
  // it has matched the service's reader, and that segment or request is never answered.
  if (!controller.wait_for_service(wait)) {
    std::cerr << "error: no Quell service on DDS domain " << options.dds.domain << " within "
              << options.wait_s << " s\n";
    return 1;
  }
  if (options.request_output) return run_request(controller, job, options);

  const std::vector<Axis> axes = axes_of(job);
  const double sample_time_s = job.at("sample_time_s").get<double>();
  std::vector<StreamOutcome> outcomes(static_cast<std::size_t>(options.streams));
  std::vector<std::thread> threads;
  for (int s = 0; s < options.streams; ++s) {
    const std::string id =
        options.streams == 1 ? options.stream_id : options.stream_id + "-" + std::to_string(s);
    threads.emplace_back([&, s, id] {
      outcomes[static_cast<std::size_t>(s)] =
          run_stream(controller, axes, sample_time_s, id, options);
    });
  }
  for (std::thread& t : threads) t.join();

  std::vector<double> all, steady, listener;
  int exit_code = 0;
  json stats = {{"streams", json::array()}};
  for (std::size_t s = 0; s < outcomes.size(); ++s) {
    const StreamOutcome& o = outcomes[s];
    all.insert(all.end(), o.latency_ms.begin(), o.latency_ms.end());
    listener.insert(listener.end(), o.listener_ms.begin(), o.listener_ms.end());
    // Steady state: without the segment that opens the stream and the one that ends it.
    if (o.latency_ms.size() > 2)
      steady.insert(steady.end(), o.latency_ms.begin() + 1, o.latency_ms.end() - 1);
    const bool complete =
        o.status == "finished" || (options.stop_after_segments >= 0 && o.status == "ok");
    if (!complete) exit_code = 1;
    std::cout << "stream " << s << ": " << o.status
              << (o.message.empty() ? "" : " (" + o.message + ")") << ", "
              << o.commands.front().size() << " command samples, delay " << o.delay_samples
              << " samples\n";
    stats["streams"].push_back({{"status", o.status},
                                {"message", o.message},
                                {"command_samples", o.commands.front().size()},
                                {"delay_samples", o.delay_samples},
                                {"segments_answered", o.latency_ms.size()},
                                {"latency_ms", o.latency_ms},
                                {"open_ms", o.open_ms},
                                {"end_ms", o.end_ms},
                                {"model_revision", o.model_revision},
                                {"revisions", o.revisions}});
    if (options.simulate_plant) {
      json& entry = stats["streams"].back();
      entry["tracking"] = tracking_of(axes, o.truth, sample_time_s);
      entry["measurements_sent"] = o.measurements_sent;
      entry["measurements_refused"] = o.measurements_refused;
    }
  }
  stats["latency_ms"] = {{"count", all.size()},
                         {"p50", percentile(all, 0.50)},
                         {"p99", percentile(all, 0.99)},
                         {"max", all.empty() ? 0.0 : *std::max_element(all.begin(), all.end())}};
  stats["steady_latency_ms"] = {
      {"count", steady.size()},
      {"p50", percentile(steady, 0.50)},
      {"p99", percentile(steady, 0.99)},
      {"max", steady.empty() ? 0.0 : *std::max_element(steady.begin(), steady.end())}};
  // The part up to the controller's DDS listener thread, before the hand-off to the thread
  // that waits for the replies: what a controller answering in its listener would see.
  stats["listener_latency_ms"] = {
      {"count", listener.size()},
      {"p50", percentile(listener, 0.50)},
      {"p99", percentile(listener, 0.99)},
      {"max", listener.empty() ? 0.0 : *std::max_element(listener.begin(), listener.end())}};
  std::cout << std::fixed << std::setprecision(3) << "segment latency over " << all.size()
            << " segments: p50 " << stats["latency_ms"]["p50"].get<double>() << " ms, p99 "
            << stats["latency_ms"]["p99"].get<double>() << " ms, max "
            << stats["latency_ms"]["max"].get<double>() << " ms\n"
            << "  steady state (" << steady.size() << " segments, without open and end): p50 "
            << stats["steady_latency_ms"]["p50"].get<double>() << " ms, p99 "
            << stats["steady_latency_ms"]["p99"].get<double>() << " ms, max "
            << stats["steady_latency_ms"]["max"].get<double>() << " ms\n"
            << "  until the reply reached the controller's DDS listener: p50 "
            << stats["listener_latency_ms"]["p50"].get<double>() << " ms, p99 "
            << stats["listener_latency_ms"]["p99"].get<double>() << " ms, max "
            << stats["listener_latency_ms"]["max"].get<double>() << " ms\n";
  for (std::size_t s = 0; s < outcomes.size() && s < 8; ++s) {
    std::cout << "  stream " << s << ": open " << outcomes[s].open_ms << " ms, end "
              << outcomes[s].end_ms << " ms\n";
  }
  if (!options.csv.empty() && !outcomes.empty()) {
    write_csv(options.csv, axes, outcomes.front(), sample_time_s);
  }
  if (!options.stats_json.empty()) std::ofstream(options.stats_json) << stats.dump(2) << '\n';
  return interrupted ? 130 : exit_code;
}

}  // namespace
}  // namespace quell::examples

int main(int argc, char** argv) {
  using namespace quell::examples;
  std::signal(SIGINT, on_signal);
  std::signal(SIGTERM, on_signal);
  const std::vector<std::string> args(argv + 1, argv + argc);
  try {
    return run(parse_controller_options(args));
  } catch (const UsageError& error) {
    const bool help = std::string(error.what()).starts_with("Usage:");
    (help ? std::cout : std::cerr) << (help ? "" : "error: ") << error.what() << '\n';
    return help ? 0 : 2;
  } catch (const std::exception& error) {
    std::cerr << "error: " << error.what() << '\n';
    return 1;
  }
}
