#include "train/communicator.h"

#include <torch/version.h>
#include <torch/csrc/distributed/c10d/PrefixStore.hpp>
#include <torch/csrc/distributed/c10d/TCPStore.hpp>
#include <torch/csrc/distributed/c10d/Types.hpp>
#include <torch/csrc/distributed/c10d/Work.hpp>
#if TORCH_VERSION_MAJOR >= 2
#include <torch/csrc/distributed/c10d/Backend.hpp>
#else
#include <torch/csrc/distributed/c10d/ProcessGroup.hpp>
#endif
#ifdef NB_WITH_GLOO
#include <torch/csrc/distributed/c10d/ProcessGroupGloo.hpp>
#endif
#ifdef NB_WITH_NCCL
#include <torch/csrc/distributed/c10d/ProcessGroupNCCL.hpp>
#endif

#include <algorithm>
#include <chrono>
#include <cstdlib>
#include <exception>
#include <limits>
#include <map>
#include <optional>
#include <sstream>
#include <thread>

#include "nb/base/env_integer.h"
#include "nb/base/error.h"

namespace nb {
namespace {

// libtorch 2.x split the process group into a front (c10d::ProcessGroup) and per-device backends; the
// Gloo and NCCL classes are backends there and process groups in 1.13. Both have the collectives used here.
#if TORCH_VERSION_MAJOR >= 2
using Group = c10d::Backend;
#else
using Group = c10d::ProcessGroup;
#endif
using Clock = std::chrono::steady_clock;

// A rank count, rank or port from the environment; validate() checks how they fit together.
int env_int(const char* name, int fallback, int lo = 0) {
  return static_cast<int>(env_integer(name, fallback, lo, std::numeric_limits<int>::max()));
}

// The first line of an exception's message (c10 errors carry a backtrace after it).
std::string cause(const std::exception& e) {
  const auto* c10 = dynamic_cast<const c10::Error*>(&e);
  std::string s = c10 ? c10->what_without_backtrace() : e.what();
  return s.substr(0, s.find('\n'));
}

std::vector<uint8_t> bytes(const std::string& s) { return {s.begin(), s.end()}; }

std::string join(const std::vector<int>& ranks) {
  std::string s;
  for (int r : ranks) s += (s.empty() ? "" : ", ") + std::to_string(r);
  return s;
}

std::chrono::milliseconds millis(double seconds) {
  return std::chrono::milliseconds(static_cast<int64_t>(seconds * 1000.0));
}

// Ranks whose key "<prefix><rank>" is not in the store yet.
std::vector<int> missing_keys(c10d::Store& store, const std::string& prefix, int world) {
  std::vector<int> missing;
  for (int r = 0; r < world; ++r)
    if (!store.check({prefix + std::to_string(r)})) missing.push_back(r);
  return missing;
}

[[maybe_unused]] bool is_loopback(const std::string& host) { return host == "localhost" || host.rfind("127.", 0) == 0; }

// torchrun's agent hosts the TCPStore itself at MASTER_ADDR:MASTER_PORT and says so in this variable.
bool agent_hosts_store() {
  const char* v = std::getenv("TORCHELASTIC_USE_AGENT_STORE");
  return v && std::string(v) == "True";
}

class C10dCommunicator;

class C10dPending : public PendingCollective {
 public:
  C10dPending(C10dCommunicator& comm, c10::intrusive_ptr<c10d::Work> work, std::string what)
      : comm_(comm), work_(std::move(work)), what_(std::move(what)) {}
  void wait() override;

 private:
  C10dCommunicator& comm_;
  c10::intrusive_ptr<c10d::Work> work_;
  std::string what_;
};

class C10dCommunicator : public Communicator {
 public:
  C10dCommunicator(const DistributedOptions& o, const c10::Device& device, const std::string& fingerprint)
      : rank_(o.rank), world_(o.world_size), timeout_s_(o.timeout_s), device_(device) {
    rendezvous(o, fingerprint);
    backend_ = o.backend != "auto" ? o.backend : (device.is_cuda() && nccl_built() ? "nccl" : "gloo");
    if (backend_ == "nccl" && !device.is_cuda())
      fail("--backend nccl needs a CUDA device (the device is ", device.str(), ")");
    // NCCL's wait() only orders CUDA streams unless blocking wait is on: a lost peer would then hang in
    // the next host sync instead of failing here after the timeout.
    if (backend_ == "nccl") {
      ::setenv("TORCH_NCCL_BLOCKING_WAIT", "1", 0);
      ::setenv("NCCL_BLOCKING_WAIT", "1", 0);
    }
    const auto group_store = c10::make_intrusive<c10d::PrefixStore>("nb_group", store_);
    try {
      group_ = backend_ == "nccl" ? make_nccl(group_store) : make_gloo(group_store, o.master_addr);
    } catch (const Error&) {
      throw;
    } catch (const std::exception& e) {
      lost("setting up the " + backend_ + " process group", cause(e));
    }
  }

