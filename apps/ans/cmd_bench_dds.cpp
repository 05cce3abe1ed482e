// `ans bench dds`: env steps/s end to end through DDS with W worker processes (on S servers, `--servers`) (random actions, so policy time does
// not count) against in-process stepping of the same environments in the same run, and the request -> observation
// round trip (raw, and minus the server's own step time = the DDS part). Prints one JSON object.
// Workers are forked before this process starts any thread (they only create a WorkerClient), so they are real
// separate DDS participants talking to the server over its transport (UDP by default) like `ans agent` processes.
// Also prints CPU per env step and context switches per request of the server and the workers (docs/DDS.md,
// "Where the CPU goes"): on a shared 2-core machine those move far less with the others' load than the rates.
#include <sys/resource.h>
#include <sys/wait.h>
#include <unistd.h>

#include <algorithm>
#include <chrono>
#include <cstdio>
#include <fstream>
#include <memory>
#include <numeric>
#include <sstream>
#include <string>
#include <thread>
#include <vector>

#include <nlohmann/json.hpp>

#include "apps/ans/commands.h"
#include "apps/ans/dataset_options.h"
#include "apps/ans/dds_options.h"
#include "common/error.h"
#include "common/rng.h"
#include "idl/step.h"
#include "server/service/dds_service.h"
#include "server/service/sim_host.h"
#include "server/service/worker_client.h"

