#include <cstdio>
#include <nlohmann/json.hpp>

#include "cli_common.hpp"
#include "medspring/core/error.hpp"
#include "medspring/model/model_io.hpp"
#include "realtime_bench.hpp"

namespace medspring::cli {

namespace {

nlohmann::json result_json(const bench::LoopBenchResult& r) {
  const LatenessReport& l = r.lateness;
  return {{"rate_hz", 1.0 / l.period},
          {"achieved_hz", r.rate_hz},
          {"ticks", r.ticks},
          {"missed", l.missed},
          {"lateness_p50_us", 1e6 * l.p50},
          {"lateness_p99_us", 1e6 * l.p99},
          {"lateness_p999_us", 1e6 * l.p999},
          {"lateness_max_us", 1e6 * l.max},
          {"step_us", r.step_us},
          {"frames", r.frames},
          {"grasps", r.grasps},
          {"max_device_force_n", r.max_device_force_n}};
}

void print_row(const nlohmann::json& j) {
  std::printf(
      "%8.0f Hz: %7ld ticks, %5ld missed; lateness p50 %8.1f us, p99 %8.1f, p99.9 %8.1f, max "
      "%8.1f; step %6.1f us\n",
      j["rate_hz"].get<double>(), j["ticks"].get<long>(), j["missed"].get<long>(),
      j["lateness_p50_us"].get<double>(), j["lateness_p99_us"].get<double>(),
      j["lateness_p999_us"].get<double>(), j["lateness_max_us"].get<double>(),
      j["step_us"].get<double>());
}

}  // namespace

Command register_loop_bench(CLI::App& app) {
  struct Args {
    std::string model;
    bench::LoopBenchOptions options;
    std::vector<double> rates;
    double search_seconds = 2;
    bool json = false;
  };
  auto a = std::make_shared<Args>();
  CLI::App* sub = app.add_subcommand("loop-bench",
                                     "Time the real-time loop on the wall clock: a scripted device "
                                     "grasps, pulls and lets go of the model's anterior "
                                     "pole while a render thread reads its positions at 60 Hz; "
                                     "each tick's lateness against its deadline");
  sub->add_option("--model", a->model,
                  "model.json (the tuned kidney hybrid from `medspring pipeline`)")
      ->required();
  sub->add_option("--rate", a->options.rate_hz, "Ticks per second (the step is 1 / rate)")
      ->capture_default_str();
  sub->add_option("--seconds", a->options.seconds, "Wall time of the run at --rate")
      ->capture_default_str();
  sub->add_option("--threads", a->options.threads,
                  "Solver threads (0: the solver times one and all cores and keeps the faster)")
      ->capture_default_str();
  sub->add_option("--priority", a->options.priority,
                  "The loop thread's real-time priority (SCHED_FIFO 1-99; needs root or "
                  "CAP_SYS_NICE; 0: none)")
      ->capture_default_str();
  sub->add_option("--spin-us", a->options.spin_s,
                  "Spin this many microseconds before each tick instead of sleeping")
      ->transform([](std::string s) { return std::to_string(std::stod(s) * 1e-6); });
  sub->add_option("--search", a->rates,
                  "Also run these rates (Hz, ascending) for --search-seconds each and report the "
                  "highest whose p99 "
                  "lateness stays within 10% of its period")
      ->delimiter(',');
  sub->add_option("--search-seconds", a->search_seconds, "Wall time of each --search run")
      ->capture_default_str();
  sub->add_flag("--json", a->json, "Print JSON");
  return {sub, [a] {
            if (!(a->options.rate_hz > 0))
              throw InputError("--rate", "expected a positive rate in Hz");
            if (!(a->options.seconds > 0))
              throw InputError("--seconds", "expected a positive time in s");
            if (a->options.threads < 0) throw InputError("--threads", "expected 0 or more");
            for (double r : a->rates)
              if (!(r > 0)) throw InputError("--search", "expected positive rates in Hz");
            const SpringModel model = read_model(a->model);
            nlohmann::json out = {{"model", a->model},
                                  {"threads", a->options.threads},
                                  {"priority", a->options.priority},
                                  {"spin_us", 1e6 * a->options.spin_s}};
            out["run"] = result_json(bench::run_loop_bench(model, a->options));
            if (!a->json) print_row(out["run"]);
            if (!a->rates.empty()) {
              bench::LoopBenchOptions o = a->options;
              o.seconds = a->search_seconds;
              std::vector<bench::LoopBenchResult> runs;
              out["highest_rate_hz"] = bench::highest_rate(model, o, a->rates, &runs);
              for (const auto& r : runs) {
                out["search"].push_back(result_json(r));
                if (!a->json) print_row(out["search"].back());
              }
              if (!a->json)
                std::printf("highest rate with p99 lateness within 10%% of its period: %.0f Hz\n",
                            out["highest_rate_hz"].get<double>());
            }
            if (a->json) std::printf("%s\n", out.dump(2).c_str());
          }};
}

}  // namespace medspring::cli
