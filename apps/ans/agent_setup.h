#pragma once
// What `ans agent` and `ans eval` share: the agent stack's configuration for the server's camera, and joining a
// server. Header-only, for the cmd_*.cpp files.
#include <chrono>
#include <cstdio>
#include <string>
#include <vector>

#include <CLI/CLI.hpp>

#include "agent/policies/agent_stack.h"
#include "common/error.h"
#include "server/render/camera.h"
#include "server/service/worker_client.h"

namespace ans::cli {

// Servers render with the default camera (128 x 128, 90 deg HFOV, 1.25 m): the frame size the messages carry.
inline policies::AgentStackConfig agent_stack_config(int map_size, int max_steps, int threads) {
  policies::AgentStackConfig c;
  const render::CameraConfig camera;
  c.set_camera(camera.width, camera.height, camera.hfov_deg, camera.height_m);
  c.mapper.map_size = map_size;
  c.max_steps = max_steps;
  c.threads = threads;
  c.validate();
  return c;
}

// The options `ans agent` and `ans eval` share: episode length, the agent map, threads, how long to wait.
inline void add_agent_stack_options(CLI::App& cmd, int& steps, int& map_size, int& threads, int& wait_s) {
  cmd.add_option("--steps", steps, "steps per episode (at most the server's --max-steps)")->capture_default_str();
  cmd.add_option("--map-size", map_size, "agent map cells per side (5 cm)")->capture_default_str();
  cmd.add_option("--threads", threads, "agent threads, 0 = all cores")->capture_default_str();
  cmd.add_option("--wait", wait_s, "seconds to wait for a server")->capture_default_str();
}

// Waits for a server, reads its status and joins with `envs` environments. Throws ans::Error naming the domain.
inline std::vector<service::EnvId> join_server(service::WorkerClient& client, int domain, std::size_t envs,
                                               service::ServerInfo& info, std::chrono::seconds wait) {
  require(client.wait_for_server(std::chrono::duration_cast<std::chrono::milliseconds>(wait)),
          "no ans server answered on DDS domain " + std::to_string(domain) + " within " +
              std::to_string(wait.count()) + " s");
  const auto status = client.status(std::chrono::milliseconds(3000));
  require(status.has_value(), "the server on domain " + std::to_string(domain) + " published no status in 3 s");
  info = *status;
  return client.join(envs, std::chrono::milliseconds(10000));
}

}  // namespace ans::cli
