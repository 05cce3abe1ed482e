#include "trainer/distributed/collective.h"

#include <arpa/inet.h>
#include <netdb.h>
#include <sys/socket.h>
#include <unistd.h>

#include <torch/csrc/distributed/c10d/ProcessGroupGloo.hpp>
#include <torch/csrc/distributed/c10d/TCPStore.hpp>
#include <torch/torch.h>

#include <chrono>
#include <cstdlib>
#include <cstring>

#include "common/error.h"
#include "trainer/gradient_sync.h"

namespace ans::trainer {
namespace {

std::string first_line(const std::string& s) { return s.substr(0, s.find('\n')); }

// Every collective's failure reads the same: which rank, what it was doing, the likely causes, c10d's message.
[[noreturn]] void group_failed(int rank, const std::string& what, const std::exception& e) {
  throw Error("trainer rank " + std::to_string(rank) + ": " + what + " failed (a rank died or hung past " +
              "--dp-timeout-s, or the network broke): " + first_line(e.what()));
}

// The local address of the route to host:port (a connected UDP socket sends nothing), for Gloo to bind.
std::string local_address_towards(const std::string& host, int port) {
  addrinfo hints{}, *res = nullptr;
  hints.ai_family = AF_INET;
  hints.ai_socktype = SOCK_DGRAM;
  if (getaddrinfo(host.c_str(), std::to_string(port).c_str(), &hints, &res) != 0 || res == nullptr)
    throw Error("trainer: --rendezvous host '" + host + "' does not resolve");
  const int fd = ::socket(AF_INET, SOCK_DGRAM, 0);
  std::string out;
  if (fd >= 0 && ::connect(fd, res->ai_addr, res->ai_addrlen) == 0) {
    sockaddr_in local{};
    socklen_t len = sizeof local;
    char buf[INET_ADDRSTRLEN] = {};
    if (::getsockname(fd, reinterpret_cast<sockaddr*>(&local), &len) == 0 &&
        ::inet_ntop(AF_INET, &local.sin_addr, buf, sizeof buf) != nullptr)
      out = buf;
  }
  if (fd >= 0) ::close(fd);
  freeaddrinfo(res);
  if (out.empty()) throw Error("trainer: no route to the --rendezvous host '" + host + "'");
  return out;
}

}  // namespace

void DistributedConfig::validate() const {
  require(world_size >= 1, "trainer: --world-size must be >= 1");
  require(rank >= 0 && rank < world_size,
          "trainer: --rank " + std::to_string(rank) + " is outside 0.." + std::to_string(world_size - 1));
  require(timeout_s > 0 && join_timeout_s > 0, "trainer: --dp-timeout-s and --dp-join-timeout-s must be positive");
  if (!enabled()) return;
  const auto colon = rendezvous.rfind(':');
  require(colon != std::string::npos && colon > 0 && colon + 1 < rendezvous.size(),
          "trainer: --rendezvous '" + rendezvous + "' is not HOST:PORT");
  const std::string p = rendezvous.substr(colon + 1);
  require(p.find_first_not_of("0123456789") == std::string::npos && p.size() <= 5 && std::stoi(p) >= 1 &&
              std::stoi(p) <= 65535,
          "trainer: --rendezvous port '" + p + "' is not in 1..65535");
}

std::string DistributedConfig::host() const { return rendezvous.substr(0, rendezvous.rfind(':')); }
int DistributedConfig::port() const { return std::stoi(rendezvous.substr(rendezvous.rfind(':') + 1)); }

namespace {

class GlooGradientSync final : public GradientSync {
 public:
  GlooGradientSync(c10d::ProcessGroupGloo& group, int rank) : group_(group), rank_(rank) {}

  // One flat buffer per call: each parameter's weighted gradient, then a 1 where it is defined; the weight last.
  bool average(const std::vector<torch::Tensor>& params, double weight) override {
    int64_t n = 1;
    for (const auto& p : params) n += p.numel() + 1;
    auto flat = torch::zeros({n}, torch::kFloat32);
    int64_t at = 0;
    for (const auto& p : params) {
      const int64_t k = p.numel();
      if (p.grad().defined()) {
        flat.slice(0, at, at + k).copy_(p.grad().detach().reshape({k}).to(torch::kCPU, torch::kFloat32) * weight);
        flat[at + k] = 1.0f;
      }
      at += k + 1;
    }
    flat[n - 1] = static_cast<float>(weight);
    sum(flat, "averaging gradients");
    const double total = flat[n - 1].item<double>();
    if (!(total > 0)) return false;
    const float* f = flat.data_ptr<float>();
    at = 0;
    for (const auto& p : params) {
      const int64_t k = p.numel();
      torch::Tensor& g = const_cast<torch::Tensor&>(p).mutable_grad();
      if (f[at + k] > 0) {
        if (!g.defined()) g = torch::zeros_like(p);
        g.copy_((flat.slice(0, at, at + k) / total).view(p.sizes()).to(p.device(), p.scalar_type()));
      } else if (g.defined()) {
        g = torch::Tensor();
      }
      at += k + 1;
    }
    return true;
  }

