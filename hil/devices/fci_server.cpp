#include "hil/devices/fci_server.hpp"

#include <arpa/inet.h>
#include <netinet/in.h>
#include <netinet/tcp.h>
#include <sys/socket.h>
#include <unistd.h>

#include <algorithm>
#include <atomic>
#include <bitset>
#include <cerrno>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <iterator>
#include <optional>
#include <stdexcept>
#include <string>
#include <vector>

#include <Eigen/Cholesky>

#include "controllers/urdf_to_kdl.hpp"
#include "drivers/byte_io.hpp"
#include "drivers/monotonic_clock.hpp"

namespace hil::devices {

namespace {

using controllers::ArmError;
using controllers::Isometry3d;
using controllers::Jacobian;
using controllers::Matrix7d;
using controllers::RobotMode;
using controllers::Vector7d;
using Eigen::Vector3d;

constexpr double kDt = 0.001;  // one cycle [s]
// The Panda's joint limits (libfranka.md 5): what FCI's motion-generator checks hold a
// commanded trajectory to.
constexpr std::array<double, 7> kDqMax{2.175, 2.175, 2.175, 2.175, 2.61, 2.61, 2.61};  // rad/s
constexpr std::array<double, 7> kDdqMax{15, 7.5, 10, 12.5, 15, 20, 20};                // rad/s^2
constexpr std::array<double, 7> kDddqMax{7500, 3750, 5000, 6250, 7500, 10000, 10000};  // rad/s^3
// libfranka's limiter brings a command to the limit minus an epsilon; rounding in the backward
// differences must not turn that into a violation.
constexpr double kLimitTolerance = 1e-6;  // relative
constexpr int kMaxMissedCommands = 20;    // in a row: communication_constraints_violation
// A state published less than this before the next step could not have been answered: the
// world loop was catching up after being late (the robot never is). Such a cycle reuses the
// last command like a missed one but is not counted against the client.
constexpr TimeNs kAnswerWindowNs = 500'000;
// The internal controller's torque may change by less than FCI's 1000 Nm/s (the SimArm checks
// every torque it is given against that, as FCI checks the external controller's): the motors'
// own rate.
constexpr double kInternalTorqueStep = 1.0 - 1e-6;  // [Nm per cycle]
// Desk's defaults (libfranka.md 4: the example values, which are the robot's defaults).
constexpr std::array<double, 7> kDefaultKTheta{3000, 3000, 3000, 2500, 2500, 2000, 2000};
constexpr std::array<double, 6> kDefaultKx{3000, 3000, 3000, 300, 300, 300};
constexpr double kNullspaceDamping = 1.0;  // [Nm s/rad] the Cartesian controller's joint damping

// Move statuses (research_interface::robot::Move::Status).
constexpr std::uint8_t kMoveSuccess = 0, kMoveStarted = 1, kMovePreempted = 2, kMoveNotPossible = 3,
                       kMoveInvalidArgument = 5, kMoveReflexAborted = 6, kMoveEmergencyAborted = 7,
                       kMoveAborted = 9;
// Getter/setter statuses.
constexpr std::uint8_t kOk = 0, kNotPossible = 1, kInvalidArgument = 2;

using fci::Command;

Isometry3d toIsometry(const fci::Pose& p) {
  Isometry3d x;
  x.matrix() = Eigen::Map<const Eigen::Matrix4d>(p.data());
  return x;
}

fci::Pose toPose(const Isometry3d& x) {
  fci::Pose p{};
  Eigen::Map<Eigen::Matrix4d>(p.data()) = x.matrix();
  return p;
}

bool finite(std::span<const double> v) {
  return std::all_of(v.begin(), v.end(), [](double d) { return std::isfinite(d); });
}

/// A homogeneous transform (column-major): bottom row 0 0 0 1, rotation orthonormal, det +1.
bool homogeneous(const fci::Pose& p) {
  if (!finite(p)) return false;
  if (p[3] != 0.0 || p[7] != 0.0 || p[11] != 0.0 || p[15] != 1.0) return false;
  const Eigen::Matrix3d R = toIsometry(p).linear();
  return (R.transpose() * R - Eigen::Matrix3d::Identity()).cwiseAbs().maxCoeff() < 1e-6 &&
         std::abs(R.determinant() - 1.0) < 1e-6;
}

bool thresholdsValid(std::span<const double> lower, std::span<const double> upper) {
  for (std::size_t i = 0; i < lower.size(); ++i) {
    if (!std::isfinite(lower[i]) || !std::isfinite(upper[i]) || lower[i] < 0.0 ||
        upper[i] < lower[i]) {
      return false;
    }
  }
  return true;
}

void closeFd(int& fd) noexcept {
  if (fd >= 0) ::close(fd);
  fd = -1;
}

int boundSocket(int type, std::uint32_t address, std::uint16_t port) {
  const int fd = ::socket(AF_INET, type | SOCK_NONBLOCK | SOCK_CLOEXEC, 0);
  if (fd < 0)
    throw std::runtime_error(std::string("FCI server: socket(): ") + std::strerror(errno));
  const int one = 1;
  (void)::setsockopt(fd, SOL_SOCKET, SO_REUSEADDR, &one, sizeof one);
  sockaddr_in a{};
  a.sin_family = AF_INET;
  a.sin_addr.s_addr = htonl(address);
  a.sin_port = htons(port);
  if (::bind(fd, reinterpret_cast<const sockaddr*>(&a), sizeof a) != 0) {
    const int err = errno;
    ::close(fd);
    char text[INET_ADDRSTRLEN] = "?";
    ::inet_ntop(AF_INET, &a.sin_addr, text, sizeof text);
    throw std::runtime_error(std::string("FCI server: cannot bind ") +
                             (type == SOCK_STREAM ? "TCP " : "UDP ") + text + ":" +
                             std::to_string(port) + ": " + std::strerror(err));
  }
  return fd;
}

/// Where the model library is when FciServerConfig names none: next to the running executable
/// (an installed hil, and the build tree's, beside which the build puts it), else where the
/// build made it (the tests' executables, elsewhere in the build tree).
std::string defaultModelLibraryPath() {
  std::error_code ec;
  const std::filesystem::path exe = std::filesystem::read_symlink("/proc/self/exe", ec);
  if (!ec) {
    const std::filesystem::path beside = exe.parent_path() / HIL_MODEL_LIBRARY_NAME;
    if (std::filesystem::exists(beside, ec)) return beside.string();
  }
  return HIL_MODEL_LIBRARY_BUILD_PATH;
}

/// The file's bytes, or the reason there are none in `error`.
std::vector<std::uint8_t> readModelLibrary(const std::string& path, std::string& error) {
  std::ifstream in(path, std::ios::binary);
  if (!in) {
    error = "cannot open it (" + std::string(std::strerror(errno)) + ")";
    return {};
  }
  std::vector<std::uint8_t> bytes((std::istreambuf_iterator<char>(in)),
                                  std::istreambuf_iterator<char>());
  if (in.bad()) {
    error = "cannot read it";
    return {};
  }
  // libfranka writes what it gets to a file and dlopen()s it: serve nothing that is not one.
  static constexpr std::array<std::uint8_t, 4> kElfMagic{0x7F, 'E', 'L', 'F'};
  if (bytes.size() < kElfMagic.size() ||
      !std::equal(kElfMagic.begin(), kElfMagic.end(), bytes.begin())) {
    error = "not a shared library (no ELF header)";
    return {};
  }
  return bytes;
}

std::uint16_t localPort(int fd) {
  sockaddr_in a{};
  socklen_t len = sizeof a;
  ::getsockname(fd, reinterpret_cast<sockaddr*>(&a), &len);
  return ntohs(a.sin_port);
}

}  // namespace

class FciServer::Impl {
 public:
  Impl(sim::World& world, sim::SimArm& arm, const FciServerConfig& config)
      : world_(world), arm_(arm), config_(config), model_(arm.model()), data_(model_->makeData()) {
    if ((config.address >> 24) != 127) {
      throw std::invalid_argument(
          "FCI server: the address is not an IPv4 loopback address (127.0.0.0/8 only)");
    }
    flange_ = model_->tipFrame();
    K_theta_ = kDefaultKTheta;
    K_x_ = kDefaultKx;
    controllers::ArmState s;
    (void)arm_.read(world_.time(), s);
    last_ = s;
    Vector7d q = Eigen::Map<const Vector7d>(s.q.data());
    // EE as the world mounts it (the URDF's hand frame) is Desk's nominal end effector NE.
    F_T_NE_ = model_->pose(data_, q, flange_).inverse() * toIsometry(s.O_T_EE);
    initialLoad();
    loadModelLibrary(config.model_library_path);
    listen_fd_ = boundSocket(SOCK_STREAM, config.address, config.tcp_port);
    if (::listen(listen_fd_, 4) != 0) {
      const int err = errno;
      closeFd(listen_fd_);
      throw std::runtime_error(std::string("FCI server: listen(): ") + std::strerror(err));
    }
    try {
      udp_fd_ = boundSocket(SOCK_DGRAM, config.address, 0);
    } catch (...) {
      closeFd(listen_fd_);
      throw;
    }
  }

