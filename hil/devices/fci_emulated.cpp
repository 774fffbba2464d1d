#include "hil/devices/fci_emulated.hpp"

#include <arpa/inet.h>
#include <netinet/in.h>
#include <sys/socket.h>
#include <unistd.h>

#include <atomic>
#include <memory>
#include <utility>

#include "drivers/device_uri.hpp"
#include "drivers/fci/fci_uri.hpp"
#include "drivers/monotonic_clock.hpp"
#include "drivers/sim/sim_arm.hpp"
#include "drivers/sim/world.hpp"
#include "hil/devices/emulation.hpp"
#include "hil/devices/fci_server.hpp"

namespace hil::devices {

namespace {

using controllers::TimeNs;

/// True when TCP `address`:1337 can be bound now (nobody listens there).
bool portFree(std::uint32_t address) {
  const int fd = ::socket(AF_INET, SOCK_STREAM | SOCK_CLOEXEC, 0);
  if (fd < 0) return false;
  const int one = 1;
  ::setsockopt(fd, SOL_SOCKET, SO_REUSEADDR, &one, sizeof one);
  sockaddr_in a{};
  a.sin_family = AF_INET;
  a.sin_port = htons(fci::kCommandPort);
  a.sin_addr.s_addr = htonl(address);
  const bool ok = ::bind(fd, reinterpret_cast<const sockaddr*>(&a), sizeof a) == 0;
  ::close(fd);
  return ok;
}

std::string dotted(std::uint32_t address) {
  in_addr a{};
  a.s_addr = htonl(address);
  char buf[INET_ADDRSTRLEN];
  ::inet_ntop(AF_INET, &a, buf, sizeof buf);
  return buf;
}

/// The twin as the bench sees it (a Device it configures and activates); activating it builds
/// the server on the arm.
class ServedTwin final : public drivers::Device {
 public:
  ServedTwin(sim::World& world, const std::string& name, const sim::SimArmConfig& config,
             std::uint32_t address)
      : drivers::Device(name), world_(world), arm_(world, name, config), address_(address) {}
  ~ServedTwin() override {
    server_.store(nullptr);
    owned_.reset();  // before the arm it drives
  }

  [[nodiscard]] FciServer* server() const noexcept { return server_.load(); }
  [[nodiscard]] sim::World& world() noexcept { return world_; }

 protected:
  void onConfigure() override { arm_.configure(); }
  void onActivate() override {
    arm_.activate();
    if (!owned_) {
      FciServerConfig sc;
      sc.address = address_;
      owned_ = std::make_unique<FciServer>(world_, arm_, sc);
      server_.store(owned_.get());
    }
  }
  void onDeactivate() noexcept override { arm_.deactivate(); }
  void onShutdown() noexcept override { arm_.shutdown(); }

 private:
  sim::World& world_;
  sim::SimArm arm_;
  std::uint32_t address_;
  std::unique_ptr<FciServer> owned_;
  std::atomic<FciServer*> server_{nullptr};
};

/// Pumps the twin's server from the world loop (and the set-up's pumping), on the clock the
/// file comment describes.
class ServedFciEmulator final : public EmulatorHandle, public PumpedDevice {
 public:
  explicit ServedFciEmulator(ServedTwin& twin) : twin_(twin) {}

  void pumpCommands() noexcept override {
    FciServer* s = twin_.server();
    if (!s || silent_.load(std::memory_order_relaxed)) return;
    s->beforeStep(clock());
  }

  void pump() noexcept override {
    FciServer* s = twin_.server();
    if (!s || silent_.load(std::memory_order_relaxed)) return;
    const TimeNs world_t = twin_.world().time();
    if (world_t == last_world_t_) {
      // The world stands still (set-up): one server step per wall-clock millisecond.
      const TimeNs now = drivers::monotonicNs();
      if (now - last_setup_step_ < sim::kStepNs) return;
      last_setup_step_ = now;
      setup_ns_ += sim::kStepNs;
      s->beforeStep(clock());
      s->afterStep(clock());
      return;
    }
    last_world_t_ = world_t;
    s->afterStep(clock());
  }

  void setSilent(bool silent) override { silent_.store(silent); }
  void stop() override { silent_.store(true); }

 private:
  [[nodiscard]] TimeNs clock() const noexcept { return setup_ns_ + twin_.world().time(); }

  ServedTwin& twin_;
  std::atomic<bool> silent_{false};
  TimeNs setup_ns_{0};
  TimeNs last_world_t_{0};
  TimeNs last_setup_step_{0};
};

}  // namespace

DeviceInstance serveFciInProcess(const DeviceContext& c, std::string& driver_uri) {
  const drivers::fci::FciUriParse parsed = drivers::fci::parseFciUri(c.uri);
  if (!parsed.ok) throw DeviceError(c.what + ": " + parsed.error);
  const std::string& host = parsed.endpoint.host;
  in_addr literal{};
  std::uint32_t address = 0;
  if (::inet_pton(AF_INET, host.c_str(), &literal) == 1 && (ntohl(literal.s_addr) >> 24) == 127) {
    address = ntohl(literal.s_addr);
    driver_uri = c.uri;
  } else {
    for (std::uint32_t i = 0; i < 64 && address == 0; ++i) {
      const std::uint32_t a = (127U << 24) | (1U << 16) | (i << 8) | 2U;  // 127.1.i.2
      if (portFree(a)) address = a;
    }
    if (address == 0) {
      throw DeviceError(c.what +
                        ": --emulate: no loopback address 127.1.0-63.2 has TCP port "
                        "1337 free for the simulated Panda");
    }
    const std::size_t host_at = c.uri.find("://") + 3;
    driver_uri = c.uri.substr(0, host_at) + dotted(address) + c.uri.substr(host_at + host.size());
  }
  DeviceInstance d;
  auto twin = std::make_unique<ServedTwin>(*c.world, c.name + "/twin", c.sim_arm, address);
  auto emulator = std::make_unique<ServedFciEmulator>(*twin);
  c.emulators->add(static_cast<PumpedDevice&>(*emulator));
  d.twin = std::move(twin);
  d.emulator = std::move(emulator);
  return d;
}

}  // namespace hil::devices
