#include "hil/devices/standalone.hpp"

#include <arpa/inet.h>
#include <poll.h>
#include <sys/socket.h>
#include <sys/stat.h>
#include <sys/un.h>
#include <unistd.h>

#include <cerrno>
#include <cstring>
#include <stdexcept>
#include <utility>

#include "drivers/device_uri.hpp"
#include "drivers/fci/fci_uri.hpp"
#include "drivers/rdt/rdt_emulator.hpp"
#include "drivers/rdt/rdt_protocol.hpp"
#include "drivers/sim/sim_arm.hpp"
#include "drivers/sim/sim_ft_sensor.hpp"
#include "drivers/sim/sim_hand.hpp"
#include "drivers/sim/world.hpp"
#include "drivers/smp/smp_emulator.hpp"
#include "drivers/smp/smp_hand.hpp"
#include "drivers/smp/smp_protocol.hpp"
#include "drivers/svh/svh_emulator.hpp"
#include "hil/devices/emulation.hpp"
#include "hil/devices/fci_server.hpp"
#include "hil/devices/registry.hpp"

namespace hil::devices {

namespace {

using controllers::TimeNs;

[[noreturn]] void refuse(const std::string& uri, const std::string& why) {
  throw DeviceError("'" + uri + "': " + why);
}

/// The simulated device's lifecycle up to active, off the loop.
void start(drivers::Device& device) {
  device.configure();
  device.activate();
}

// --- F/T over RDT ----------------------------------------------------------------------------

class ServedRdt final : public ServedDevice {
 public:
  ServedRdt(std::string scheme, std::string address, std::unique_ptr<sim::SimFtSensor> twin,
            std::unique_ptr<drivers::rdt::RdtEmulator> emulator)
      : scheme_(std::move(scheme)),
        address_(std::move(address)),
        twin_(std::move(twin)),
        emulator_(std::move(emulator)) {}
  [[nodiscard]] std::string endpoint() const override {
    return scheme_ + ": " + address_ + ":" + std::to_string(emulator_->port());
  }
  void afterStep(TimeNs t) noexcept override { emulator_->pump(t); }
  [[nodiscard]] std::string hostUri() const override {
    return scheme_ + "://" + address_ + ":" + std::to_string(emulator_->port());
  }
  [[nodiscard]] std::string summary() const override {
    const drivers::rdt::RdtEmulatorStats s = emulator_->stats();
    return std::to_string(s.records_sent) + " records sent, " + std::to_string(s.starts) +
           " stream starts, " + std::to_string(s.bad_requests) + " bad requests";
  }

 private:
  std::string scheme_;
  std::string address_;
  std::unique_ptr<sim::SimFtSensor> twin_;               // read by the emulator's source:
  std::unique_ptr<drivers::rdt::RdtEmulator> emulator_;  // destroyed before the twin
};

// --- the SVH on a pseudo-terminal ------------------------------------------------------------

class ServedSvh final : public ServedDevice {
 public:
  ServedSvh(std::unique_ptr<sim::SimHand> twin, std::unique_ptr<drivers::svh::SvhEmulator> e)
      : twin_(std::move(twin)), emulator_(std::move(e)) {}
  [[nodiscard]] std::string endpoint() const override { return "svh: " + emulator_->slavePath(); }
  [[nodiscard]] std::string hostUri() const override { return "svh://" + emulator_->slavePath(); }
  void afterStep(TimeNs t) noexcept override { emulator_->pump(t); }
  [[nodiscard]] std::string summary() const override {
    const drivers::svh::SvhEmulatorStats s = emulator_->stats();
    return std::to_string(s.frames_received) + " frames received, " +
           std::to_string(s.replies_sent) + " replies";
  }