  // After a failed collective one may still be pending with a lost peer: the group's destructor would
  // wait for it, so the process leaves it to exit instead.
  ~C10dCommunicator() override {
    if (broken_) {
      (void)group_.release();
      (void)store_.release();
    }
  }

  int rank() const override { return rank_; }
  int world_size() const override { return world_; }
  std::string backend() const override { return backend_; }
  c10::Device device() const override { return device_; }

  std::unique_ptr<PendingCollective> all_reduce_sum_async(torch::Tensor& tensor, const std::string& what) override {
    std::vector<at::Tensor> tensors{tensor};
    try {
      return std::make_unique<C10dPending>(*this, group_->allreduce(tensors), what);
    } catch (const std::exception& e) {
      lost(what, cause(e));
    }
  }

  void broadcast(std::vector<torch::Tensor>& tensors, const std::string& what) override {
    // One collective per dtype (Gloo broadcasts one tensor per call): flatten, broadcast, copy back.
    std::map<c10::ScalarType, std::vector<size_t>> by_type;
    for (size_t i = 0; i < tensors.size(); ++i) by_type[tensors[i].scalar_type()].push_back(i);
    for (const auto& [type, indices] : by_type) {
      std::vector<torch::Tensor> flat;
      for (size_t i : indices) flat.push_back(tensors[i].detach().reshape(-1));
      std::vector<at::Tensor> buffer{torch::cat(flat)};
      c10d::BroadcastOptions options;
      options.rootRank = 0;
      try {
        group_->broadcast(buffer, options)->wait();
      } catch (const std::exception& e) {
        lost(what, cause(e));
      }
      int64_t offset = 0;
      torch::NoGradGuard no_grad;
      for (size_t i : indices) {
        const int64_t n = tensors[i].numel();
        tensors[i].copy_(buffer[0].narrow(0, offset, n).view_as(tensors[i]));
        offset += n;
      }
    }
  }

  void barrier(const std::string& what) override {
    try {
      group_->barrier()->wait();
    } catch (const std::exception& e) {
      lost(what, cause(e));
    }
  }

  // A collective failed: the survivors announce themselves in the store, and the ranks that do not
  // within a few seconds are named as lost. Rank 0 hosts the store, so its loss shows as an unreachable store.
  [[noreturn]] void lost(const std::string& what, const std::string& why) {
    broken_ = true;
    std::vector<int> missing;
    try {
      store_->set("nb/alive/" + std::to_string(rank_), bytes("1"));
      const auto deadline = Clock::now() + millis(std::min(timeout_s_, 10.0));
      while (!(missing = missing_keys(*store_, "nb/alive/", world_)).empty() && Clock::now() < deadline)
        std::this_thread::sleep_for(std::chrono::milliseconds(100));
    } catch (const std::exception&) {
      fail("lost rank 0 (the rendezvous host) during ", what, "; rank ", rank_, " stops: ", why);
    }
    if (missing.empty()) fail(what, " failed on rank ", rank_, ": ", why);
    fail("lost rank", missing.size() > 1 ? "s " : " ", join(missing), " during ", what, "; rank ", rank_,
         " stops: ", why);
  }

 private:
  static bool nccl_built() {
#ifdef NB_WITH_NCCL
    return true;
#else
    return false;
#endif
  }