  ~Impl() {
    if (in_motion_) finishOnArm();
    closeFd(client_fd_);
    closeFd(listen_fd_);
    closeFd(udp_fd_);
  }

  int listenFd() const { return listen_fd_; }
  int udpFd() const { return udp_fd_; }

  void beforeStep(TimeNs t) noexcept {
    serviceTcp();
    drainUdp();
    if (in_motion_) motionStep(t);
    publishFlags();
  }

  void afterStep(TimeNs t) noexcept {
    // Responses wait until this step's state is out: a client that reads a response (the end
    // of a motion, a recovery done) finds the state that shows it already queued.
    defer_flush_ = true;
    (void)arm_.read(t, last_);
    if (in_motion_ && last_.robot_mode != RobotMode::kMove) endMotion();
    if (aer_pending_ && last_.robot_mode != RobotMode::kAutomaticErrorRecovery) {
      aer_pending_ = false;
      respondStatus(Command::kAutomaticErrorRecovery, aer_id_,
                    last_.robot_mode == RobotMode::kIdle ? 0 : 5);  // 5: aborted
    }
    if (connected_) sendState(t);
    defer_flush_ = false;
    flushOut();
    publishFlags();
  }

  FciServerStats stats() const noexcept {
    FciServerStats s;
    s.connections = c_.connections.load(std::memory_order_relaxed);
    s.refused_connections = c_.refused.load(std::memory_order_relaxed);
    s.protocol_errors = c_.protocol_errors.load(std::memory_order_relaxed);
    s.requests = c_.requests.load(std::memory_order_relaxed);
    s.states_sent = c_.states_sent.load(std::memory_order_relaxed);
    s.commands_received = c_.commands_received.load(std::memory_order_relaxed);
    s.bad_datagrams = c_.bad_datagrams.load(std::memory_order_relaxed);
    s.foreign_datagrams = c_.foreign_datagrams.load(std::memory_order_relaxed);
    s.stale_commands = c_.stale_commands.load(std::memory_order_relaxed);
    s.missed_commands = c_.missed_commands.load(std::memory_order_relaxed);
    s.motions = c_.motions.load(std::memory_order_relaxed);
    s.model_libraries_sent = c_.model_sent.load(std::memory_order_relaxed);
    s.model_library_errors = c_.model_errors.load(std::memory_order_relaxed);
    s.connected = c_.connected.load(std::memory_order_relaxed);
    s.in_motion = c_.in_motion.load(std::memory_order_relaxed);
    return s;
  }

 private:
  struct Counters {
    std::atomic<std::uint64_t> connections{0}, refused{0}, protocol_errors{0}, requests{0},
        states_sent{0}, commands_received{0}, bad_datagrams{0}, foreign_datagrams{0},
        stale_commands{0}, missed_commands{0}, motions{0}, model_sent{0}, model_errors{0};
    std::atomic<bool> connected{false}, in_motion{false};
  };
  static void bump(std::atomic<std::uint64_t>& c) noexcept {
    c.store(c.load(std::memory_order_relaxed) + 1, std::memory_order_relaxed);
  }
  void publishFlags() noexcept {
    c_.connected.store(connected_, std::memory_order_relaxed);
    c_.in_motion.store(in_motion_, std::memory_order_relaxed);
  }

  // --- the load Desk reports: what the URDF mounts beyond the flange ---------------------------

  void initialLoad() {
    // As the SimArm's model folds it in (sim_arm.cpp, applyLoad): the bodies beyond the flange,
    // in F. Handing the same load to the SimArm now makes its later setLoad() calls cheap (it
    // parses the URDF only on the first) and changes nothing.
    const sim::ArmInfo& info = world_.armInfo(arm_.armId());
    const urdf::ModelInterfaceSharedPtr urdf = controllers::parseUrdfFile(info.urdf_path);
    const urdf::LinkConstSharedPtr flange = urdf->getLink(info.flange_link);
    KDL::RigidBodyInertia beyond = KDL::RigidBodyInertia::Zero();
    for (const urdf::JointSharedPtr& j : flange->child_joints) {
      beyond = beyond + controllers::toKdlFrame(j->parent_to_joint_origin_transform) *
                            controllers::subtreeInertia(*urdf->getLink(j->child_link_name));
    }
    const double m = beyond.getMass();
    const Vector3d c(beyond.getCOG().x(), beyond.getCOG().y(), beyond.getCOG().z());
    // KDL keeps the rotational inertia about F's origin; FCI's I_load is about the centre of
    // mass: I_c = I_o - m (|c|^2 E - c c^T).
    const KDL::RotationalInertia I_o = beyond.getRotationalInertia();
    Eigen::Matrix3d I;
    for (int r = 0; r < 3; ++r) {
      for (int k = 0; k < 3; ++k) I(r, k) = I_o.data[static_cast<std::size_t>(3 * r + k)];
    }
    I -= m * (c.squaredNorm() * Eigen::Matrix3d::Identity() - c * c.transpose());
    load_.mass = m;
    for (int i = 0; i < 3; ++i) load_.F_x_Cload[static_cast<std::size_t>(i)] = c[i];
    Eigen::Map<Eigen::Matrix3d>(load_.I_load.data()) = I;  // column-major
    arm_.setLoad(load_);
  }

  // --- the model library -------------------------------------------------------------------------

  void loadModelLibrary(const std::string& configured) {
    model_info_.path = configured.empty() ? defaultModelLibraryPath() : configured;
    model_library_ = readModelLibrary(model_info_.path, model_info_.error);
    model_info_.bytes = model_library_.size();
    if (model_library_.empty()) {
      const std::uint32_t a = config_.address;
      std::fprintf(stderr,
                   "FCI server %u.%u.%u.%u: no model library to serve: %s: %s; LoadModelLibrary "
                   "will answer status 1 (error), so franka::Model cannot be loaded\n",
                   a >> 24, (a >> 16) & 0xFFu, (a >> 8) & 0xFFu, a & 0xFFu,
                   model_info_.path.c_str(), model_info_.error.c_str());
    }
  }

