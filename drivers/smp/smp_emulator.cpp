#include "drivers/smp/smp_emulator.hpp"

#include <sys/socket.h>
#include <unistd.h>

#include <algorithm>
#include <array>
#include <cmath>
#include <cstring>
#include <stdexcept>
#include <utility>

#include "drivers/smp/can_transport.hpp"

namespace hil::drivers::smp {

namespace {

constexpr std::int64_t kNsPerMs = 1'000'000;
constexpr std::size_t kMaxReceivedLog = 4096;
// The reference run ends when |current| reaches this fraction of the limit (the stop).
constexpr double kReferenceCurrentFraction = 0.9;
// Beyond the open stop: where the reference run aims [deg].
constexpr double kReferenceTargetDeg = -1000.0;
// A target is "reached" within this [deg].
constexpr double kReachedDeg = 0.01;

}  // namespace

// ---------------------------------------------------------------------------------------------

SimpleModulePhysics::SimpleModulePhysics(std::span<const double> power_on_deg, double travel_deg)
    : travel_deg_(travel_deg), state_(power_on_deg.size()) {
  for (std::size_t i = 0; i < power_on_deg.size(); ++i) {
    state_[i].position_deg = std::clamp(power_on_deg[i], 0.0, travel_deg);
  }
}

void SimpleModulePhysics::step(std::span<const ModuleDrive> drive) {
  constexpr double dt = 1e-3;  // [s]
  for (std::size_t i = 0; i < state_.size() && i < drive.size(); ++i) {
    ModuleMeasure& s = state_[i];
    const ModuleDrive& d = drive[i];
    if (!d.powered) {
      s.velocity_deg_s = 0.0;
      s.current_A = 0.0;
      continue;
    }
    const double error = d.target_deg - s.position_deg;
    const double max_step = std::max(0.0, d.speed_deg_s) * dt;
    double next = s.position_deg + std::clamp(error, -max_step, max_step);
    bool blocked = false;
    if (next >= travel_deg_) {
      next = travel_deg_;
      blocked = d.target_deg > travel_deg_;
    }
    if (next <= 0.0) {
      next = 0.0;
      blocked = d.target_deg < 0.0;
    }
    s.velocity_deg_s = (next - s.position_deg) / dt;
    s.position_deg = next;
    const double limit = d.current_limit_A;
    if (blocked) {
      s.current_A = error > 0 ? limit : -limit;  // pressing into a mechanical stop
    } else {
      const double cap = kFreeCurrentFraction * limit;
      s.current_A = std::clamp(kCurrentPerErrorDeg * limit * error, -cap, cap);
    }
  }
}

void SimpleModulePhysics::measure(std::span<ModuleMeasure> out) const {
  for (std::size_t i = 0; i < state_.size() && i < out.size(); ++i) out[i] = state_[i];
}

// ---------------------------------------------------------------------------------------------

SmpEmulator::SmpEmulator(SmpEmulatorConfig config)
    : config_(std::move(config)), parser_(Origin::kHost, config_.first_module, config_.modules) {
  if (config_.modules == 0 || config_.modules > kMaxModules ||
      config_.first_module + config_.modules > 256) {
    if (config_.module_fd >= 0) ::close(config_.module_fd);
    throw std::runtime_error("SmpEmulator: module ids out of range");
  }
  const std::size_t n = config_.modules;
  if (config_.physics) {
    physics_ = std::move(config_.physics);
  } else {
    const std::vector<double> power_on(n, config_.power_on_deg);
    physics_ = std::make_unique<SimpleModulePhysics>(power_on, config_.travel_deg);
  }
  drive_.resize(n);
  measure_.resize(n);
  modules_.resize(n);
  physics_->measure(measure_);
  for (std::size_t i = 0; i < n; ++i) {
    drive_[i].target_deg = measure_[i].position_deg;
    drive_[i].speed_deg_s = config_.speed_deg_s;
    drive_[i].current_limit_A = config_.current_limit_A;
    // An incremental encoder reads 0 at power-on; referenced modules count from the open stop.
    modules_[i].referenced = config_.referenced_at_start;
    modules_[i].zero_deg = config_.referenced_at_start ? 0.0 : measure_[i].position_deg;
  }
  if (config_.module_fd >= 0) {
    module_fd_ = std::exchange(config_.module_fd, -1);
  } else {
    const auto [host, module] = makeSocketPair();
    host_fd_ = host;
    module_fd_ = module;
  }
  if (config_.pumped) {
    pump_rx_ = CanTransport::adopt(::dup(module_fd_));  // as the thread receives: its own dup
    return;
  }
  thread_.start([this](std::stop_token stop) { run(std::move(stop)); });
}

SmpEmulator::~SmpEmulator() {
  stop();
  if (host_fd_ >= 0) ::close(host_fd_);
}

int SmpEmulator::takeHostFd() {
  std::lock_guard lock(mutex_);
  return std::exchange(host_fd_, -1);
}

void SmpEmulator::stop() {
  thread_.stop();
  std::lock_guard lock(mutex_);
  pump_rx_.close();  // the last descriptor of the modules' end goes too: the host sees EOF
  if (module_fd_ >= 0) {
    ::close(module_fd_);
    module_fd_ = -1;
  }
}

void SmpEmulator::pump(std::int64_t now) noexcept {
  if (!config_.pumped) return;
  std::lock_guard lock(mutex_);
  if (module_fd_ < 0) return;  // stopped: the modules are gone
  receiveAll(pump_rx_, kMaxFramesPerPump);
  if (drive_changed_) {
    physics_->command(drive_);
    drive_changed_ = false;
  }
  const std::int64_t now_ms = now / kNsPerMs;
  const std::int64_t due = now_ms - tick_ms_;
  if (due <= 0) return;
  // Ticks nobody pumped are skipped (the mechanics are the caller's): the tick counter always
  // ends at now_ms, so the stream grid stays on the caller's clock.
  const std::int64_t n = std::min(due, kMaxCatchUpTicks);
  tick_ms_ = now_ms - n;
  for (std::int64_t k = 0; k < n; ++k) step();
}

void SmpEmulator::receiveAll(CanTransport& transport, std::size_t max_frames) {
  can_frame frame{};
  Message message;
  for (std::size_t k = 0; k < max_frames; ++k) {
    const IoResult r = transport.receive(frame);
    if (r == IoResult::kBadSize) {
      ++stats_.bad_size;
      continue;
    }
    if (r != IoResult::kOk) return;  // nothing pending, or the host closed its end
    if (parser_.feed(frame, message) == FeedResult::kMessage) handle(message);
  }
}

std::int64_t SmpEmulator::nextStateTick(std::int64_t period_ms) const {
  // Pumped: the next multiple of the period (the caller's grid); threaded: one period from now.
  return config_.pumped ? (tick_ms_ / period_ms + 1) * period_ms : tick_ms_ + period_ms;
}

void SmpEmulator::injectMalformed(std::uint32_t count) {
  std::lock_guard lock(mutex_);
  malformed_pending_ += count;
}

void SmpEmulator::injectError(std::size_t index, ErrorCode code) {
  std::lock_guard lock(mutex_);
  if (index >= modules_.size()) return;
  modules_[index].error = static_cast<std::uint8_t>(code);
  modules_[index].referencing = false;
  drive_[index].target_deg = measure_[index].position_deg;  // an error stops the motion
  drive_changed_ = true;
  reply(makeErrorImpulse(static_cast<std::uint8_t>(config_.first_module + index), code));
  ++stats_.impulses_sent;
}

void SmpEmulator::setSilent(bool silent) {
  std::lock_guard lock(mutex_);
  silent_ = silent;
}

SmpEmulatorStats SmpEmulator::stats() const {
  std::lock_guard lock(mutex_);
  SmpEmulatorStats s = stats_;
  s.parser = parser_.counters();
  return s;
}

std::vector<ReceivedMessage> SmpEmulator::received() const {
  std::lock_guard lock(mutex_);
  return received_;
}

ModuleState SmpEmulator::moduleState(std::size_t index) const {
  std::lock_guard lock(mutex_);
  return index < modules_.size() ? stateOf(index) : ModuleState{};
}

double SmpEmulator::targetDeg(std::size_t index) const {
  std::lock_guard lock(mutex_);
  return index < modules_.size() ? drive_[index].target_deg - modules_[index].zero_deg : 0.0;
}

ModuleState SmpEmulator::stateOf(std::size_t i) const {
  const Module& m = modules_[i];
  const ModuleMeasure& x = measure_[i];
  ModuleState s;
  s.position_deg = static_cast<float>(x.position_deg - m.zero_deg);
  s.velocity_deg_s = static_cast<float>(x.velocity_deg_s);
  s.current_A = static_cast<float>(x.current_A);
  const bool moving = std::fabs(x.velocity_deg_s) > 1e-9;
  s.flags = static_cast<std::uint8_t>((m.referenced ? kFlagReferenced : 0) |
                                      (moving ? kFlagMoving : 0) | (m.error != 0 ? kFlagError : 0) |
                                      (m.pos_reached ? kFlagPosReached : 0));
  s.error = m.error;
  return s;
}

void SmpEmulator::run(std::stop_token stop) {
  CanTransport transport = CanTransport::adopt(::dup(module_fd_));
  const auto receive = [&] {
    can_frame frame{};
    Message message;
    // Bounded: at most 64 frames per wake-up, so the mechanics keep stepping under a flood.
    for (int k = 0; k < 64; ++k) {
      const IoResult r = transport.receive(frame);
      if (r == IoResult::kBadSize) {
        std::lock_guard lock(mutex_);
        ++stats_.bad_size;
        continue;
      }
      if (r != IoResult::kOk) break;
      std::lock_guard lock(mutex_);
      if (parser_.feed(frame, message) == FeedResult::kMessage) handle(message);
    }
  };
  // A hang-up is the host closing its end: nothing more to read; the mechanics keep running.
  runStepGrid(stop, transport.fd(), receive, [this](std::int64_t steps) {
    std::lock_guard lock(mutex_);
    for (std::int64_t s = 0; s < steps; ++s) step();
  });
}

void SmpEmulator::step() {
  physics_->step(drive_);
  drive_changed_ = false;
  physics_->measure(measure_);
  ++tick_ms_;
  for (std::size_t i = 0; i < modules_.size(); ++i) {
    Module& m = modules_[i];
    if (m.referencing &&
        std::fabs(measure_[i].current_A) >= kReferenceCurrentFraction * config_.current_limit_A) {
      // At the open stop: zero here, hold here.
      m.referencing = false;
      m.referenced = true;
      m.zero_deg = measure_[i].position_deg;
      drive_[i].target_deg = measure_[i].position_deg;
      drive_[i].speed_deg_s = config_.speed_deg_s;
    }
    m.pos_reached =
        !m.referencing && std::fabs(measure_[i].position_deg - drive_[i].target_deg) <= kReachedDeg;
    if (m.period_s > 0.0 && tick_ms_ >= m.next_state_ms) {
      const auto period_ms = std::max<std::int64_t>(1, std::llround(m.period_s * 1000.0));
      m.next_state_ms = nextStateTick(period_ms);
      if (!silent_) {
        reply(makeState(static_cast<std::uint8_t>(config_.first_module + i), m.mode, stateOf(i)));
        ++stats_.states_sent;
      }
    }
  }
}

void SmpEmulator::handle(const Message& message) {
  ++stats_.messages;
  const std::uint8_t command = message.command();
  const bool is_move = command == static_cast<std::uint8_t>(Command::kMovePos);
  if (is_move) {
    ++stats_.moves;
  } else if (received_.size() < kMaxReceivedLog) {
    received_.push_back({message});
  }
  if (silent_) {
    ++stats_.dropped_silent;
    return;
  }
  const std::size_t i = static_cast<std::size_t>(message.module - config_.first_module);
  Module& m = modules_[i];
  const std::uint8_t id = message.module;
  auto failure = [&](ErrorCode code) {
    reply(makeFailure(id, command, code));
    ++stats_.failures_sent;
  };
  auto ok = [&](Command c) {
    reply(makeOk(id, c));
    ++stats_.oks_sent;
  };
  const bool bare = message.d_len == 1;
  switch (static_cast<Command>(command)) {
    case Command::kAck:
      if (!bare) return failure(ErrorCode::kMessageLength);
      m.error = 0;
      return ok(Command::kAck);
    case Command::kStop:
      if (!bare) return failure(ErrorCode::kMessageLength);
      m.referencing = false;
      drive_[i].target_deg = measure_[i].position_deg;
      drive_changed_ = true;
      return ok(Command::kStop);
    case Command::kFastStop:
      if (!bare) return failure(ErrorCode::kMessageLength);
      m.referencing = false;
      drive_[i].target_deg = measure_[i].position_deg;
      drive_changed_ = true;
      m.error = static_cast<std::uint8_t>(ErrorCode::kFastStop);
      ok(Command::kFastStop);
      reply(makeErrorImpulse(id, ErrorCode::kFastStop));
      ++stats_.impulses_sent;
      return;
    case Command::kReference:
      if (!bare) return failure(ErrorCode::kMessageLength);
      if (m.error != 0) return failure(static_cast<ErrorCode>(m.error));
      m.referencing = true;
      drive_[i].target_deg = kReferenceTargetDeg;
      drive_[i].speed_deg_s = config_.reference_speed_deg_s;
      drive_changed_ = true;
      return ok(Command::kReference);
    case Command::kMovePos: {
      float p = 0;
      if (!decodeMovePos(message, p)) return failure(ErrorCode::kMessageLength);
      if (m.error != 0) return failure(static_cast<ErrorCode>(m.error));
      if (!m.referenced || m.referencing) return failure(ErrorCode::kNotReferenced);
      if (!std::isfinite(p)) return failure(ErrorCode::kWrongParameter);
      // A float target at the limit must not be refused for its rounding: 1e-4 deg of slack.
      if (static_cast<double>(p) < -1e-4) return failure(ErrorCode::kSoftLow);
      if (static_cast<double>(p) > config_.soft_max_deg + 1e-4)
        return failure(ErrorCode::kSoftHigh);
      const double target =
          m.zero_deg + std::clamp(static_cast<double>(p), 0.0, config_.soft_max_deg);
      const double distance = std::fabs(target - measure_[i].position_deg);
      drive_[i].target_deg = target;
      drive_changed_ = true;
      reply(makeMovePosReply(id, static_cast<float>(distance / config_.speed_deg_s)));
      return;
    }
    case Command::kGetState: {
      float period = 0;
      std::uint8_t mode = 0;
      if (!decodeGetState(message, period, mode)) return failure(ErrorCode::kMessageLength);
      if (!std::isfinite(period) || period < 0.0F) return failure(ErrorCode::kWrongParameter);
      m.mode = mode;
      m.period_s = static_cast<double>(period);
      m.next_state_ms = nextStateTick(std::max<std::int64_t>(1, std::llround(m.period_s * 1000.0)));
      reply(makeState(id, mode, stateOf(i)));
      ++stats_.states_sent;
      return;
    }
    default: return failure(ErrorCode::kUnknownCommand);
  }
}

void SmpEmulator::reply(const Message& message) {
  if (module_fd_ < 0) return;
  while (malformed_pending_ > 0) {
    --malformed_pending_;
    sendMalformed();
  }
  std::array<can_frame, kMaxFrames> frames{};
  const std::size_t n = encodeMessage(message, frames);
  for (std::size_t k = 0; k < n; ++k) {
    const ssize_t w =
        ::send(module_fd_, &frames[k], sizeof(can_frame), MSG_DONTWAIT | MSG_NOSIGNAL);
    if (w != static_cast<ssize_t>(sizeof(can_frame))) ++stats_.send_blocked;
  }
}

void SmpEmulator::sendMalformed() {
  const auto id = static_cast<std::uint8_t>(config_.first_module);
  std::array<can_frame, 2> f{};
  std::size_t n = 1;
  f[0].can_id = canIdOf(Origin::kModule, id);
  switch (malformed_kind_++ % 6) {
    case 0:  // len 0
      f[0].len = 0;
      break;
    case 1:  // an END with no START
      f[0].len = 4;
      f[0].data[0] = 2;
      f[0].data[1] = static_cast<std::uint8_t>(Command::kFragEnd);
      break;
    case 2:  // another module's id, outside the hand
      f[0].can_id = canIdOf(Origin::kModule, static_cast<std::uint8_t>(id - 1));
      f[0].len = 4;
      f[0].data[0] = 3;
      f[0].data[1] = static_cast<std::uint8_t>(Command::kAck);
      break;
    case 3:  // a remote frame
      f[0].can_id |= CAN_RTR_FLAG;
      f[0].len = 0;
      break;
    case 4:  // D-Len 5 in a frame of 3 bytes
      f[0].len = 3;
      f[0].data[0] = 5;
      f[0].data[1] = static_cast<std::uint8_t>(Command::kMovePos);
      break;
    default:  // a START (D-Len 11) followed by an END that claims 2 bytes: 5 were due
      f[0].len = 8;
      f[0].data[0] = 11;
      f[0].data[1] = static_cast<std::uint8_t>(Command::kFragStart);
      f[0].data[2] = static_cast<std::uint8_t>(Command::kGetState);
      f[1].can_id = f[0].can_id;
      f[1].len = 4;
      f[1].data[0] = 2;
      f[1].data[1] = static_cast<std::uint8_t>(Command::kFragEnd);
      n = 2;
      break;
  }
  for (std::size_t k = 0; k < n; ++k) {
    const ssize_t w = ::send(module_fd_, &f[k], sizeof(can_frame), MSG_DONTWAIT | MSG_NOSIGNAL);
    if (w == static_cast<ssize_t>(sizeof(can_frame))) {
      ++stats_.malformed_sent;
    } else {
      ++stats_.send_blocked;
    }
  }
}

}  // namespace hil::drivers::smp