  void average_buffers(const std::vector<torch::Tensor>& buffers, double weight) override {
    int64_t n = 1;
    for (const auto& b : buffers) n += b.numel();
    auto flat = torch::empty({n}, torch::kFloat64);
    int64_t at = 0;
    for (const auto& b : buffers) {
      const int64_t k = b.numel();
      flat.slice(0, at, at + k).copy_(b.detach().reshape({k}).to(torch::kCPU, torch::kFloat64) * weight);
      at += k;
    }
    flat[n - 1] = weight;
    sum(flat, "averaging batch-norm statistics");
    const double total = flat[n - 1].item<double>();
    if (!(total > 0)) return;
    at = 0;
    torch::NoGradGuard no_grad;
    for (const auto& b : buffers) {
      const int64_t k = b.numel();
      auto v = flat.slice(0, at, at + k) / total;
      if (!b.is_floating_point()) v = v.round();
      const_cast<torch::Tensor&>(b).copy_(v.view(b.sizes()).to(b.device(), b.scalar_type()));
      at += k;
    }
  }

 private:
  void sum(const torch::Tensor& flat, const char* what) {
    std::vector<at::Tensor> t{flat};
    try {
      group_.allreduce(t)->wait();
    } catch (const std::exception& e) {
      group_failed(rank_, what, e);
    }
  }

  c10d::ProcessGroupGloo& group_;
  int rank_;
};

}  // namespace

struct Collective::Impl {
  DistributedConfig cfg;
  c10::intrusive_ptr<c10d::ProcessGroupGloo> group;
  std::unique_ptr<GlooGradientSync> sync;

};

Collective::Collective(const DistributedConfig& config) : impl_(std::make_unique<Impl>()) {
  config.validate();
  Impl& m = *impl_;
  m.cfg = config;
  const auto timeout = std::chrono::milliseconds(static_cast<int64_t>(config.timeout_s * 1000));
  const auto join_timeout = std::chrono::milliseconds(static_cast<int64_t>(config.join_timeout_s * 1000));
  try {
    c10d::TCPStoreOptions so;
    so.port = static_cast<std::uint16_t>(config.port());
    so.isServer = config.rank == 0;
    so.numWorkers = static_cast<std::size_t>(config.world_size);
    so.waitWorkers = true;
    so.timeout = join_timeout;
    auto store = c10::make_intrusive<c10d::TCPStore>(config.host(), so);
    auto opts = c10d::ProcessGroupGloo::Options::create(timeout);
    std::string iface = config.interface;
    if (iface.empty())
      if (const char* env = std::getenv("GLOO_SOCKET_IFNAME")) iface = env;
    if (!iface.empty()) {
      opts->devices.push_back(c10d::ProcessGroupGloo::createDeviceForInterface(iface));
    } else {
      opts->devices.push_back(
          c10d::ProcessGroupGloo::createDeviceForHostname(local_address_towards(config.host(), config.port())));
    }
    opts->threads = 1;
    m.group = c10::make_intrusive<c10d::ProcessGroupGloo>(store, config.rank, config.world_size, opts);
  } catch (const Error&) {
    throw;
  } catch (const std::exception& e) {
    throw Error("trainer rank " + std::to_string(config.rank) + ": cannot join the " +
                std::to_string(config.world_size) + " ranks at --rendezvous " + config.rendezvous +
                " within --dp-join-timeout-s " + std::to_string(static_cast<int>(config.join_timeout_s)) + ": " +
                first_line(e.what()));
  }
  m.sync = std::make_unique<GlooGradientSync>(*m.group, config.rank);
}

Collective::~Collective() = default;

int Collective::rank() const { return impl_->cfg.rank; }
int Collective::world_size() const { return impl_->cfg.world_size; }
GradientSync* Collective::gradient_sync() { return impl_->sync.get(); }

void Collective::sum(std::vector<double>& values) {
  auto t = torch::from_blob(values.data(), {static_cast<int64_t>(values.size())}, torch::kFloat64).clone();
  std::vector<at::Tensor> ts{t};
  try {
    impl_->group->allreduce(ts)->wait();
  } catch (const std::exception& e) {
    group_failed(impl_->cfg.rank, "agreeing on the next update", e);
  }
  std::memcpy(values.data(), t.data_ptr<double>(), values.size() * sizeof(double));
}

void Collective::broadcast(std::string& bytes, int root) {
  c10d::BroadcastOptions o;
  o.rootRank = root;
  try {
    std::vector<at::Tensor> size{torch::tensor({static_cast<int64_t>(bytes.size())}, torch::kInt64)};
    impl_->group->broadcast(size, o)->wait();
    const int64_t n = size[0][0].item<int64_t>();
    std::vector<at::Tensor> data{torch::empty({n}, torch::kUInt8)};
    if (impl_->cfg.rank == root) std::memcpy(data[0].data_ptr<uint8_t>(), bytes.data(), bytes.size());
    impl_->group->broadcast(data, o)->wait();
    bytes.assign(reinterpret_cast<const char*>(data[0].data_ptr<uint8_t>()), static_cast<std::size_t>(n));
  } catch (const std::exception& e) {
    group_failed(impl_->cfg.rank, "broadcasting rank " + std::to_string(root) + "'s state", e);
  }
}

}  // namespace ans::trainer