 public:
  const FciModelLibrary& modelLibrary() const noexcept { return model_info_; }

 private:
  /// LoadModelLibrary: the library for x64 Linux (libfranka's own build), status 1 otherwise.
  void answerModelLibrary(std::uint32_t id, const fci::LoadModelLibraryRequest& r) noexcept {
    constexpr std::uint8_t kX64 = 0, kLinux = 0, kSuccess = 0, kError = 1;
    if (r.architecture != kX64 || r.system != kLinux || model_library_.empty()) {
      bump(c_.model_errors);
      respondStatus(Command::kLoadModelLibrary, id, kError);
      return;
    }
    if (client_fd_ < 0) return;
    if (libraries_queued_ == library_at_.size()) {  // asked again and again, never reading
      closeClient();
      return;
    }
    const std::uint8_t status = kSuccess;
    const std::size_t n = fci::encodeResponse(
        Command::kLoadModelLibrary, id, std::span<const std::uint8_t>(&status, 1),
        std::span<std::uint8_t>(out_.data() + out_len_, out_.size() - out_len_),
        model_library_.size());
    if (n == 0) {
      closeClient();
      return;
    }
    out_len_ += n;
    library_at_[libraries_queued_++] = out_len_;  // the file follows the status byte
    bump(c_.model_sent);
    if (!defer_flush_) flushOut();
  }

  // --- TCP ---------------------------------------------------------------------------------------

  void serviceTcp() noexcept {
    readClient();  // first, so a client that has just hung up makes room for the next
    acceptClients();
    readClient();
  }

  void acceptClients() noexcept {
    for (;;) {
      sockaddr_in peer{};
      socklen_t len = sizeof peer;
      const int fd = ::accept4(listen_fd_, reinterpret_cast<sockaddr*>(&peer), &len,
                               SOCK_NONBLOCK | SOCK_CLOEXEC);
      if (fd < 0) break;
      if (client_fd_ >= 0) {
        ::close(fd);  // one client at a time
        bump(c_.refused);
        continue;
      }
      const int one = 1;
      (void)::setsockopt(fd, IPPROTO_TCP, TCP_NODELAY, &one, sizeof one);
      // A client that vanished without closing (a pulled cable) must not hold the robot:
      // keepalive probes after 1 s idle, every 1 s, 3 unanswered close it (libfranka's own
      // settings for its side).
      const int idle_s = 1, interval_s = 1, probes = 3;
      (void)::setsockopt(fd, SOL_SOCKET, SO_KEEPALIVE, &one, sizeof one);
      (void)::setsockopt(fd, IPPROTO_TCP, TCP_KEEPIDLE, &idle_s, sizeof idle_s);
      (void)::setsockopt(fd, IPPROTO_TCP, TCP_KEEPINTVL, &interval_s, sizeof interval_s);
      (void)::setsockopt(fd, IPPROTO_TCP, TCP_KEEPCNT, &probes, sizeof probes);
      client_fd_ = fd;
      peer_ = peer;
      accepted_at_ = drivers::monotonicNs();
      in_len_ = 0;
      out_len_ = 0;
      libraries_queued_ = 0;
      library_sent_ = 0;
      partial_since_ = 0;
      close_after_flush_ = false;
      bump(c_.connections);
    }
  }

  void readClient() noexcept {
    if (client_fd_ < 0) return;
    if (in_len_ < in_.size()) {
      const ssize_t n = ::recv(client_fd_, in_.data() + in_len_, in_.size() - in_len_, 0);
      if (n == 0) {
        if (in_len_ > 0) bump(c_.protocol_errors);  // a short header or a truncated payload
        closeClient();
        return;
      }
      if (n < 0 && errno != EAGAIN && errno != EWOULDBLOCK && errno != EINTR) {
        closeClient();
        return;
      }
      if (n > 0) in_len_ += static_cast<std::size_t>(n);
    }
    while (client_fd_ >= 0 && !close_after_flush_) {
      const fci::Framing f = fci::frameRequest(std::span<const std::uint8_t>(in_.data(), in_len_));
      if (f.kind == fci::Framing::Kind::kBad) {
        protocolError();
        return;
      }
      if (f.kind == fci::Framing::Kind::kIncomplete) break;
      const fci::Header& h = f.header;
      bump(c_.requests);
      handle(h, std::span<const std::uint8_t>(in_.data() + fci::kHeaderSize,
                                              h.size - fci::kHeaderSize));
      if (client_fd_ < 0) return;
      std::memmove(in_.data(), in_.data() + h.size, in_len_ - h.size);
      in_len_ -= h.size;
      partial_since_ = 0;
    }
    if (client_fd_ >= 0 && !connected_ && !close_after_flush_ &&
        drivers::monotonicNs() - accepted_at_ > config_.partial_timeout_ns) {
      protocolError();  // no Connect in time: a client that says nothing holds no robot
      return;
    }
    if (client_fd_ >= 0 && in_len_ > 0) {
      const TimeNs now = drivers::monotonicNs();
      if (partial_since_ == 0) partial_since_ = now;
      if (now - partial_since_ > config_.partial_timeout_ns) protocolError();
    }
  }

  void protocolError() noexcept {
    bump(c_.protocol_errors);
    closeClient();
  }

  void closeClient() noexcept {
    if (in_motion_) {
      finishOnArm();
      in_motion_ = false;
    }
    aer_pending_ = false;
    connected_ = false;
    closeFd(client_fd_);
    in_len_ = 0;
    out_len_ = 0;
    libraries_queued_ = 0;
    library_sent_ = 0;
    close_after_flush_ = false;
  }

  void respond(Command command, std::uint32_t id, std::span<const std::uint8_t> payload) noexcept {
    if (client_fd_ < 0) return;
    const std::size_t n = fci::encodeResponse(
        command, id, payload,
        std::span<std::uint8_t>(out_.data() + out_len_, out_.size() - out_len_));
    if (n == 0) {  // the client does not read its responses: give up on it
      closeClient();
      return;
    }
    out_len_ += n;
    if (!defer_flush_) flushOut();
  }

  void respondStatus(Command command, std::uint32_t id, std::uint8_t status) noexcept {
    respond(command, id, std::span<const std::uint8_t>(&status, 1));
  }

  /// Sends what the socket takes: out_'s bytes up to the next place a model library goes
  /// (library_at_), then the library from model_library_, then on.
  void flushOut() noexcept {
    if (client_fd_ < 0) return;
    while (out_len_ > 0 || libraries_queued_ > 0) {
      const std::size_t upto = libraries_queued_ > 0 ? library_at_[0] : out_len_;
      const bool library = upto == 0;
      const std::uint8_t* from = library ? model_library_.data() + library_sent_ : out_.data();
      const std::size_t len = library ? model_library_.size() - library_sent_ : upto;
      const ssize_t n = ::send(client_fd_, from, len, MSG_DONTWAIT | MSG_NOSIGNAL);
      if (n <= 0) {
        if (n < 0 && (errno == EAGAIN || errno == EWOULDBLOCK || errno == EINTR)) return;
        closeClient();
        return;
      }
      const auto sent = static_cast<std::size_t>(n);
      if (library) {
        library_sent_ += sent;
        if (library_sent_ == model_library_.size()) {
          library_sent_ = 0;
          --libraries_queued_;
          for (std::size_t i = 0; i < libraries_queued_; ++i) library_at_[i] = library_at_[i + 1];
        }
        continue;
      }
      std::memmove(out_.data(), out_.data() + sent, out_len_ - sent);
      out_len_ -= sent;
      for (std::size_t i = 0; i < libraries_queued_; ++i) library_at_[i] -= sent;
    }
    if (close_after_flush_) closeClient();
  }