  void rendezvous(const DistributedOptions& o, const std::string& fingerprint) {
    const std::string where = o.master_addr + ":" + std::to_string(o.master_port);
    c10d::TCPStoreOptions so;
    so.port = static_cast<uint16_t>(o.master_port);
    so.isServer = o.rank == 0 && !agent_hosts_store();
    so.waitWorkers = false;  // the join below names the ranks that are missing
    so.timeout = millis(o.timeout_s);
    try {
      // Keys of one attempt (torchrun restarts workers against the same agent store).
      const char* restart = std::getenv("TORCHELASTIC_RESTART_COUNT");
      store_ = c10::make_intrusive<c10d::PrefixStore>(std::string("nb_attempt_") + (restart ? restart : "0"),
                                                      c10::make_intrusive<c10d::TCPStore>(o.master_addr, so));
    } catch (const std::exception& e) {
      if (o.rank == 0) fail("rank 0 cannot host the rendezvous at ", where, ": ", cause(e));
      fail("rank ", o.rank, " cannot reach rank 0's rendezvous at ", where, " within ", o.timeout_s, " s: ", cause(e));
    }
    const std::string mine = std::to_string(o.world_size) + " " + fingerprint;
    std::vector<int> missing;
    try {
      if (store_->add("nb/rank_taken/" + std::to_string(o.rank), 1) > 1)
        fail("rank ", o.rank, " was started twice (rendezvous at ", where, ")");
      store_->set("nb/join/" + std::to_string(o.rank), bytes(mine));
      const auto deadline = Clock::now() + millis(o.timeout_s);
      while (!(missing = missing_keys(*store_, "nb/join/", o.world_size)).empty() && Clock::now() < deadline)
        std::this_thread::sleep_for(std::chrono::milliseconds(50));
    } catch (const std::exception& e) {
      fail("rank ", o.rank, " lost the rendezvous at ", where, " while waiting for the others: ", cause(e));
    }
    if (!missing.empty())
      fail("rank", missing.size() > 1 ? "s " : " ", join(missing), " did not join within ", o.timeout_s,
           " s (rendezvous at ", where, ", world size ", o.world_size, ", see --dist-timeout)");
    std::optional<Error> refused;
    try {
      for (int r = 0; r < o.world_size; ++r) {
        const auto v = store_->get("nb/join/" + std::to_string(r));
        const std::string theirs(v.begin(), v.end());
        if (theirs.substr(0, theirs.find(' ')) != std::to_string(o.world_size))
          fail("rank ", r, " was started with world size ", theirs.substr(0, theirs.find(' ')), ", rank ", o.rank,
               " with ", o.world_size);
        if (theirs != mine)
          fail("rank ", r, "'s resolved config differs from rank ", o.rank, "'s",
               first_difference(theirs.substr(theirs.find(' ') + 1), fingerprint),
               ": start every rank with the same config file and --set overrides");
      }
    } catch (const Error& e) {
      refused = e;
    }
    // No rank leaves before every rank has read every join: rank 0 hosts the store, and leaving first turned the
    // others' refusal into "Broken pipe". A peer lost here is an error only when nothing was refused.
    try {
      store_->set("nb/checked/" + std::to_string(o.rank), bytes("1"));
      const auto deadline = Clock::now() + millis(std::min(o.timeout_s, 10.0));
      while (!missing_keys(*store_, "nb/checked/", o.world_size).empty() && Clock::now() < deadline)
        std::this_thread::sleep_for(std::chrono::milliseconds(50));
    } catch (const std::exception& e) {
      if (!refused) fail("rank ", o.rank, " lost the rendezvous at ", where, " after the join: ", cause(e));
    }
    if (refused) throw *refused;
  }

  // " at 'key' (theirs there, mine here)" for the first line of two fingerprints (config_fingerprint's
  // "key: value" lines) that differs, "" when none can be named.
  static std::string first_difference(const std::string& theirs, const std::string& mine) {
    std::istringstream a(theirs), b(mine);
    std::string la, lb;
    while (true) {
      const bool more_a = static_cast<bool>(std::getline(a, la)), more_b = static_cast<bool>(std::getline(b, lb));
      if (!more_a && !more_b) return "";
      if (more_a && more_b && la == lb) continue;
      const std::string& line = more_a ? la : lb;
      const std::string key = line.substr(0, line.find(": "));
      const auto value = [&](const std::string& l, bool present) {
        return present && l.compare(0, key.size() + 2, key + ": ") == 0 ? l.substr(key.size() + 2) : "(absent)";
      };
      return " at '" + key + "' (" + value(la, more_a) + " there, " + value(lb, more_b) + " here)";
    }
  }