 private:
  std::unique_ptr<sim::SimHand> twin_;
  std::unique_ptr<drivers::svh::SvhEmulator> emulator_;
};

// --- SMP modules on a Unix socket ------------------------------------------------------------

class ServedSmpUnix final : public ServedDevice {
 public:
  ServedSmpUnix(StandaloneEmulators& host, std::string path, int listen_fd,
                std::uint8_t first_module, std::unique_ptr<sim::SimHand> twin)
      : world_(&host.world()),
        path_(std::move(path)),
        listen_fd_(listen_fd),
        first_module_(first_module),
        twin_(std::move(twin)) {
    struct stat st {};
    if (::stat(path_.c_str(), &st) == 0) {
      dev_ = st.st_dev;
      ino_ = st.st_ino;
    }
  }
  ~ServedSmpUnix() override {
    emulator_.reset();
    ::close(listen_fd_);
    // Remove the socket file only if it is still the one this process bound.
    struct stat st {};
    if (::lstat(path_.c_str(), &st) == 0 && S_ISSOCK(st.st_mode) && st.st_dev == dev_ &&
        st.st_ino == ino_) {
      ::unlink(path_.c_str());
    }
  }
  ServedSmpUnix(const ServedSmpUnix&) = delete;
  ServedSmpUnix& operator=(const ServedSmpUnix&) = delete;

  [[nodiscard]] std::string endpoint() const override { return "smp+unix: " + path_; }
  [[nodiscard]] std::string hostUri() const override {
    return "smp+unix://" + path_ + "?module=" + std::to_string(first_module_);
  }

  void beforeStep(TimeNs t) noexcept override {
    if (emulator_) emulator_->pump(t);  // the host's moves reach the hand before the step
  }

  void afterStep(TimeNs t) noexcept override {
    acceptHost();
    if (emulator_ && hungUp()) emulator_.reset();
    if (emulator_) emulator_->pump(t);
  }

  [[nodiscard]] std::string summary() const override {
    return std::to_string(connections_) + " host connections";
  }

 private:
  bool hungUp() const noexcept {
    pollfd p{connection_fd_, 0, 0};
    return ::poll(&p, 1, 0) > 0 && (p.revents & (POLLHUP | POLLERR | POLLNVAL)) != 0;
  }

  void acceptHost() noexcept {
    const int fd = ::accept4(listen_fd_, nullptr, nullptr, SOCK_NONBLOCK | SOCK_CLOEXEC);
    if (fd < 0) return;  // EAGAIN: nobody new
    try {
      drivers::smp::SmpEmulatorConfig ec;
      ec.pumped = true;
      ec.module_fd = fd;
      ec.first_module = first_module_;
      ec.modules = drivers::smp::kSihChannels;
      ec.referenced_at_start = true;  // the simulated hand homed at configure
      ec.current_limit_A = drivers::smp::kSihChannelSpecs[0].current_limit_A;
      ec.physics = std::make_unique<SimHandModulePhysics>(*twin_, *world_);
      // The newest host wins: the previous connection closes (its driver sees it closed).
      emulator_.reset();
      emulator_ = std::make_unique<drivers::smp::SmpEmulator>(std::move(ec));
      connection_fd_ = fd;
      ++connections_;
    } catch (...) {
      // Out of memory or descriptors: refuse this host (the emulator closed fd if it took it).
      emulator_.reset();
    }
  }

  sim::World* world_;
  std::string path_;
  int listen_fd_;
  std::uint8_t first_module_;
  dev_t dev_{0};
  ino_t ino_{0};
  std::unique_ptr<sim::SimHand> twin_;
  std::unique_ptr<drivers::smp::SmpEmulator> emulator_;  // the host's connection, if any
  int connection_fd_{-1};                                // owned by emulator_
  std::uint64_t connections_{0};
};

// --- the Panda over FCI ------------------------------------------------------------------------

class ServedFci final : public ServedDevice {
 public:
  ServedFci(std::string address, std::unique_ptr<sim::SimArm> twin,
            std::unique_ptr<FciServer> server)
      : address_(std::move(address)), twin_(std::move(twin)), server_(std::move(server)) {}
  ~ServedFci() override { server_.reset(); }  // before the arm it drives
  ServedFci(const ServedFci&) = delete;
  ServedFci& operator=(const ServedFci&) = delete;