  bool setterAllowed(Command command, std::uint32_t id) noexcept {
    if (in_motion_) {
      respondStatus(command, id, kNotPossible);
      return false;
    }
    return true;
  }

  void handle(const fci::Header& h, fci::Payload p) noexcept {
    const auto command = static_cast<Command>(h.command);
    if (!connected_ && command != Command::kConnect) {
      protocolError();  // nothing before Connect
      return;
    }
    switch (command) {
      case Command::kConnect: {
        const fci::ConnectRequest r = fci::decodeConnect(p);
        std::array<std::uint8_t, 3> out{};
        drivers::ByteWriter w(out);
        if (r.version != fci::kVersion) {
          w.u8(1);  // incompatible library version
          w.u16(fci::kVersion);
          respond(command, h.command_id, out);
          close_after_flush_ = true;
          flushOut();
          return;
        }
        if (r.udp_port == 0) {
          protocolError();
          return;
        }
        dest_ = peer_;
        dest_.sin_port = htons(r.udp_port);
        connected_ = true;
        w.u8(0);
        w.u16(fci::kVersion);
        respond(command, h.command_id, out);
        return;
      }
      case Command::kMove: startMotion(h.command_id, fci::decodeMove(p)); return;
      case Command::kStopMove:
        if (in_motion_) {
          stop_requested_ = true;
          stop_id_ = h.command_id;  // answered when the motion has ended
        } else {
          respondStatus(command, h.command_id,
                        last_.robot_mode == RobotMode::kUserStopped ? 2 : kOk);
        }
        return;
      case Command::kGetCartesianLimit: {
        // No virtual walls are configured on the simulated robot: an inactive limit.
        std::array<std::uint8_t, 154> out{};
        drivers::ByteWriter w(out);
        w.u8(kOk);
        for (int i = 0; i < 3; ++i) w.f64(0.0);
        for (const double v : fci::kIdentity) w.f64(v);
        w.u8(0);
        respond(command, h.command_id, out);
        return;
      }
      case Command::kSetCollisionBehavior: {
        if (!setterAllowed(command, h.command_id)) return;
        const fci::CollisionBehaviorRequest r = fci::decodeCollisionBehavior(p);
        if (!thresholdsValid(r.lower_torque_acceleration, r.upper_torque_acceleration) ||
            !thresholdsValid(r.lower_torque_nominal, r.upper_torque_nominal) ||
            !thresholdsValid(r.lower_force_acceleration, r.upper_force_acceleration) ||
            !thresholdsValid(r.lower_force_nominal, r.upper_force_nominal)) {
          respondStatus(command, h.command_id, kInvalidArgument);
          return;
        }
        // The SimArm keeps one set: the nominal one (the robot uses the acceleration set only
        // while it accelerates).
        controllers::CollisionThresholds t;
        t.lower_torque = r.lower_torque_nominal;
        t.upper_torque = r.upper_torque_nominal;
        t.lower_force = r.lower_force_nominal;
        t.upper_force = r.upper_force_nominal;
        std::uint8_t status = kOk;
        try {
          arm_.setCollisionBehavior(t);
        } catch (...) {
          status = kInvalidArgument;
        }
        respondStatus(command, h.command_id, status);
        return;
      }
      case Command::kSetJointImpedance: {
        if (!setterAllowed(command, h.command_id)) return;
        std::array<double, 7> K{};
        fci::decodeDoubles(p, K);
        const bool ok =
            std::all_of(K.begin(), K.end(), [](double k) { return k >= 0.0 && k <= 14250.0; });
        if (ok) K_theta_ = K;
        respondStatus(command, h.command_id, ok ? kOk : kInvalidArgument);
        return;
      }
      case Command::kSetCartesianImpedance: {
        if (!setterAllowed(command, h.command_id)) return;
        std::array<double, 6> K{};
        fci::decodeDoubles(p, K);
        bool ok = true;
        for (std::size_t i = 0; i < 6; ++i) {
          const double lo = i < 3 ? 10.0 : 1.0, hi = i < 3 ? 3000.0 : 300.0;
          ok = ok && K[i] >= lo && K[i] <= hi;
        }
        if (ok) K_x_ = K;
        respondStatus(command, h.command_id, ok ? kOk : kInvalidArgument);
        return;
      }
      case Command::kSetGuidingMode: {
        if (!setterAllowed(command, h.command_id)) return;
        guiding_ = fci::decodeGuidingMode(p);  // kept; guiding itself needs the pilot buttons
        respondStatus(command, h.command_id, kOk);
        return;
      }
      case Command::kSetEEToK:
      case Command::kSetNEToEE: {
        if (!setterAllowed(command, h.command_id)) return;
        fci::Pose T{};
        fci::decodeDoubles(p, T);
        if (!homogeneous(T)) {
          respondStatus(command, h.command_id, kInvalidArgument);
          return;
        }
        (command == Command::kSetEEToK ? EE_T_K_ : NE_T_EE_) = toIsometry(T);
        respondStatus(command, h.command_id, kOk);
        return;
      }
      case Command::kSetLoad: {
        if (!setterAllowed(command, h.command_id)) return;
        const fci::LoadRequest r = fci::decodeLoad(p);
        if (!std::isfinite(r.m_load) || r.m_load < 0.0 || !finite(r.F_x_Cload) ||
            !finite(r.I_load)) {
          respondStatus(command, h.command_id, kInvalidArgument);
          return;
        }
        drivers::ArmLoad load;
        load.mass = r.m_load;
        load.F_x_Cload = r.F_x_Cload;
        load.I_load = r.I_load;
        std::uint8_t status = kOk;
        try {
          arm_.setLoad(load);
          load_ = load;
        } catch (...) {
          status = kInvalidArgument;
        }
        respondStatus(command, h.command_id, status);
        return;
      }
      case Command::kSetFilters: {
        if (!setterAllowed(command, h.command_id)) return;
        std::array<double, 5> f{};
        fci::decodeDoubles(p, f);
        // Deprecated in libfranka 0.9 and without effect on the robot's side: accepted.
        const bool ok =
            std::all_of(f.begin(), f.end(), [](double v) { return v >= 0.0 && v <= 1000.0; });
        respondStatus(command, h.command_id, ok ? kOk : kInvalidArgument);
        return;
      }
      case Command::kAutomaticErrorRecovery:
        if (in_motion_ || last_.robot_mode == RobotMode::kUserStopped || aer_pending_) {
          respondStatus(command, h.command_id, kNotPossible);
        } else if (last_.robot_mode == RobotMode::kReflex ||
                   last_.robot_mode == RobotMode::kAutomaticErrorRecovery) {
          (void)arm_.requestAutomaticErrorRecovery();
          last_.robot_mode = RobotMode::kAutomaticErrorRecovery;
          aer_pending_ = true;
          aer_id_ = h.command_id;  // answered when the arm is idle again
        } else {
          respondStatus(command, h.command_id, kOk);
        }
        return;
      case Command::kLoadModelLibrary:
        answerModelLibrary(h.command_id, fci::decodeLoadModelLibrary(p));
        return;
    }
  }