  c10::intrusive_ptr<Group> make_gloo(const c10::intrusive_ptr<c10d::Store>& store, const std::string& master) {
#ifdef NB_WITH_GLOO
    auto options = c10d::ProcessGroupGloo::Options::create(millis(timeout_s_));
    const char* ifname = std::getenv("GLOO_SOCKET_IFNAME");
    // Loopback only when every rank is on this machine (LOCAL_WORLD_SIZE, as torchrun and
    // train_distributed.sh set it, equals the world size); otherwise the address the host name resolves to.
    const int local_world = env_int("LOCAL_WORLD_SIZE", world_, 1);
    options->devices.push_back(ifname && *ifname ? c10d::ProcessGroupGloo::createDeviceForInterface(ifname)
                               : is_loopback(master) && local_world == world_
                                   ? c10d::ProcessGroupGloo::createDeviceForHostname("127.0.0.1")
                                   : c10d::ProcessGroupGloo::createDefaultDevice());
    return c10::make_intrusive<c10d::ProcessGroupGloo>(store, rank_, world_, options);
#else
    (void)store;
    (void)master;
    fail("this build has no Gloo backend (the libgloo-dev headers were not found when it was configured)");
#endif
  }

  c10::intrusive_ptr<Group> make_nccl(const c10::intrusive_ptr<c10d::Store>& store) {
#ifdef NB_WITH_NCCL
    auto options = c10d::ProcessGroupNCCL::Options::create();
    options->timeout = millis(timeout_s_);
    return c10::make_intrusive<c10d::ProcessGroupNCCL>(store, rank_, world_, options);
#else
    (void)store;
    fail("this build has no NCCL backend (libtorch without CUDA, or nccl.h not found when it was configured)");
#endif
  }

  int rank_, world_;
  double timeout_s_;
  c10::Device device_;
  std::string backend_;
  c10::intrusive_ptr<c10d::Store> store_;
  c10::intrusive_ptr<Group> group_;
  bool broken_ = false;  // a collective failed
};

void C10dPending::wait() {
  try {
    work_->wait();
  } catch (const std::exception& e) {
    comm_.lost(what_, cause(e));
  }
}

}  // namespace

DistributedOptions distributed_options_from_env() {
  DistributedOptions o;
  o.world_size = env_int("WORLD_SIZE", o.world_size, 1);
  o.rank = env_int("RANK", o.rank);
  o.local_rank = env_int("LOCAL_RANK", -1);  // unset: rank modulo the GPUs (see train())
  if (const char* a = std::getenv("MASTER_ADDR"); a && *a) o.master_addr = a;
  o.master_port = env_int("MASTER_PORT", o.master_port, 1);
  return o;
}

void validate(const DistributedOptions& o) {
  if (o.world_size < 1) fail("world size must be >= 1, got ", o.world_size);
  if (o.rank < 0 || o.rank >= o.world_size) fail("rank ", o.rank, " is not in 0..", o.world_size - 1);
  if (o.local_rank < -1) fail("local rank must be >= 0, got ", o.local_rank);
  if (o.master_port < 1 || o.master_port > 65535) fail("master port ", o.master_port, " is not in 1..65535");
  if (!(o.timeout_s > 0)) fail("--dist-timeout must be > 0 seconds, got ", o.timeout_s);
  if (o.backend != "auto" && o.backend != "gloo" && o.backend != "nccl")
    fail("--backend must be auto, gloo or nccl, got '", o.backend, "'");
  if (o.master_addr.empty()) fail("master address is empty");
}

std::unique_ptr<Communicator> Communicator::connect(const DistributedOptions& options, const c10::Device& device,
                                                    const std::string& fingerprint) {
  validate(options);
  return std::make_unique<C10dCommunicator>(options, device, fingerprint);
}

bool any_rank(Communicator* comm, bool flag, const std::string& what) {
  if (!comm) return flag;
  auto t = torch::tensor({flag ? 1.0f : 0.0f}).to(comm->device());
  comm->all_reduce_sum(t, what);
  return t.item<float>() > 0.5f;
}

}  // namespace nb