  [[nodiscard]] std::string endpoint() const override {
    return "fci: " + address_ + ":" + std::to_string(server_->tcpPort()) + " (UDP port " +
           std::to_string(server_->udpPort()) + ")";
  }
  [[nodiscard]] std::string hostUri() const override { return "fci://" + address_; }
  void beforeStep(TimeNs t) noexcept override { server_->beforeStep(t); }
  void afterStep(TimeNs t) noexcept override { server_->afterStep(t); }
  [[nodiscard]] std::string summary() const override {
    const FciServerStats s = server_->stats();
    return std::to_string(s.connections) + " connections (" +
           std::to_string(s.refused_connections) + " refused, " +
           std::to_string(s.protocol_errors) + " closed for bad input), " +
           std::to_string(s.motions) + " motions, " + std::to_string(s.states_sent) +
           " states sent, " + std::to_string(s.commands_received) + " commands, " +
           std::to_string(s.missed_commands) + " missed, " + std::to_string(s.bad_datagrams) +
           " bad datagrams";
  }

 private:
  std::string address_;
  std::unique_ptr<sim::SimArm> twin_;
  std::unique_ptr<FciServer> server_;
};

/// Binds and listens at `path`; a stale socket there (nobody listening) is removed first.
int listenUnix(const std::string& uri, const std::string& path) {
  sockaddr_un addr{};
  addr.sun_family = AF_UNIX;
  std::memcpy(addr.sun_path, path.data(), path.size());  // length checked by the URI parser
  struct stat st {};
  if (::lstat(path.c_str(), &st) == 0) {
    if (!S_ISSOCK(st.st_mode)) {
      refuse(uri, "path '" + path +
                      "' exists and is not a socket (left alone: remove it or "
                      "choose another path)");
    }
    const int probe = ::socket(AF_UNIX, SOCK_SEQPACKET | SOCK_CLOEXEC, 0);
    const int rc =
        probe < 0 ? -1 : ::connect(probe, reinterpret_cast<const sockaddr*>(&addr), sizeof addr);
    const int err = errno;
    if (probe >= 0) ::close(probe);
    if (rc == 0) refuse(uri, "path '" + path + "': another process listens on that socket");
    if (err != ECONNREFUSED) {
      refuse(uri, "path '" + path + "': a socket that is neither free nor stale (" +
                      std::strerror(err) + "); left alone");
    }
    ::unlink(path.c_str());  // stale: its process is gone
  }
  const int fd = ::socket(AF_UNIX, SOCK_SEQPACKET | SOCK_NONBLOCK | SOCK_CLOEXEC, 0);
  if (fd < 0) throw std::runtime_error(std::string("socket(AF_UNIX): ") + std::strerror(errno));
  if (::bind(fd, reinterpret_cast<const sockaddr*>(&addr), sizeof addr) != 0 ||
      ::listen(fd, 4) != 0) {
    const int err = errno;
    ::close(fd);
    refuse(uri, "path '" + path + "': cannot listen there: " + std::strerror(err));
  }
  return fd;
}

}  // namespace

// --- the serve routines ----------------------------------------------------------------------

std::unique_ptr<ServedDevice> serveRdt(const std::string& uri, StandaloneEmulators& host) {
  // ":0" asks for an ephemeral port, which the URI grammar (ports 1..65535) does not take:
  // check the rest of the URI without it.
  std::string checked = uri;
  bool ephemeral = false;
  if (const std::size_t start = uri.find("://"); start != std::string::npos) {
    const std::size_t end = std::min(uri.find_first_of("/?", start + 3), uri.size());
    if (end - (start + 3) > 2 && uri.compare(end - 2, 2, ":0") == 0) {
      ephemeral = true;
      checked = uri.substr(0, end - 2) + uri.substr(end);
    }
  }
  const drivers::rdt::UriParse parsed = drivers::rdt::parseUri(checked);
  if (!parsed.ok) refuse(uri, parsed.error);
  const drivers::rdt::Endpoint& ep = parsed.endpoint;
  in_addr address{};
  if (::inet_pton(AF_INET, ep.host.c_str(), &address) != 1 ||
      (ntohl(address.s_addr) >> 24) != 127) {
    refuse(uri, "host '" + ep.host +
                    "' is not an IPv4 loopback address (hil emulate serves 127.0.0.0/8 only: "
                    "this bench never sends off loopback; e.g. 127.0.0.1)");
  }
  // As --emulate takes them (registry.cpp, makeRdtEmulated): the URI's rate and filter are the
  // simulated sensor's, and the emulator passes its samples through.
  sim::SimFtSensorConfig twin_cfg;
  twin_cfg.arm_base_link = host.armBaseLink();
  twin_cfg.bias = host.options().ft_bias;
  twin_cfg.force_noise_std = host.options().ft_force_noise;
  twin_cfg.torque_noise_std = host.options().ft_torque_noise;
  twin_cfg.seed = host.nextSeed();
  if (ep.rate_hz) twin_cfg.period = controllers::kNsPerSecond / *ep.rate_hz;
  if (ep.filter) {
    const double fc = drivers::rdt::cutoffHz(*ep.filter);
    twin_cfg.cutoff_hz = fc > 0.0 ? fc : 1e12;  // "none": no low-pass
  }
  auto twin = std::make_unique<sim::SimFtSensor>(host.world(), uri, twin_cfg);
  start(*twin);
  drivers::rdt::RdtEmulatorConfig ec;
  ec.pumped = true;
  ec.loopback_address = ntohl(address.s_addr);
  ec.port = ephemeral ? 0 : ep.port;
  ec.scaling = ep.scaling;
  ec.rate_hz = static_cast<std::uint32_t>(controllers::kNsPerSecond / twin_cfg.period);
  ec.source_filters = true;
  ec.sample_source = SimFtSampleSource(*twin, host.world());
  auto emulator = std::make_unique<drivers::rdt::RdtEmulator>(std::move(ec));
  return std::make_unique<ServedRdt>(drivers::uriScheme(uri), ep.host, std::move(twin),
                                     std::move(emulator));
}

std::unique_ptr<ServedDevice> serveFci(const std::string& uri, StandaloneEmulators& host) {
  const drivers::fci::FciUriParse parsed = drivers::fci::parseFciUri(uri);
  if (!parsed.ok) refuse(uri, parsed.error);
  if (const drivers::DeviceUriParse u = drivers::parseDeviceUri(uri);
      u.ok && !u.uri.query.empty()) {
    refuse(uri, "query: its keys are the driver's (libfranka's side); write fci://ADDRESS alone");
  }
  const std::string& host_name = parsed.endpoint.host;
  in_addr address{};
  if (::inet_pton(AF_INET, host_name.c_str(), &address) != 1 ||
      (ntohl(address.s_addr) >> 24) != 127) {
    refuse(uri, "host '" + host_name +
                    "' is not an IPv4 loopback address (hil emulate serves 127.0.0.0/8 only; "
                    "libfranka always connects to TCP port 1337, so give each arm its own "
                    "address, e.g. 127.0.0.2)");
  }
  for (const auto& d : host.devices()) {
    if (dynamic_cast<const ServedFci*>(d.get()) != nullptr &&
        d->armBaseLink() == host.armBaseLink()) {
      refuse(uri, "the arm is already served over FCI (one fci:// per arm)");
    }
  }
  sim::SimArmConfig twin_cfg;
  twin_cfg.base_link = host.armBaseLink();
  auto twin = std::make_unique<sim::SimArm>(host.world(), uri, twin_cfg);
  start(*twin);
  FciServerConfig sc;
  sc.address = ntohl(address.s_addr);
  auto server = std::make_unique<FciServer>(host.world(), *twin, sc);
  return std::make_unique<ServedFci>(host_name, std::move(twin), std::move(server));
}

std::unique_ptr<ServedDevice> serveSvhPty(const std::string& uri, StandaloneEmulators& host) {
  const drivers::DeviceUriParse parsed = drivers::parseDeviceUri(uri);
  if (!parsed.ok) refuse(uri, parsed.error);
  const drivers::DeviceUri& u = parsed.uri;
  if (!u.host.empty() || u.port || !u.path.empty() || !u.query.empty()) {
    refuse(uri, std::string(!u.path.empty() ? "path '" + u.path + "'" : "authority or query") +
                    ": write svh:// alone: the emulator creates a pseudo-terminal and prints "
                    "its path, which `hil bench svh://PATH` then opens");
  }
  sim::SimHandConfig twin_cfg;
  twin_cfg.kind = sim::SimHandConfig::Kind::kSvh;
  twin_cfg.arm_base_link = host.armBaseLink();
  twin_cfg.seed = host.nextSeed();
  auto twin = std::make_unique<sim::SimHand>(host.world(), uri, twin_cfg);
  start(*twin);
  drivers::svh::SvhEmulatorConfig ec;
  ec.pumped = true;
  ec.physics = std::make_unique<SimHandChannelPhysics>(*twin, host.world());
  auto emulator = std::make_unique<drivers::svh::SvhEmulator>(std::move(ec));
  return std::make_unique<ServedSvh>(std::move(twin), std::move(emulator));
}

std::unique_ptr<ServedDevice> serveSmpUnix(const std::string& uri, StandaloneEmulators& host) {
  // module= is the driver's to say; the emulator defaults to the bench's SIH (modules 12..16).
  std::string with_module = uri;
  if (const drivers::DeviceUriParse p = drivers::parseDeviceUri(uri);
      p.ok && !p.uri.find("module")) {
    with_module += (p.uri.query.empty() ? "?" : "&") + std::string("module=12");
  }
  const drivers::smp::HandUriParse parsed =
      drivers::smp::parseHandUri(with_module, drivers::smp::kSihChannels);
  if (!parsed.ok) refuse(uri, parsed.error);
  if (parsed.uri.transport != drivers::smp::HandUri::Transport::kUnix) {
    refuse(uri, "scheme: hil emulate serves SMP modules on a Unix socket (smp+unix://PATH)");
  }
  const int fd = listenUnix(uri, parsed.uri.socket_path);
  sim::SimHandConfig twin_cfg;
  twin_cfg.kind = sim::SimHandConfig::Kind::kSih;
  twin_cfg.arm_base_link = host.armBaseLink();
  twin_cfg.seed = host.nextSeed();
  std::unique_ptr<sim::SimHand> twin;
  try {
    twin = std::make_unique<sim::SimHand>(host.world(), uri, twin_cfg);
    start(*twin);
  } catch (...) {
    ::close(fd);
    ::unlink(parsed.uri.socket_path.c_str());
    throw;
  }
  return std::make_unique<ServedSmpUnix>(host, parsed.uri.socket_path, fd, parsed.uri.first_module,
                                         std::move(twin));
}

// --- the host --------------------------------------------------------------------------------

StandaloneEmulators::StandaloneEmulators(StandaloneOptions options) : options_(std::move(options)) {
  try {
    sim::WorldDescription d;
    if (!options_.world_file.empty()) {
      d = sim::loadWorldFile(options_.world_file);
    } else {
      d.source = options_.urdf_path;
      sim::AssemblyDescription a;
      a.urdf_path = options_.urdf_path;
      d.assemblies.push_back(a);
    }
    if (!options_.station.empty()) {
      if (options_.world_file.empty()) {
        throw DeviceError("--station " + options_.station + ": needs a world file (--world)");
      }
      if (options_.station != "avatar" && options_.station != "operator") {
        throw DeviceError("--station '" + options_.station + "': a station is avatar or operator");
      }
      d = sim::stationWorld(
          d, options_.station == "avatar" ? sim::Station::kAvatar : sim::Station::kOperator);
    }
    world_ = std::make_unique<sim::World>(d);
    if (world_->armCount() == 0) {
      throw DeviceError((options_.world_file.empty() ? options_.urdf_path : options_.world_file) +
                        ": no arm (*panda_link0) to mount the devices on");
    }
    sim::ArmId arm{0};
    if (!options_.arm_base_link.empty()) arm = world_->arm(options_.arm_base_link);
    const sim::ArmInfo& info = world_->armInfo(arm);
    arm_base_link_ = info.scope + info.base_link;
  } catch (const sim::WorldError& e) {
    throw DeviceError(e.what());
  }
  // Every arm holds its start posture on its brakes, as an idle SimArm does.
  for (int i = 0; i < world_->armCount(); ++i) {
    const sim::ArmId a{i};
    world_->setArmBrakes(a, 2.0 * world_->armInfo(a).tau_max);
  }
}

StandaloneEmulators::~StandaloneEmulators() {
  // Emulators and twins go before the world they live in.
  devices_.clear();
}

void StandaloneEmulators::serve(const std::string& uri) {
  const DeviceEntry* entry = findDeviceForUri(uri);
  std::string servable;
  for (const DeviceEntry& e : deviceRegistry()) {
    if (e.serve) servable += (servable.empty() ? "" : ", ") + std::string(e.scheme) + "://";
  }
  if (!entry) {
    const std::string scheme = drivers::uriScheme(uri);
    refuse(uri, (scheme.empty() ? std::string("not a device URI (scheme://...)")
                                : "scheme '" + scheme + "' is not a device's") +
                    " (hil emulate serves " + servable + ")");
  }
  if (!entry->serve) {
    refuse(uri, "scheme '" + std::string(entry->scheme) +
                    "': no standalone emulator for it (hil emulate serves " + servable + ")");
  }
  try {
    devices_.push_back(entry->serve(uri, *this));
    devices_.back()->setArmBaseLink(arm_base_link_);
  } catch (const DeviceError&) {
    throw;
  } catch (const std::exception& e) {
    refuse(uri, e.what());
  }
}

void StandaloneEmulators::serve(const std::string& uri, const std::string& arm_base_link) {
  try {
    (void)world_->arm(arm_base_link);  // throws naming the link when there is no such arm
  } catch (const sim::WorldError& e) {
    refuse(uri, e.what());
  }
  const std::string before = arm_base_link_;
  arm_base_link_ = arm_base_link;
  try {
    serve(uri);
  } catch (...) {
    arm_base_link_ = before;
    throw;
  }
  arm_base_link_ = before;
}

std::string serveStation(StandaloneEmulators& host, const std::string& smp_socket_path) {
  const std::string& station = host.options().station;
  if (station != "avatar") {
    throw DeviceError("--station '" + station +
                      "': only the avatar station's hardware is served (its arms over FCI, "
                      "wrist sensors over RDT, hands over SVH and SMP)");
  }
  struct Side {
    const char* name;
    const char* address;
  };
  constexpr Side kSides[] = {{"right", "127.0.0.2"}, {"left", "127.0.0.3"}};
  std::string arms, ft;
  std::string hands_right, hands_left;
  for (const Side& side : kSides) {
    const std::string arm = station + "/" + side.name + "_panda_link0";
    host.serve(std::string("fci://") + side.address, arm);
    arms += std::string(arms.empty() ? "" : ", ") + side.name + ": \"" +
            host.devices().back()->hostUri() + "\"";
    host.serve(
        std::string("hexe://") + side.address + ":" + std::to_string(drivers::rdt::kDefaultPort),
        arm);
    ft += std::string(ft.empty() ? "" : ", ") + side.name + ": \"" +
          host.devices().back()->hostUri() + "\"";
  }
  host.serve("svh://", station + "/right_panda_link0");
  hands_right = host.devices().back()->hostUri();
  host.serve("smp+unix://" + smp_socket_path + "?module=12", station + "/left_panda_link0");
  hands_left = host.devices().back()->hostUri();
  return "stations: {" + station + ": {arms: {" + arms + "}, ft: {" + ft + "}, hands: {right: \"" +
         hands_right + "\", left: \"" + hands_left + "\"}}}";
}

void StandaloneEmulators::step() noexcept {
  const TimeNs t_next = world_->time() + sim::kStepNs;
  for (const auto& d : devices_) d->beforeStep(world_->time());
  world_->step();
  for (const auto& d : devices_) d->afterStep(t_next);
}

}  // namespace hil::devices