  // --- the motion ----------------------------------------------------------------------------------

  void startMotion(std::uint32_t id, const fci::MoveRequest& r) noexcept {
    if (r.controller_mode > 2 || r.motion_generator_mode > 3 || !finite(r.maximum_path_deviation) ||
        !finite(r.maximum_goal_pose_deviation) ||
        std::any_of(r.maximum_path_deviation.begin(), r.maximum_path_deviation.end(),
                    [](double d) { return d < 0.0; }) ||
        std::any_of(r.maximum_goal_pose_deviation.begin(), r.maximum_goal_pose_deviation.end(),
                    [](double d) { return d < 0.0; })) {
      respondStatus(Command::kMove, id, kMoveInvalidArgument);
      return;
    }
    const auto controller = static_cast<fci::MoveController>(r.controller_mode);
    const auto generator = static_cast<fci::MoveGenerator>(r.motion_generator_mode);
    if (in_motion_ || last_.robot_mode != RobotMode::kIdle) {
      respondStatus(Command::kMove, id, kMoveNotPossible);
      return;
    }
    controller_ = controller;
    generator_ = generator;
    move_id_ = id;
    in_motion_ = true;
    answered_once_ = false;
    first_point_ = true;
    finishing_ = false;
    stop_requested_ = false;
    missed_in_a_row_ = 0;
    window_.reset();
    window_fill_ = 0;
    window_pos_ = 0;
    q_d_ = Eigen::Map<const Vector7d>(last_.q.data());
    dq_d_.setZero();
    ddq_d_.setZero();
    tau_last_.setZero();
    X_c_ = toIsometry(wire_.O_T_EE);  // exactly what the last state showed as O_T_EE_c
    v_c_.setZero();
    a_c_.setZero();
    have_command_ = false;
    bump(c_.motions);
    respondStatus(Command::kMove, id, kMoveStarted);
  }

  /// The SimArm's motion ends now: the arm holds on its brakes.
  void finishOnArm() noexcept {
    controllers::ArmCommand c;
    for (int i = 0; i < 7; ++i) c.tau_J[static_cast<std::size_t>(i)] = tau_last_[i];
    c.motion_finished = true;
    (void)arm_.write(world_.time(), c);
  }

  void endMotion() noexcept {
    in_motion_ = false;
    std::uint8_t status = kMoveAborted;
    if (last_.robot_mode == RobotMode::kReflex) {
      status = kMoveReflexAborted;
    } else if (last_.robot_mode == RobotMode::kUserStopped) {
      status = kMoveEmergencyAborted;
    } else if (stop_requested_) {
      status = kMovePreempted;
    } else if (finishing_) {
      status = kMoveSuccess;
    }
    respondStatus(Command::kMove, move_id_, status);
    if (stop_requested_) {
      respondStatus(Command::kStopMove, stop_id_,
                    status == kMoveReflexAborted      ? 3
                    : status == kMoveEmergencyAborted ? 2
                                                      : kOk);
    }
    stop_requested_ = false;
  }

  bool internalGenerator() const noexcept {
    return !(controller_ == fci::MoveController::kExternal &&
             generator_ == fci::MoveGenerator::kJointVelocity);
  }

  void motionStep(TimeNs t) noexcept {
    if (stop_requested_) {
      finishOnArm();  // StopMove: the arm brakes
      return;
    }
    const bool answered = have_command_;
    have_command_ = false;
    const bool due = answered || drivers::monotonicNs() - published_at_ >= kAnswerWindowNs;
    if (answered) {
      answered_once_ = true;
      missed_in_a_row_ = 0;
    } else if (due) {
      ++missed_in_a_row_;
      if (answered_once_) bump(c_.missed_commands);
    }
    if (answered_once_ && due) {  // the success rate counts from the client's first answer
      window_.set(static_cast<std::size_t>(window_pos_), answered);
      window_pos_ = (window_pos_ + 1) % 100;
      window_fill_ = std::min(window_fill_ + 1, 100);
    }
    if (missed_in_a_row_ >= kMaxMissedCommands) {
      arm_.raiseReflex(ArmError::communication_constraints_violation);
      return;
    }

    // The motion generator: the command's trajectory point, checked, or extrapolated.
    Vector7d q_c, dq_c, ddq_c;
    if (cartesian()) {
      if (!cartesianStep(answered, q_c, dq_c, ddq_c)) return;
    } else if (answered) {
      const fci::WireCommand& c = command_;
      if (generator_ == fci::MoveGenerator::kJointPosition) {
        q_c = Eigen::Map<const Vector7d>(c.q_c.data());
        dq_c = (q_c - q_d_) / kDt;
      } else {
        dq_c = Eigen::Map<const Vector7d>(c.dq_c.data());
        q_c = q_d_ + dq_c * kDt;
      }
      ddq_c = (dq_c - dq_d_) / kDt;
      const Vector7d dddq_c = (ddq_c - ddq_d_) / kDt;
      if (const std::optional<ArmError> e = checkTrajectory(q_c, dq_c, ddq_c, dddq_c)) {
        arm_.raiseReflex(*e);
        return;
      }
      if (c.motion_generation_finished) finishing_ = true;
      first_point_ = false;
    } else {
      ddq_c = ddq_d_;  // FCI extrapolates a missing point at constant acceleration
      dq_c = dq_d_ + ddq_c * kDt;
      q_c = q_d_ + dq_c * kDt;
    }
    q_d_ = q_c;
    dq_d_ = dq_c;
    ddq_d_ = ddq_c;

    // The controller.
    Vector7d tau;
    if (controller_ == fci::MoveController::kExternal) {
      if (answered) {
        tau = Eigen::Map<const Vector7d>(command_.tau_J_d.data());
        if (!tau.allFinite()) {
          arm_.raiseReflex(ArmError::controller_torque_discontinuity);
          return;
        }
      } else {
        tau = tau_last_;  // FCI reuses the last torque
      }
    } else if (controller_ == fci::MoveController::kCartesianImpedance) {
      tau = cartesianImpedance();
    } else {
      tau = jointImpedance();
    }
    controllers::ArmCommand c;
    for (int i = 0; i < 7; ++i) c.tau_J[static_cast<std::size_t>(i)] = tau[i];
    c.motion_finished = finishing_;
    (void)arm_.write(t, c);  // a torque-rate violation: the SimArm ends the motion itself
    tau_last_ = tau;
  }

  bool cartesian() const noexcept {
    return generator_ == fci::MoveGenerator::kCartesianPosition ||
           generator_ == fci::MoveGenerator::kCartesianVelocity;
  }