namespace ans::cli {
namespace {

using Clock = std::chrono::steady_clock;

struct BenchDdsArgs {
  int workers = 4, envs_per_worker = 4, steps = 200, threads = 0, coalesce_window_us = 0;
  int servers = 1;  // worker w joins server w % servers
  std::string scenes = "data/scenes/val";
  DdsOptions dds;
  ServerTransportOption transport;
  DatasetOptions data;
};

std::string server_name(const BenchDdsArgs& a, int k) {
  return a.servers == 1 ? std::string("ans-bench-dds") : "ans-bench-dds-" + std::to_string(k);
}
int server_of(const BenchDdsArgs& a, int worker) { return worker % a.servers; }

double now_s() { return std::chrono::duration<double>(Clock::now().time_since_epoch()).count(); }

// CPU seconds (user + system) and context switches (voluntary + involuntary) of every thread of this process so
// far. Each hand-over between threads (DDS receive thread -> listener -> waiting thread) is a switch; on the dev VM
// they cost more CPU than the copies (docs/DDS.md).
struct ProcessUsage {
  double cpu_s = 0.0;
  double switches = 0.0;
};
ProcessUsage process_usage() {
  rusage u{};
  ::getrusage(RUSAGE_SELF, &u);
  auto s = [](const timeval& t) { return static_cast<double>(t.tv_sec) + 1e-6 * static_cast<double>(t.tv_usec); };
  return {s(u.ru_utime) + s(u.ru_stime), static_cast<double>(u.ru_nvcsw + u.ru_nivcsw)};
}
double process_cpu_s() { return process_usage().cpu_s; }

double percentile(std::vector<double> v, double q) {
  if (v.empty()) return 0.0;
  std::sort(v.begin(), v.end());
  return v[static_cast<std::size_t>(q * static_cast<double>(v.size() - 1) + 0.5)];
}

// Per step, as the worker sees it (us): round trip, the server's step time, and the worker-side stages.
struct StepSample {
  double rtt = 0, server = 0, request_write = 0, batch_transit = 0, batch_take = 0;
};

// Child: join, reset, `steps` random steps; writes "steps t_begin t_end cpu_s switches" then one StepSample per
// step.
[[noreturn]] void worker_main(const BenchDdsArgs& a, int index, int fd) {
  int rc = 0;
  try {
    service::WorkerClient client(a.dds.config("ans-bench-worker", "worker"));
    require(client.wait_for_server(std::chrono::milliseconds(60000)), "bench worker: no server");
    client.set_choice({server_name(a, server_of(a, index)), {}});
    const std::vector<service::EnvId> envs =
        client.join(static_cast<std::size_t>(a.envs_per_worker), std::chrono::milliseconds(10000));
    msg::ObservationBatch batch;
    require(!client.reset(envs, "", 1000 + static_cast<std::uint64_t>(index), batch, std::chrono::seconds(10)),
            "bench worker: reset refused");
    Rng rng = make_rng(7, static_cast<std::uint64_t>(index));
    std::vector<std::uint8_t> actions(envs.size());
    std::ostringstream out;
    std::vector<StepSample> samples;
    samples.reserve(static_cast<std::size_t>(a.steps));
    const double t0 = now_s();
    const ProcessUsage use0 = process_usage();
    for (int k = 0; k < a.steps; ++k) {
      for (auto& x : actions) x = static_cast<std::uint8_t>(rng() % 3);
      const auto s = Clock::now();
      require(!client.step(envs, actions, batch, std::chrono::seconds(10)), "bench worker: step refused");
      const service::StepTiming& t = client.last_step_timing();
      samples.push_back({std::chrono::duration<double, std::micro>(Clock::now() - s).count(),
                         static_cast<double>(batch.step_time_us()), 1e6 * (t.request_sent_s - t.request_write_s),
                         1e6 * (t.batch_received_s - t.batch_source_s), 1e6 * (t.batch_taken_s - t.batch_received_s)});
    }
    const double t1 = now_s();
    const ProcessUsage use1 = process_usage();
    out << a.steps * static_cast<long long>(envs.size()) << " " << std::fixed << t0 << " " << t1 << " "
        << (use1.cpu_s - use0.cpu_s) << " " << (use1.switches - use0.switches) << "\n";
    for (const StepSample& x : samples)
      out << x.rtt << " " << x.server << " " << x.request_write << " " << x.batch_transit << " " << x.batch_take
          << "\n";
    const std::string text = out.str();
    for (std::size_t off = 0; off < text.size();) {
      const ssize_t n = ::write(fd, text.data() + off, text.size() - off);
      if (n <= 0) break;
      off += static_cast<std::size_t>(n);
    }
  } catch (const std::exception& e) {
    std::fprintf(stderr, "bench worker %d: %s\n", index, e.what());
    rc = 1;
  }
  ::close(fd);
  std::_Exit(rc);
}

std::string config_transport(const BenchDdsArgs& a) { return a.transport.shm() && !a.dds.no_shm ? "shm" : "udp"; }

void run_bench_dds(const BenchDdsArgs& a) {
  require(a.workers >= 1 && a.envs_per_worker >= 1 && a.steps >= 1,
          "bench dds: --workers, --envs-per-worker and --steps must be >= 1");
  require(a.envs_per_worker <= static_cast<int>(msg::kMaxEnvsPerBatch), "bench dds: --envs-per-worker is at most 16");
  require(a.servers >= 1 && a.servers <= a.workers, "bench dds: --servers must be 1..--workers");
  std::fflush(stdout);
  std::vector<pid_t> pids;
  std::vector<int> fds;
  for (int w = 0; w < a.workers; ++w) {  // before any thread exists in this process
    int p[2];
    require(::pipe(p) == 0, "bench dds: pipe failed");
    const pid_t pid = ::fork();
    require(pid >= 0, "bench dds: fork failed");
    if (pid == 0) {
      ::close(p[0]);
      worker_main(a, w, p[1]);
    }
    ::close(p[1]);
    pids.push_back(pid);
    fds.push_back(p[0]);
  }

  const std::size_t total_envs = static_cast<std::size_t>(a.workers * a.envs_per_worker);
  const service::EpisodeCatalog catalog =
      a.data.given() ? service::EpisodeCatalog::from_dataset(sim::load_habitat_dataset(a.data.config("bench dds", 1)), 1)
                     : service::EpisodeCatalog::load(a.scenes, 1);
  sim::SimConfig sim_config;
  sim_config.render_threads = a.threads;
  const motion::MotionModel model = motion::MotionModel::builtin("locobot");
  // In-process, same envs and episodes: the server's pattern (one worker's envs per step, in turn), and all envs in
  // one batched step. Run before and after the DDS phase (the workers wait meanwhile): the machine is shared.
  // Envs per server: its workers' (worker w on server w % S).
  std::vector<std::size_t> server_envs(static_cast<std::size_t>(a.servers), 0);
  for (int w = 0; w < a.workers; ++w) server_envs[server_of(a, w)] += static_cast<std::size_t>(a.envs_per_worker);
  // In-process, same envs and episodes on S simulators (one per server): the servers' pattern (one worker's envs
  // per step, in turn), and all envs of each simulator in one batched step. Run before and after the DDS phase (the
  // workers wait meanwhile): the machine is shared.
  auto in_process = [&](double& subset_rate, double& full_rate, double& subset_cpu_s) {
    std::vector<std::unique_ptr<sim::Simulator>> sims;
    for (std::size_t n : server_envs) sims.push_back(std::make_unique<sim::Simulator>(sim_config, model, n));
    const std::vector<std::string> ids = catalog.scene_ids();
    // Worker w's envs: the next envs_per_worker slots of its server's simulator.
    std::vector<std::vector<std::size_t>> groups(static_cast<std::size_t>(a.workers));
    std::vector<std::size_t> used(server_envs.size(), 0);
    for (int w = 0; w < a.workers; ++w) {
      const int k = server_of(a, w);
      for (int e = 0; e < a.envs_per_worker; ++e) {
        const std::size_t slot = used[k]++;
        groups[w].push_back(slot);
        sims[k]->reset(slot, catalog.episode(ids[slot % ids.size()], 1000 + static_cast<std::uint64_t>(w)).spec);
      }
    }
    Rng rng = make_rng(7, 99);
    std::vector<motion::Action> sub(static_cast<std::size_t>(a.envs_per_worker));
    auto t0 = Clock::now();
    const double cpu0 = process_cpu_s();
    for (int k = 0; k < a.steps; ++k)
      for (int w = 0; w < a.workers; ++w) {
        for (auto& x : sub) x = static_cast<motion::Action>(rng() % 3);
        sims[server_of(a, w)]->step(groups[w], sub);
      }
    subset_rate = static_cast<double>(a.steps) * total_envs / std::chrono::duration<double>(Clock::now() - t0).count();
    subset_cpu_s += process_cpu_s() - cpu0;
    std::vector<std::vector<motion::Action>> all;
    for (std::size_t n : server_envs) all.emplace_back(n);
    t0 = Clock::now();
    for (int k = 0; k < a.steps; ++k)
      for (std::size_t j = 0; j < sims.size(); ++j) {
        for (auto& x : all[j]) x = static_cast<motion::Action>(rng() % 3);
        sims[j]->step(all[j]);
      }
    full_rate = static_cast<double>(a.steps) * total_envs / std::chrono::duration<double>(Clock::now() - t0).count();
  };
  double subset_before = 0, full_before = 0, subset_after = 0, full_after = 0, in_process_cpu_s = 0;
  in_process(subset_before, full_before, in_process_cpu_s);
  std::vector<double> rtt, transport;
  StepSample worker_sums;
  service::StageTotals server_stages;
  service::ServiceStats server_stats;
  double t_begin = 1e300, t_end = 0.0;
  long long dds_steps = 0;
  double server_cpu_s = 0.0, workers_cpu_s = 0.0, server_switches = 0.0, workers_switches = 0.0;
  {
    std::vector<std::unique_ptr<service::SimHost>> hosts;
    std::vector<std::unique_ptr<service::DdsService>> services;
    for (int k = 0; k < a.servers; ++k) {
      hosts.push_back(std::make_unique<service::SimHost>(sim_config, model, catalog, server_envs[k]));
      service::ServiceConfig config;
      config.name = server_name(a, k);
      config.dds = a.dds.config(config.name, "server");
      config.pool.num_envs = server_envs[k];
      config.pool.scenes = catalog.scene_ids();
      config.shm_to_workers = a.transport.shm() && !a.dds.no_shm;
      config.observation_data_sharing = a.transport.observation_sharing();
      config.coalesce_window = std::chrono::microseconds(a.coalesce_window_us);
      services.push_back(std::make_unique<service::DdsService>(config, hosts.back().get()));
      services.back()->start();
    }
    // The servers' CPU from the first step to the last worker's end (startup and discovery excluded).
    const auto first_step_deadline = Clock::now() + std::chrono::seconds(120);  // a failed worker is reported below
    auto stepped = [&] {
      for (const auto& sv : services)
        if (sv->stats().steps > 0) return true;
      return false;
    };
    while (!stepped() && Clock::now() < first_step_deadline)
      std::this_thread::sleep_for(std::chrono::microseconds(200));
    const ProcessUsage server_use0 = process_usage();
    for (std::size_t w = 0; w < pids.size(); ++w) {
      std::string text;
      char buf[65536];
      for (ssize_t n; (n = ::read(fds[w], buf, sizeof buf)) > 0;) text.append(buf, static_cast<std::size_t>(n));
      ::close(fds[w]);
      int status = 0;
      ::waitpid(pids[w], &status, 0);
      require(WIFEXITED(status) && WEXITSTATUS(status) == 0, "bench dds: worker " + std::to_string(w) + " failed");
      std::istringstream in(text);
      long long steps = 0;
      double t0 = 0, t1 = 0, cpu = 0, switches = 0;
      in >> steps >> t0 >> t1 >> cpu >> switches;
      dds_steps += steps;
      workers_cpu_s += cpu;
      workers_switches += switches;
      t_begin = std::min(t_begin, t0);
      t_end = std::max(t_end, t1);
      for (StepSample x; in >> x.rtt >> x.server >> x.request_write >> x.batch_transit >> x.batch_take;) {
        rtt.push_back(x.rtt);
        transport.push_back(x.rtt - x.server);
        worker_sums.request_write += x.request_write;
        worker_sums.batch_transit += x.batch_transit;
        worker_sums.batch_take += x.batch_take;
      }
    }
    const ProcessUsage server_use1 = process_usage();
    server_cpu_s = server_use1.cpu_s - server_use0.cpu_s;
    server_switches = server_use1.switches - server_use0.switches;
    for (auto& sv : services) {
      sv->stop();
      const service::ServiceStats st = sv->stats();
      server_stats.step_rounds += st.step_rounds;
      server_stats.coalesced_rounds += st.coalesced_rounds;
      server_stats.coalesced_requests += st.coalesced_requests;
      server_stages.requests += st.stages.requests;
      server_stages.request_transit_us += st.stages.request_transit_us;
      server_stages.queued_us += st.stages.queued_us;
      server_stages.step_us += st.stages.step_us;
      server_stages.publish_us += st.stages.publish_us;
    }
  }
  const double dds_rate = static_cast<double>(dds_steps) / (t_end - t_begin);
  in_process(subset_after, full_after, in_process_cpu_s);
  const double subset_rate = 0.5 * (subset_before + subset_after), full_rate = 0.5 * (full_before + full_after);

  const double n_worker = std::max<double>(1.0, static_cast<double>(rtt.size()));
  const double n_server = std::max<double>(1.0, static_cast<double>(server_stages.requests));
  double load1 = 0.0;
  std::ifstream("/proc/loadavg") >> load1;
  const nlohmann::json j = {
      {"bench", "dds"},
      {"servers", a.servers},
      {"workers", a.workers},
      {"envs_per_worker", a.envs_per_worker},
      {"steps_per_worker", a.steps},
      {"dds_env_steps_per_s", dds_rate},
      {"in_process_env_steps_per_s", subset_rate},
      {"in_process_full_batch_env_steps_per_s", full_rate},
      {"in_process_before_after", {subset_before, subset_after}},
      {"ratio", dds_rate / subset_rate},
      {"ratio_vs_full_batch", dds_rate / full_rate},
      {"round_trip_us", {{"p50", percentile(rtt, 0.5)}, {"p99", percentile(rtt, 0.99)}}},
      // Minus the server's step time of that batch: DDS transport plus, with several workers, queueing behind
      // the other workers' batches.
      {"dds_round_trip_us", {{"p50", percentile(transport, 0.5)}, {"p99", percentile(transport, 0.99)}}},
      // Mean per step request, in order along its way (system clock timestamps, SampleInfo).
      {"transport", config_transport(a)},
      // Simulator steps that served step requests; coalesced = one step for several workers' requests.
      {"server_rounds",
       {{"step_rounds", server_stats.step_rounds},
        {"coalesced_rounds", server_stats.coalesced_rounds},
        {"coalesced_requests", server_stats.coalesced_requests},
        {"coalesce_window_us", a.coalesce_window_us}}},
      {"stages_mean_us",
       {{"1_request_write", worker_sums.request_write / n_worker},
        {"2_request_transit", server_stages.request_transit_us / n_server},
        {"3_server_queued", server_stages.queued_us / n_server},
        {"4_step_render_fill", server_stages.step_us / n_server},
        {"5_publish_write", server_stages.publish_us / n_server},
        {"6_batch_transit_from_write", worker_sums.batch_transit / n_worker},
        {"7_worker_wake_take", worker_sums.batch_take / n_worker}}},
      // CPU microseconds (all threads, user + system) per env step: in-process (one worker's envs per step), and
      // through DDS split into the server process and the worker processes. Steadier than the rates under load.
      {"cpu_us_per_env_step",
       {{"in_process", 1e6 * in_process_cpu_s / (2.0 * a.steps * static_cast<double>(total_envs))},
        {"dds_server", 1e6 * server_cpu_s / static_cast<double>(dds_steps)},
        {"dds_workers", 1e6 * workers_cpu_s / static_cast<double>(dds_steps)},
        {"dds_total", 1e6 * (server_cpu_s + workers_cpu_s) / static_cast<double>(dds_steps)}}},
      // Per step request (one worker's round trip), all threads of the process(es).
      {"context_switches_per_request",
       {{"dds_server", server_switches / n_worker}, {"dds_worker", workers_switches / n_worker}}},
      {"machine", {{"hardware_threads", std::thread::hardware_concurrency()}, {"load_1min", load1}}}};
  std::printf("%s\n", j.dump(1).c_str());
}

}  // namespace

void add_bench_dds_command(CLI::App& app) {
  auto args = std::make_shared<BenchDdsArgs>();
  args->dds.domain = 141;  // 140-149: benchmarks (docs/DDS.md)
  auto* cmd = bench_command(app).add_subcommand(
      "dds", "Env steps/s through DDS with W worker processes vs in-process stepping; round trip p50/p99");
  cmd->add_option("--workers", args->workers, "worker processes (W)")->capture_default_str();
  cmd->add_option("--servers", args->servers,
                  "DDS services in this process (S, each its own participant and simulator; worker w joins server "
                  "w % S); the in-process rate is then S simulators")
      ->capture_default_str();
  cmd->add_option("--envs-per-worker", args->envs_per_worker, "environments per worker (M)")->capture_default_str();
  cmd->add_option("--steps", args->steps, "step requests per worker (N)")->capture_default_str();
  cmd->add_option("--scenes", args->scenes, "split folder with manifest.json, or any folder of meshes")
      ->capture_default_str();
  args->data.add_to(*cmd);
  cmd->add_option("--threads", args->threads, "server render threads, 0 = all cores")->capture_default_str();
  cmd->add_option("--coalesce-window-us", args->coalesce_window_us,
                  "server waits up to this long for the other workers' requests before stepping (0 = never)")
      ->check(CLI::Range(0, 1000000))
      ->capture_default_str();
  args->dds.add_to(*cmd);
  args->transport.add_to(*cmd);
  cmd->callback([args] { run_bench_dds(*args); });
}

}  // namespace ans::cli
