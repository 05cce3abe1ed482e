#include "trainer/checkpoint.h"

#include <ATen/CPUGeneratorImpl.h>
#include <torch/serialize.h>

#include <filesystem>
#include <cstring>
#include <mutex>
#include <sstream>

#include "common/error.h"

namespace ans::trainer {
namespace {

std::string first_line(const std::string& s) { return s.substr(0, s.find('\n')); }

torch::Tensor string_tensor(const std::string& s) {
  auto t = torch::empty({static_cast<int64_t>(s.size())}, torch::kUInt8);
  std::memcpy(t.data_ptr<uint8_t>(), s.data(), s.size());
  return t;
}

std::string tensor_string(const torch::Tensor& t) {
  const auto c = t.contiguous();
  return {reinterpret_cast<const char*>(c.data_ptr<uint8_t>()), static_cast<size_t>(c.numel())};
}

}  // namespace

void save_parts(torch::serialize::OutputArchive& root, const CheckpointParts& p) {
  for (const auto& [name, m] : p.modules) {
    torch::serialize::OutputArchive a;
    m->save(a);
    root.write("module." + name, a);
  }
  for (const auto& [name, o] : p.optimizers) {
    torch::serialize::OutputArchive a;
    o->save(a);
    root.write("optimizer." + name, a);
  }
}

void load_parts(torch::serialize::InputArchive& root, CheckpointParts& p, const std::string& what) {
  for (auto& [name, m] : p.modules) {
    torch::serialize::InputArchive a;
    require(root.try_read("module." + name, a), what + ": no module '" + name + "'");
    m->load(a);
  }
  for (auto& [name, o] : p.optimizers) {
    torch::serialize::InputArchive a;
    require(root.try_read("optimizer." + name, a), what + ": no optimizer '" + name + "'");
    o->load(a);
  }
}

void save_checkpoint(const std::string& path, const CheckpointParts& p) {
  try {
    torch::serialize::OutputArchive root;
    save_parts(root, p);
    std::vector<int64_t> values;
    std::string names;
    for (const auto& [k, v] : p.counters) names += k + '\n', values.push_back(v);
    root.write("counters.names", string_tensor(names));
    root.write("counters.values", torch::tensor(values, torch::kInt64));
    if (p.rng) {
      std::ostringstream os;
      os << *p.rng;
      root.write("rng.ans", string_tensor(os.str()));
    }
    {
      auto gen = at::detail::getDefaultCPUGenerator();
      std::lock_guard<std::mutex> lock(gen.mutex());
      root.write("rng.torch_cpu", gen.get_state());
    }
    const std::string tmp = path + ".tmp";
    root.save_to(tmp);
    std::filesystem::rename(tmp, path);
  } catch (const Error&) {
    throw;
  } catch (const std::exception& e) {
    throw Error("checkpoint '" + path + "': cannot write: " + first_line(e.what()));
  }
}

void load_checkpoint(const std::string& path, CheckpointParts& p) {
  require(std::filesystem::is_regular_file(path), "checkpoint '" + path + "': no such file");
  try {
    // Tensors land on the modules' device (a CUDA run reloads onto CUDA); small state goes back to the CPU below.
    torch::Device device = torch::kCPU;
    if (!p.modules.empty() && !p.modules.front().second->parameters().empty()) {
      device = p.modules.front().second->parameters().front().device();
    }
    torch::serialize::InputArchive root;
    root.load_from(path, device);
    load_parts(root, p, "checkpoint '" + path + "'");
    torch::Tensor names, values;
    root.read("counters.names", names);
    root.read("counters.values", values);
    p.counters.clear();
    values = values.cpu();
    std::istringstream is(tensor_string(names.cpu()));
    std::string k;
    for (int64_t i = 0; std::getline(is, k); ++i) p.counters[k] = values[i].item<int64_t>();
    if (p.rng) {
      torch::Tensor r;
      require(root.try_read("rng.ans", r), "checkpoint '" + path + "': no ans rng state");
      std::istringstream rs(tensor_string(r.cpu()));
      rs >> *p.rng;
    }
    torch::Tensor g;
    root.read("rng.torch_cpu", g);
    auto gen = at::detail::getDefaultCPUGenerator();
    std::lock_guard<std::mutex> lock(gen.mutex());
    gen.set_state(g.cpu());
  } catch (const Error&) {
    throw;
  } catch (const c10::Error& e) {
    throw Error("checkpoint '" + path + "': unreadable or does not match: " + first_line(e.what_without_backtrace()));
  }
}

}  // namespace ans::trainer
