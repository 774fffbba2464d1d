#include "drivers/svh/svh_emulator.hpp"

#include <fcntl.h>
#include <stdlib.h>
#include <termios.h>
#include <unistd.h>

#include <algorithm>
#include <cerrno>
#include <cmath>
#include <cstring>
#include <stdexcept>
#include <utility>

namespace hil::drivers::svh {

namespace {

constexpr std::size_t kMaxReceivedLog = 4096;

[[noreturn]] void fail(const char* what) {
  throw std::runtime_error(std::string("SvhEmulator: ") + what + ": " + std::strerror(errno));
}

}  // namespace

// ---------------------------------------------------------------------------------------------

SimpleChannelPhysics::SimpleChannelPhysics(
    const std::array<std::int32_t, kChannels>& hard_stop_ticks)
    : hard_stop_(hard_stop_ticks) {
  for (std::size_t i = 0; i < kChannels; ++i) {
    const HomeSettings& h = kChannelSpecs[i].home;
    far_stop_[i] = h.direction > 0 ? hard_stop_[i] + h.min_offset - kFarMargin
                                   : hard_stop_[i] + h.max_offset + kFarMargin;
  }
}

void SimpleChannelPhysics::step(const ChannelDrive& drive) {
  for (std::size_t i = 0; i < kChannels; ++i) {
    const double lo = static_cast<double>(std::min(hard_stop_[i], far_stop_[i]));
    const double hi = static_cast<double>(std::max(hard_stop_[i], far_stop_[i]));
    const double limit = static_cast<double>(drive.current_limit_mA[i]);
    if (!drive.enabled[i]) {
      current_[i] = 0.0;
      continue;
    }
    const double target = static_cast<double>(drive.target_ticks[i]);
    const double error = target - position_[i];
    const double max_step = std::max(0.0, static_cast<double>(drive.dwmx[i]));
    double next = position_[i] + std::clamp(error, -max_step, max_step);
    bool blocked = false;
    if (next >= hi) {
      next = hi;
      blocked = target > hi;
    }
    if (next <= lo) {
      next = lo;
      blocked = target < lo;
    }
    position_[i] = next;
    if (blocked) {
      current_[i] = error > 0 ? limit : -limit;  // pressing into a mechanical stop
    } else {
      const double cap = kFreeCurrentFraction * limit;
      current_[i] = std::clamp(kCurrentPerErrorTick * limit * error, -cap, cap);
    }
  }
}

void SimpleChannelPhysics::measure(std::array<std::int32_t, kChannels>& position_ticks,
                                   std::array<std::int16_t, kChannels>& current_mA) const {
  for (std::size_t i = 0; i < kChannels; ++i) {
    position_ticks[i] = static_cast<std::int32_t>(std::lround(position_[i]));
    current_mA[i] =
        static_cast<std::int16_t>(std::lround(std::clamp(current_[i], -32767.0, 32767.0)));
  }
}

// ---------------------------------------------------------------------------------------------

SvhEmulator::SvhEmulator(SvhEmulatorConfig config) : config_(std::move(config)) {
  physics_ = config_.physics ? std::move(config_.physics)
                             : std::make_unique<SimpleChannelPhysics>(config_.hard_stop_ticks);
  for (std::size_t i = 0; i < kChannels; ++i) {
    drive_.dwmx[i] = config_.dwmx;
    drive_.current_limit_mA[i] = kChannelSpecs[i].current_limit_mA;
    PositionSettings& p = position_settings_[i];
    p.wmn = -1e6F;
    p.wmx = 1e6F;
    p.dwmx = config_.dwmx;
    p.ky = 1.0F;
    p.dt = 0.001F;
    p.imn = -static_cast<float>(kChannelSpecs[i].current_limit_mA);
    p.imx = static_cast<float>(kChannelSpecs[i].current_limit_mA);
    p.kp = 0.5F;
    CurrentSettings& c = current_settings_[i];
    c.wmn = p.imn;
    c.wmx = p.imx;
    c.ky = 1.0F;
    c.dt = 10e-6F;
    c.imn = -255.0F;
    c.imx = 255.0F;
    c.kp = 0.5F;
    c.ki = 0.1F;
    c.umn = -248.0F;
    c.umx = 248.0F;
  }
  physics_->measure(position_ticks_, current_mA_);
  drive_.target_ticks = position_ticks_;

  master_fd_ = ::posix_openpt(O_RDWR | O_NOCTTY | O_NONBLOCK | O_CLOEXEC);
  if (master_fd_ < 0) fail("posix_openpt");
  if (::grantpt(master_fd_) != 0 || ::unlockpt(master_fd_) != 0) {
    ::close(master_fd_);
    fail("grantpt/unlockpt");
  }
  const char* name = ::ptsname(master_fd_);  // before the thread starts: ptsname is not reentrant
  if (name == nullptr) {
    ::close(master_fd_);
    fail("ptsname");
  }
  slave_path_ = name;
  slave_keepalive_fd_ = ::open(slave_path_.c_str(), O_RDWR | O_NOCTTY | O_CLOEXEC);
  if (slave_keepalive_fd_ < 0) {
    ::close(master_fd_);
    fail("open pty slave");
  }
  // Raw mode on the line: no echo of the replies back to the master, no CR/LF translation.
  termios tio{};
  if (::tcgetattr(slave_keepalive_fd_, &tio) == 0) {
    ::cfmakeraw(&tio);
    (void)::tcsetattr(slave_keepalive_fd_, TCSANOW, &tio);
  }
  if (config_.pumped) return;
  thread_.start([this](std::stop_token stop) { run(std::move(stop)); });
}

SvhEmulator::~SvhEmulator() { stop(); }

void SvhEmulator::stop() {
  thread_.stop();
  std::lock_guard lock(mutex_);
  if (master_fd_ >= 0) {
    ::close(master_fd_);
    master_fd_ = -1;
  }
  if (slave_keepalive_fd_ >= 0) {
    ::close(slave_keepalive_fd_);
    slave_keepalive_fd_ = -1;
  }
}

void SvhEmulator::injectGarbage(std::uint32_t count) {
  std::lock_guard lock(mutex_);
  garbage_pending_ += count;
}

void SvhEmulator::injectBadChecksum(std::uint32_t count) {
  std::lock_guard lock(mutex_);
  bad_checksum_pending_ += count;
}

void SvhEmulator::setSilent(bool silent) {
  std::lock_guard lock(mutex_);
  silent_ = silent;
}

SvhEmulatorStats SvhEmulator::stats() const {
  std::lock_guard lock(mutex_);
  return stats_;
}

std::vector<ReceivedFrame> SvhEmulator::received() const {
  std::lock_guard lock(mutex_);
  return received_;
}

void SvhEmulator::measure(std::array<std::int32_t, kChannels>& position_ticks,
                          std::array<std::int16_t, kChannels>& current_mA) const {
  std::lock_guard lock(mutex_);
  position_ticks = position_ticks_;
  current_mA = current_mA_;
}

std::array<std::int32_t, kChannels> SvhEmulator::targets() const {
  std::lock_guard lock(mutex_);
  return drive_.target_ticks;
}

void SvhEmulator::receiveAvailable() {
  std::array<std::uint8_t, 4096> buffer{};
  // Bounded: at most 16 reads per wake-up, so physics keep stepping under a flood.
  for (int k = 0; k < 16; ++k) {
    const ssize_t n = ::read(master_fd_, buffer.data(), buffer.size());
    if (n <= 0) break;
    parser_.feed(std::span<const std::uint8_t>(buffer.data(), static_cast<std::size_t>(n)),
                 [this](const Frame& f) { handle(f); });
    std::lock_guard lock(mutex_);
    stats_.parser = parser_.counters();
  }
}

void SvhEmulator::run(std::stop_token stop) {
  // A hang-up cannot happen while the keep-alive fd is open.
  runStepGrid(
      stop, master_fd_, [this] { receiveAvailable(); },
      [this](std::int64_t steps) { stepPhysics(steps); });
}

void SvhEmulator::pump(std::int64_t now) noexcept {
  if (!config_.pumped || master_fd_ < 0) return;
  receiveAvailable();
  const std::int64_t now_ms = now / kEmulatorStepNs;
  if (tick_ms_ < 0) tick_ms_ = now_ms;  // the first call sets the grid
  const std::int64_t due = now_ms - tick_ms_;
  if (due <= 0) return;
  stepPhysics(std::min(due, kEmulatorMaxCatchUpSteps));
  tick_ms_ = now_ms;
}

void SvhEmulator::stepPhysics(std::int64_t steps) {
  std::lock_guard lock(mutex_);
  for (std::int64_t s = 0; s < steps; ++s) physics_->step(drive_);
  physics_->measure(position_ticks_, current_mA_);
}

void SvhEmulator::handle(const Frame& frame) {
  std::lock_guard lock(mutex_);
  ++stats_.frames_received;
  const std::uint8_t code = frame.command();
  const bool is_target = code == static_cast<std::uint8_t>(Command::kSetTargetAll) ||
                         code == static_cast<std::uint8_t>(Command::kSetTarget);
  if (is_target) {
    ++stats_.targets_received;
  } else if (received_.size() < kMaxReceivedLog) {
    received_.push_back({frame});
  }
  if (silent_) {
    ++stats_.dropped_silent;
    return;
  }
  if (!isKnownCommand(code)) {
    ++stats_.unknown_commands;
    return;
  }
  const auto command = static_cast<Command>(code);
  const std::uint8_t ch = frame.channel();
  const bool per_channel =
      command == Command::kGetFeedback || command == Command::kSetTarget ||
      (command >= Command::kGetPositionSettings && command <= Command::kSetCurrentSettings);
  if (per_channel && ch >= kChannels) {
    ++stats_.unknown_commands;
    return;
  }
  const std::uint8_t idx = frame.index;
  FeedbackAll all;
  all.position_ticks = position_ticks_;
  all.current_mA = current_mA_;
  switch (command) {
    case Command::kGetFeedback:
      reply(encodeFeedback(idx, command, ch, {position_ticks_[ch], current_mA_[ch]}));
      break;
    case Command::kSetTarget: {
      std::int32_t t = 0;
      if (decodeTarget(frame, t)) drive_.target_ticks[ch] = t;
      if (config_.pumped) physics_->command(drive_);
      reply(encodeFeedback(idx, command, ch, {position_ticks_[ch], current_mA_[ch]}));
      break;
    }
    case Command::kGetFeedbackAll: reply(encodeFeedbackAll(idx, command, all)); break;
    case Command::kSetTargetAll: {
      std::array<std::int32_t, kChannels> t{};
      if (decodeTargetAll(frame, t)) drive_.target_ticks = t;
      if (config_.pumped) physics_->command(drive_);
      reply(encodeFeedbackAll(idx, command, all));
      break;
    }
    case Command::kSetPositionSettings: {
      PositionSettings s;
      if (decodePositionSettings(frame, s)) {
        position_settings_[ch] = s;
        if (s.dwmx > 0.0F) drive_.dwmx[ch] = s.dwmx;
      }
      [[fallthrough]];
    }
    case Command::kGetPositionSettings:
      reply(encodePositionSettings(idx, command, ch, position_settings_[ch]));
      break;
    case Command::kSetCurrentSettings: {
      CurrentSettings s;
      if (decodeCurrentSettings(frame, s)) current_settings_[ch] = s;
      [[fallthrough]];
    }
    case Command::kGetCurrentSettings:
      reply(encodeCurrentSettings(idx, command, ch, current_settings_[ch]));
      break;
    case Command::kSetControllerState: {
      ControllerState s;
      if (decodeControllerState(frame, s)) {
        stats_.state = s;
        const bool dc_dc = (s.pwm_active & kDcDcBit) != 0;
        for (std::size_t i = 0; i < kChannels; ++i) {
          const bool was = drive_.enabled[i];
          drive_.enabled[i] = dc_dc && (s.pwm_active & (1u << i)) != 0 && s.pos_ctrl == 1;
          // A channel switched on holds where it is rather than jumping to an old set point.
          if (drive_.enabled[i] && !was) drive_.target_ticks[i] = position_ticks_[i];
        }
      }
      [[fallthrough]];
    }
    case Command::kGetControllerState:
      reply(encodeControllerState(idx, command, stats_.state));
      break;
    case Command::kSetEncoderScalings: {
      EncoderScalings s;
      if (decodeEncoderScalings(frame, s)) scalings_ = s;
      [[fallthrough]];
    }
    case Command::kGetEncoderScalings: reply(encodeEncoderScalings(idx, command, scalings_)); break;
    case Command::kGetFirmwareInfo: {
      FirmwareInfo info;
      info.version_major = config_.firmware_major;
      info.version_minor = config_.firmware_minor;
      const char text[] = "hil SVH emulator";
      std::memcpy(info.text.data(), text, sizeof(text));
      reply(encodeFirmwareInfo(idx, info));
      break;
    }
  }
}

// Called with mutex_ held.
void SvhEmulator::reply(const Frame& frame) {
  std::array<std::uint8_t, 256 + kFrameSize> out{};
  std::size_t n = 0;
  // Garbage: a fixed byte pattern that never contains the first sync byte 0x4C, so the
  // driver's parser skips each byte as garbage.
  while (garbage_pending_ > 0 && n < 256) {
    std::uint8_t b = static_cast<std::uint8_t>(0x11u + 37u * static_cast<unsigned>(n));
    if (b == kSync0) b = 0x5A;
    out[n++] = b;
    --garbage_pending_;
  }
  const std::size_t size = encodeFrame(frame, std::span<std::uint8_t>(out).subspan(n));
  if (size == 0) return;
  if (bad_checksum_pending_ > 0) {
    --bad_checksum_pending_;
    out[n + size - 2] = static_cast<std::uint8_t>(out[n + size - 2] + 1);
  }
  n += size;
  if (master_fd_ < 0) return;
  const ssize_t w = ::write(master_fd_, out.data(), n);
  if (w != static_cast<ssize_t>(n)) {
    ++stats_.write_errors;
  } else {
    ++stats_.replies_sent;
  }
}

}  // namespace hil::drivers::svh