  /// The Cartesian generators: the commanded EE pose (or the pose the commanded twist reaches),
  /// checked as FCI checks it (start pose, the Panda's Cartesian velocity, acceleration and jerk
  /// limits on the translation's and the rotation's norms, libfranka.md 5), then taken to the
  /// joints by damped least squares from the last desired configuration, whose joint limits are
  /// checked in turn. False when a check ended the motion.
  bool cartesianStep(bool answered, Vector7d& q_c, Vector7d& dq_c, Vector7d& ddq_c) noexcept {
    using Vector6d = Eigen::Matrix<double, 6, 1>;
    Isometry3d X = X_c_;
    Vector6d v, a;
    if (answered) {
      const fci::WireCommand& c = command_;
      if (generator_ == fci::MoveGenerator::kCartesianPosition) {
        if (!homogeneous(c.O_T_EE_c)) {
          arm_.raiseReflex(ArmError::cartesian_position_motion_generator_invalid_frame);
          return false;
        }
        X = toIsometry(c.O_T_EE_c);
        v.head<3>() = (X.translation() - X_c_.translation()) / kDt;
        const Eigen::AngleAxisd w(X.linear() * X_c_.linear().transpose());
        v.tail<3>() = w.axis() * w.angle() / kDt;
      } else {
        v = Eigen::Map<const Vector6d>(c.O_dP_EE_c.data());
        if (!v.allFinite()) {
          arm_.raiseReflex(ArmError::cartesian_motion_generator_velocity_limits_violation);
          return false;
        }
        X = integrate(X_c_, v);
      }
      a = (v - v_c_) / kDt;
      const Vector6d j = (a - a_c_) / kDt;
      const double tol = 1.0 + kLimitTolerance;
      std::optional<ArmError> e;
      if (generator_ == fci::MoveGenerator::kCartesianPosition && first_point_ &&
          (v.head<3>().norm() > 1.7 * tol || v.tail<3>().norm() > 2.5 * tol)) {
        e = ArmError::cartesian_position_motion_generator_start_pose_invalid;
      } else if (v.head<3>().norm() > 1.7 * tol || v.tail<3>().norm() > 2.5 * tol) {
        e = ArmError::cartesian_motion_generator_velocity_limits_violation;
      } else if (a.head<3>().norm() > 13.0 * tol || a.tail<3>().norm() > 25.0 * tol) {
        e = ArmError::cartesian_motion_generator_velocity_discontinuity;
      } else if (j.head<3>().norm() > 6500.0 * tol || j.tail<3>().norm() > 12500.0 * tol) {
        e = ArmError::cartesian_motion_generator_acceleration_discontinuity;
      }
      if (e) {
        arm_.raiseReflex(*e);
        return false;
      }
      if (c.motion_generation_finished) finishing_ = true;
      first_point_ = false;
    } else {
      a = a_c_;  // extrapolated at constant acceleration, as the joint generators are
      v = v_c_ + a * kDt;
      X = integrate(X_c_, v);
    }
    X_c_ = X;
    v_c_ = v;
    a_c_ = a;
    // The joints: two damped least-squares steps toward the flange pose (a millisecond's motion
    // is small: they converge far below the checks' resolution).
    const Isometry3d X_OF_d = X * (F_T_NE_ * NE_T_EE_).inverse();
    q_c = q_d_;
    for (int i = 0; i < 2; ++i) q_c += model_->ikStep(data_, q_c, X_OF_d, flange_, 1e-4);
    dq_c = (q_c - q_d_) / kDt;
    ddq_c = (dq_c - dq_d_) / kDt;
    for (int i = 0; i < 7; ++i) {
      const auto k = static_cast<std::size_t>(i);
      std::optional<ArmError> e;
      if (!std::isfinite(q_c[i]) || q_c[i] > sim::kFciQMax[k] || q_c[i] < sim::kFciQMin[k]) {
        e = ArmError::cartesian_motion_generator_joint_position_limits_violation;
      } else if (std::abs(dq_c[i]) > kDqMax[k] * (1.0 + kLimitTolerance)) {
        e = ArmError::cartesian_motion_generator_joint_velocity_limits_violation;
      }
      if (e) {
        arm_.raiseReflex(*e);
        return false;
      }
    }
    return true;
  }

  static Isometry3d integrate(const Isometry3d& X, const Eigen::Matrix<double, 6, 1>& v) {
    Isometry3d out = X;
    out.translation() += v.head<3>() * kDt;
    const Eigen::Vector3d w = v.tail<3>() * kDt;
    const double angle = w.norm();
    if (angle > 0.0)
      out.linear() = Eigen::AngleAxisd(angle, w / angle).toRotationMatrix() * X.linear();
    return out;
  }

  std::optional<ArmError> checkTrajectory(const Vector7d& q, const Vector7d& dq,
                                          const Vector7d& ddq, const Vector7d& dddq) const {
    const bool position = generator_ == fci::MoveGenerator::kJointPosition;
    if (!q.allFinite() || !dq.allFinite()) {
      return position ? ArmError::joint_motion_generator_position_limits_violation
                      : ArmError::joint_motion_generator_velocity_limits_violation;
    }
    const double tol = 1.0 + kLimitTolerance;
    for (int i = 0; i < 7; ++i) {
      const auto j = static_cast<std::size_t>(i);
      if (position && first_point_ && std::abs(q[i] - q_d_[i]) > kDqMax[j] * kDt * tol) {
        return ArmError::joint_position_motion_generator_start_pose_invalid;
      }
    }
    for (int i = 0; i < 7; ++i) {
      const auto j = static_cast<std::size_t>(i);
      if (q[i] > sim::kFciQMax[j] || q[i] < sim::kFciQMin[j]) {
        return ArmError::joint_motion_generator_position_limits_violation;
      }
    }
    for (int i = 0; i < 7; ++i) {
      if (std::abs(dq[i]) > kDqMax[static_cast<std::size_t>(i)] * tol) {
        return ArmError::joint_motion_generator_velocity_limits_violation;
      }
    }
    for (int i = 0; i < 7; ++i) {
      if (std::abs(ddq[i]) > kDdqMax[static_cast<std::size_t>(i)] * tol) {
        return ArmError::joint_motion_generator_velocity_discontinuity;
      }
    }
    for (int i = 0; i < 7; ++i) {
      if (std::abs(dddq[i]) > kDddqMax[static_cast<std::size_t>(i)] * tol) {
        return ArmError::joint_motion_generator_acceleration_discontinuity;
      }
    }
    return std::nullopt;
  }

  /// The robot's internal joint impedance controller: tau = K (q_d - q) + D (dq_d - dq), D
  /// critically damped on the mass matrix' diagonal, at the motors' torque rate.
  Vector7d jointImpedance() noexcept {
    const Vector7d q = Eigen::Map<const Vector7d>(last_.q.data());
    const Vector7d dq = Eigen::Map<const Vector7d>(last_.dq.data());
    model_->mass(data_, q, M_);
    const sim::ArmInfo& info = world_.armInfo(arm_.armId());
    Vector7d tau;
    for (int i = 0; i < 7; ++i) {
      const double K = K_theta_[static_cast<std::size_t>(i)];
      const double D = 2.0 * std::sqrt(K * M_(i, i));
      double v = K * (q_d_[i] - q[i]) + D * (dq_d_[i] - dq[i]);
      v = std::clamp(v, tau_last_[i] - kInternalTorqueStep, tau_last_[i] + kInternalTorqueStep);
      tau[i] = std::clamp(v, -info.tau_max[i], info.tau_max[i]);
    }
    return tau;
  }

  /// The robot's internal Cartesian impedance controller: F = K_x e + D (v_d - v) at the EE
  /// (e: the translation and the rotation vector from the measured to the desired pose, in O),
  /// tau = J^T F, D critically damped on the diagonal of the EE's operational-space inertia,
  /// a little joint damping for the redundant joint's motion, at the motors' torque rate.
  Vector7d cartesianImpedance() noexcept {
    using Vector6d = Eigen::Matrix<double, 6, 1>;
    const Vector7d q = Eigen::Map<const Vector7d>(last_.q.data());
    const Vector7d dq = Eigen::Map<const Vector7d>(last_.dq.data());
    const Isometry3d F_T_EE = F_T_NE_ * NE_T_EE_;
    const Isometry3d O_T_F = model_->pose(data_, q, flange_);
    const Isometry3d O_T_EE = O_T_F * F_T_EE;
    model_->zeroJacobian(data_, q, flange_, J_);
    const Vector3d r = O_T_EE.translation() - O_T_F.translation();
    for (int i = 0; i < 7; ++i) J_.col(i).head<3>() += J_.col(i).tail<3>().cross(r);
    Isometry3d X_d;
    Vector6d v_d;
    if (cartesian()) {
      X_d = X_c_;
      v_d = v_c_;
    } else {
      X_d = model_->pose(data_, q_d_, flange_) * F_T_EE;
      model_->zeroJacobian(data_, q_d_, flange_, J_d_);
      const Vector3d r_d = X_d.translation() - (X_d * F_T_EE.inverse()).translation();
      for (int i = 0; i < 7; ++i) J_d_.col(i).head<3>() += J_d_.col(i).tail<3>().cross(r_d);
      v_d = J_d_ * dq_d_;
    }
    Vector6d e;
    e.head<3>() = X_d.translation() - O_T_EE.translation();
    const Eigen::AngleAxisd w(X_d.linear() * O_T_EE.linear().transpose());
    e.tail<3>() = w.axis() * w.angle();
    model_->mass(data_, q, M_);
    const Matrix7d M_inv = M_.ldlt().solve(Matrix7d::Identity());
    const Eigen::Matrix<double, 6, 6> Lambda =
        (J_ * M_inv * J_.transpose()).ldlt().solve(Eigen::Matrix<double, 6, 6>::Identity());
    const Vector6d v = J_ * dq;
    Vector6d F;
    for (int i = 0; i < 6; ++i) {
      const double K = K_x_[static_cast<std::size_t>(i)];
      const double D = 2.0 * std::sqrt(K * std::max(Lambda(i, i), 0.0));
      F[i] = K * e[i] + D * (v_d[i] - v[i]);
    }
    const sim::ArmInfo& info = world_.armInfo(arm_.armId());
    const Vector7d tau_d = J_.transpose() * F - kNullspaceDamping * dq;
    Vector7d tau;
    for (int i = 0; i < 7; ++i) {
      const double u = std::clamp(tau_d[i], tau_last_[i] - kInternalTorqueStep,
                                  tau_last_[i] + kInternalTorqueStep);
      tau[i] = std::clamp(u, -info.tau_max[i], info.tau_max[i]);
    }
    return tau;
  }

  // --- UDP -----------------------------------------------------------------------------------------

  void drainUdp() noexcept {
    for (int budget = 0; budget < 64; ++budget) {  // a flood must not hold the loop
      sockaddr_in src{};
      socklen_t len = sizeof src;
      const ssize_t n =
          ::recvfrom(udp_fd_, udp_in_.data(), udp_in_.size(), MSG_DONTWAIT | MSG_TRUNC,
                     reinterpret_cast<sockaddr*>(&src), &len);
      if (n < 0) return;
      if (!connected_ || src.sin_addr.s_addr != dest_.sin_addr.s_addr ||
          src.sin_port != dest_.sin_port) {
        bump(c_.foreign_datagrams);
        continue;
      }
      fci::WireCommand c;
      if (static_cast<std::size_t>(n) > udp_in_.size() ||
          !fci::decodeCommand(
              std::span<const std::uint8_t>(udp_in_.data(), static_cast<std::size_t>(n)), c)) {
        bump(c_.bad_datagrams);
        continue;
      }
      if (!any_sent_ || c.message_id != last_sent_id_ || !in_motion_) {
        bump(c_.stale_commands);  // late (answers an older state), invented, or outside a motion
        continue;
      }
      command_ = c;
      have_command_ = true;
      bump(c_.commands_received);
    }
  }

  void sendState(TimeNs t) noexcept {
    fci::WireState& w = wire_;
    const controllers::ArmState& s = last_;
    w.message_id = static_cast<std::uint64_t>(t / 1'000'000);
    const Vector7d q = Eigen::Map<const Vector7d>(s.q.data());
    const Vector7d dq = Eigen::Map<const Vector7d>(s.dq.data());
    // Frames: F (flange), NE (Desk's end effector: the world's hand frame), EE (NE_T_EE from
    // SetNEToEE), K (EE_T_K from SetEEToK).
    const Isometry3d O_T_NE = toIsometry(s.O_T_EE);
    const Isometry3d O_T_F = O_T_NE * F_T_NE_.inverse();
    const Isometry3d F_T_EE = F_T_NE_ * NE_T_EE_;
    const Isometry3d O_T_EE = O_T_F * F_T_EE;
    const Isometry3d O_T_K = O_T_EE * EE_T_K_;
    w.O_T_EE = toPose(O_T_EE);
    w.F_T_EE = toPose(F_T_EE);
    w.EE_T_K = toPose(EE_T_K_);
    w.F_T_NE = toPose(F_T_NE_);
    w.NE_T_EE = toPose(NE_T_EE_);
    // Desk's end effector is "none": what the URDF mounts beyond the flange is the load.
    w.m_ee = 0.0;
    w.I_ee = {};
    w.F_x_Cee = {};
    w.m_load = load_.mass;
    w.I_load = load_.I_load;
    w.F_x_Cload = load_.F_x_Cload;
    const bool gen = in_motion_ && internalGenerator();
    const Vector7d q_d = gen ? q_d_ : q;
    const Vector7d dq_d = gen ? dq_d_ : Vector7d::Zero();
    const Vector7d ddq_d = gen ? ddq_d_ : Vector7d::Zero();
    for (int i = 0; i < 7; ++i) {
      const auto j = static_cast<std::size_t>(i);
      w.tau_J[j] = s.tau_J[j];
      w.tau_J_d[j] = s.tau_J_d[j];
      w.dtau_J[j] = s.dtau_J[j];
      w.q[j] = q[i];
      w.q_d[j] = q_d[i];
      w.dq[j] = dq[i];
      w.dq_d[j] = dq_d[i];
      w.ddq_d[j] = ddq_d[i];
      w.joint_contact[j] = s.joint_contact[j] ? 1.0 : 0.0;
      w.joint_collision[j] = s.joint_collision[j] ? 1.0 : 0.0;
      w.tau_ext_hat_filtered[j] = s.tau_ext_hat_filtered[j];
      w.theta[j] = q[i];  // no joint elasticity is modelled: motor and link agree
      w.dtheta[j] = dq[i];
    }
    const double elbow_sign = [](double q4) { return q4 < 0.0 ? -1.0 : 1.0; }(q[3]);
    w.elbow = {q[2], elbow_sign};
    w.elbow_d = {q_d[2], q_d[3] < 0.0 ? -1.0 : 1.0};
    w.elbow_c = w.elbow_d;
    w.delbow_c = {dq_d[2], 0.0};
    w.ddelbow_c = {ddq_d[2], 0.0};
    // The desired pose and twist: the motion generator's point through the model.
    if (gen) {
      const Isometry3d O_T_F_d = model_->pose(data_, q_d, flange_);
      const Isometry3d O_T_EE_d = O_T_F_d * F_T_EE;
      model_->zeroJacobian(data_, q_d, flange_, J_);
      const Vector3d r = O_T_EE_d.translation() - O_T_F_d.translation();
      Eigen::Matrix<double, 6, 1> v = J_ * dq_d;
      v.head<3>() += v.tail<3>().cross(r);
      w.O_T_EE_d = toPose(O_T_EE_d);
      for (int i = 0; i < 6; ++i) w.O_dP_EE_d[static_cast<std::size_t>(i)] = v[i];
    } else {
      w.O_T_EE_d = w.O_T_EE;
      w.O_dP_EE_d = {};
    }
    if (in_motion_ && cartesian()) {
      // The Cartesian generator's own point: what libfranka's rate limiter continues from.
      w.O_T_EE_c = toPose(X_c_);
      for (int i = 0; i < 6; ++i) {
        w.O_dP_EE_c[static_cast<std::size_t>(i)] = v_c_[i];
        w.O_ddP_EE_c[static_cast<std::size_t>(i)] = a_c_[i];
      }
    } else {
      w.O_T_EE_c = w.O_T_EE_d;
      w.O_dP_EE_c = w.O_dP_EE_d;
      w.O_ddP_EE_c = {};
    }
    // The SimArm's wrench acts at NE, expressed in O; FCI's is at K: the same force, its moment
    // about K (M_K = M_NE + (p_NE - p_K) x F), then expressed in K.
    const Vector3d F(s.O_F_ext_hat_K[0], s.O_F_ext_hat_K[1], s.O_F_ext_hat_K[2]);
    const Vector3d M_NE(s.O_F_ext_hat_K[3], s.O_F_ext_hat_K[4], s.O_F_ext_hat_K[5]);
    const Vector3d M_K = M_NE + (O_T_NE.translation() - O_T_K.translation()).cross(F);
    const Eigen::Matrix3d R_KO = O_T_K.linear().transpose();
    const Vector3d K_F = R_KO * F, K_M = R_KO * M_K;
    for (int i = 0; i < 3; ++i) {
      const auto j = static_cast<std::size_t>(i);
      w.O_F_ext_hat_K[j] = F[i];
      w.O_F_ext_hat_K[j + 3] = M_K[i];
      w.K_F_ext_hat_K[j] = K_F[i];
      w.K_F_ext_hat_K[j + 3] = K_M[i];
      w.O_ddP_O[j] = model_->gravity_O()[i];
    }
    for (std::size_t i = 0; i < 6; ++i) {
      w.cartesian_contact[i] = s.cartesian_contact[i] ? 1.0 : 0.0;
      w.cartesian_collision[i] = s.cartesian_collision[i] ? 1.0 : 0.0;
    }
    if (in_motion_) {
      w.motion_generator_mode = static_cast<fci::StateGenerator>(
          static_cast<std::uint8_t>(generator_) + 1);  // the state's enum has idle first
      w.controller_mode = static_cast<fci::StateController>(static_cast<std::uint8_t>(controller_));
    } else {
      w.motion_generator_mode = fci::StateGenerator::kIdle;
      w.controller_mode = fci::StateController::kOther;
    }
    w.errors = fci::toWire(s.current_errors);
    w.reflex_reason = fci::toWire(s.last_motion_errors);
    w.robot_mode = s.robot_mode;
    if (window_fill_ > 0) {
      w.control_command_success_rate = static_cast<double>(window_.count()) / window_fill_;
    }
    fci::encodeState(w, state_out_);
    const ssize_t n = ::sendto(udp_fd_, state_out_.data(), state_out_.size(), MSG_DONTWAIT,
                               reinterpret_cast<const sockaddr*>(&dest_), sizeof dest_);
    published_at_ = drivers::monotonicNs();
    if (n == static_cast<ssize_t>(state_out_.size())) bump(c_.states_sent);
    last_sent_id_ = w.message_id;
    any_sent_ = true;
  }

  sim::World& world_;
  sim::SimArm& arm_;
  FciServerConfig config_;
  std::shared_ptr<const controllers::ArmModel> model_;
  controllers::ArmData data_;
  controllers::FrameId flange_{};
  Matrix7d M_;
  Jacobian J_, J_d_;
  Counters c_;

  // Sockets and buffers.
  int listen_fd_{-1}, client_fd_{-1}, udp_fd_{-1};
  sockaddr_in peer_{}, dest_{};
  bool connected_{false};
  bool close_after_flush_{false};
  std::array<std::uint8_t, 512> in_{};  // the longest request is 428 bytes
  std::size_t in_len_{0};
  TimeNs partial_since_{0};
  TimeNs accepted_at_{0};  // wall clock of the client's accept [ns]
  std::array<std::uint8_t, 4096> out_{};
  std::size_t out_len_{0};
  bool defer_flush_{false};
  // The model library, read when the server is built, and the places in out_ where a copy of
  // it goes out (after each LoadModelLibrary's status byte).
  std::vector<std::uint8_t> model_library_;
  FciModelLibrary model_info_;
  std::array<std::size_t, 4> library_at_{};
  std::size_t libraries_queued_{0};
  std::size_t library_sent_{0};  // bytes of the first queued copy already sent
  std::array<std::uint8_t, 512> udp_in_{};
  std::array<std::uint8_t, fci::kStateSize> state_out_{};
  fci::WireState wire_;
  std::uint64_t last_sent_id_{0};
  bool any_sent_{false};
  TimeNs published_at_{0};  // wall clock of the last state sent [ns]
  fci::WireCommand command_;
  bool have_command_{false};

  // Settings.
  std::array<double, 7> K_theta_{};
  std::array<double, 6> K_x_{};
  fci::GuidingModeRequest guiding_;
  Isometry3d F_T_NE_{Isometry3d::Identity()};
  Isometry3d NE_T_EE_{Isometry3d::Identity()};
  Isometry3d EE_T_K_{Isometry3d::Identity()};
  drivers::ArmLoad load_;

  // The arm and the motion.
  controllers::ArmState last_;
  bool in_motion_{false};
  fci::MoveController controller_{fci::MoveController::kJointImpedance};
  fci::MoveGenerator generator_{fci::MoveGenerator::kJointPosition};
  std::uint32_t move_id_{0};
  bool answered_once_{false};
  bool first_point_{true};
  bool finishing_{false};
  bool stop_requested_{false};
  std::uint32_t stop_id_{0};
  int missed_in_a_row_{0};
  std::bitset<100> window_;
  int window_fill_{0};
  int window_pos_{0};
  Vector7d q_d_{Vector7d::Zero()}, dq_d_{Vector7d::Zero()}, ddq_d_{Vector7d::Zero()};
  Vector7d tau_last_{Vector7d::Zero()};
  Isometry3d X_c_{Isometry3d::Identity()};  // the Cartesian generator's EE pose in O
  Eigen::Matrix<double, 6, 1> v_c_{Eigen::Matrix<double, 6, 1>::Zero()};  // its twist
  Eigen::Matrix<double, 6, 1> a_c_{Eigen::Matrix<double, 6, 1>::Zero()};  // its acceleration
  bool aer_pending_{false};
  std::uint32_t aer_id_{0};
};

FciServer::FciServer(sim::World& world, sim::SimArm& arm, FciServerConfig config)
    : impl_(std::make_unique<Impl>(world, arm, config)),
      tcp_port_(localPort(impl_->listenFd())),
      udp_port_(localPort(impl_->udpFd())) {}

FciServer::~FciServer() = default;

void FciServer::beforeStep(TimeNs t) noexcept { impl_->beforeStep(t); }
void FciServer::afterStep(TimeNs t) noexcept { impl_->afterStep(t); }
FciServerStats FciServer::stats() const noexcept { return impl_->stats(); }
const FciModelLibrary& FciServer::modelLibrary() const noexcept { return impl_->modelLibrary(); }

}  // namespace hil::devices
