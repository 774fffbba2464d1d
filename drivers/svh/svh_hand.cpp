#include "drivers/svh/svh_hand.hpp"
#include "drivers/monotonic_clock.hpp"

#include "drivers/svh/svh_uri.hpp"

#include <fcntl.h>
#include <poll.h>
#include <termios.h>
#include <time.h>
#include <unistd.h>

#include <algorithm>
#include <cerrno>
#include <cmath>
#include <cstdlib>
#include <cstring>
#include <string_view>
#include <utility>

namespace hil::drivers {

namespace {

int pollMs(TimeNs remaining) noexcept {
  if (remaining <= 0) return 0;
  return static_cast<int>(std::min<TimeNs>((remaining + 999'999) / 1'000'000, 1000));
}

constexpr const char* kNoReply = "no reply from hand";
constexpr const char* kHungUp = "serial device hung up";
constexpr const char* kClosed = "serial device is not open";
// Bounds one drain: 16 reads of 1 KiB, about 227 frames.
constexpr int kMaxReadsPerDrain = 16;
// Homing drives toward direction * this [ticks] (devices.md: "toward +-1e6 ticks").
constexpr std::int32_t kHomingTarget = 1'000'000;
// Idle reached when within this of it [ticks].
constexpr std::int32_t kIdleTolerance = 1000;

}  // namespace

SvhHand::SvhHand(std::string name, SvhHandConfig config)
    : Hand(std::move(name)), config_(std::move(config)) {}

SvhHand::~SvhHand() { shutdown(); }

HandChannelInfo SvhHand::channel(std::size_t index) const noexcept {
  if (index >= svh::kChannels) return {};
  const svh::ChannelSpec& s = svh::kChannelSpecs[index];
  return {s.name, s.position_max_rad, static_cast<double>(s.current_limit_mA) * 1e-3};
}

const SvhCounters& SvhHand::counters() const noexcept {
  counters_.parser = parser_.counters();
  return counters_;
}

// ---------------------------------------------------------------------------------------------
// Off the loop

void SvhHand::onConfigure() {
  const svh::SvhUriParse parsed = svh::parseSvhUri(config_.uri);
  if (!parsed.ok) throw ConfigurationError(parsed.error);
  if (config_.timeout <= 0 || config_.reply_wait <= 0 || config_.retries < 1) {
    throw ConfigurationError("timeout, reply_wait and retries must be positive");
  }
  path_ = parsed.path;
  try {
    openDevice();
    const svh::Frame info =
        request(svh::makeRequest(nextIndex(), svh::Command::kGetFirmwareInfo), "firmware info");
    if (!svh::decodeFirmwareInfo(info, firmware_)) {
      throw ConfigurationError("short firmware info reply from '" + path_ + "'");
    }
    // Enable sequence (SVHController): clear faults, switch on the DC-DC converter and all
    // channels, then the position and current controllers. Each step is one full state.
    svh::ControllerState state;
    state.pwm_fault = svh::kClearFaults;
    state.pwm_otw = svh::kClearFaults;
    (void)request(svh::encodeControllerState(nextIndex(), svh::Command::kSetControllerState, state),
                  "clear faults");
    state.pwm_reset = svh::kDcDcBit | svh::kAllChannelsMask;
    state.pwm_active = svh::kDcDcBit | svh::kAllChannelsMask;
    (void)request(svh::encodeControllerState(nextIndex(), svh::Command::kSetControllerState, state),
                  "enable channels");
    state.pos_ctrl = 1;
    state.cur_ctrl = 1;
    (void)request(svh::encodeControllerState(nextIndex(), svh::Command::kSetControllerState, state),
                  "enable controllers");
    waitFeedback("feedback");
    if (config_.home_on_configure) home();
  } catch (...) {
    closeDevice();
    throw;
  }
}

void SvhHand::onActivate() {
  if (fd_ < 0) throw ConfigurationError(kClosed);
  if (!homed_) home();
  waitFeedback("feedback at activation");
  // Hold where the hand is: never resume a stale set point.
  for (std::size_t i = 0; i < svh::kChannels; ++i) {
    target_ticks_[i] =
        std::clamp(feedback_.position_ticks[i], limits_[i].min_ticks, limits_[i].max_ticks);
  }
  (void)request(svh::encodeTargetAll(nextIndex(), target_ticks_), "hold targets");
  hung_up_ = false;
}

void SvhHand::onShutdown() noexcept {
  if (fd_ >= 0) {
    // Disable all channels: only pwm_fault = pwm_otw = 0x001F. Best effort, never blocks.
    svh::ControllerState off;
    off.pwm_fault = svh::kClearFaults;
    off.pwm_otw = svh::kClearFaults;
    tx_size_ = tx_sent_ = 0;
    (void)sendFrame(
        svh::encodeControllerState(nextIndex(), svh::Command::kSetControllerState, off));
  }
  closeDevice();
}

void SvhHand::openDevice() {
  fd_ = ::open(path_.c_str(), O_RDWR | O_NOCTTY | O_NONBLOCK | O_CLOEXEC);
  if (fd_ < 0) {
    throw ConfigurationError("cannot open serial device '" + path_ + "': " + std::strerror(errno));
  }
  termios tio{};
  if (::tcgetattr(fd_, &tio) != 0) {
    throw ConfigurationError("'" + path_ + "' is not a serial device: " + std::strerror(errno));
  }
  // Raw 8N1, no flow control, reads return at once (the fd is non-blocking as well).
  ::cfmakeraw(&tio);
  tio.c_cflag &= ~static_cast<tcflag_t>(PARENB | CSTOPB | CSIZE | CRTSCTS);
  tio.c_cflag |= CS8 | CLOCAL | CREAD;
  tio.c_iflag &= ~static_cast<tcflag_t>(IXON | IXOFF | IXANY);
  tio.c_cc[VMIN] = 0;
  tio.c_cc[VTIME] = 0;
  if (::cfsetispeed(&tio, B921600) != 0 || ::cfsetospeed(&tio, B921600) != 0 ||
      ::tcsetattr(fd_, TCSANOW, &tio) != 0) {
    throw ConfigurationError("cannot set 921600 baud 8N1 raw on '" + path_ +
                             "': " + std::strerror(errno));
  }
  (void)::tcflush(fd_, TCIOFLUSH);
  parser_.reset();
  tx_size_ = tx_sent_ = 0;
  hung_up_ = false;
  have_feedback_ = false;
}

void SvhHand::sendBlocking(const svh::Frame& frame) {
  const TimeNs deadline = monotonicNs() + config_.reply_wait;
  while (!sendFrame(frame)) {
    if (hung_up_) throw ConfigurationError(std::string(kHungUp) + " ('" + path_ + "')");
    const TimeNs left = deadline - monotonicNs();
    if (left <= 0) throw ConfigurationError("cannot write to '" + path_ + "' (timed out)");
    pollfd p{fd_, POLLOUT, 0};
    (void)::poll(&p, 1, pollMs(left));
  }
  // Finish the frame: the caller waits for its reply.
  while (!flushTx()) {
    if (hung_up_) throw ConfigurationError(std::string(kHungUp) + " ('" + path_ + "')");
    if (monotonicNs() > deadline) {
      throw ConfigurationError("cannot write to '" + path_ + "' (timed out)");
    }
    pollfd p{fd_, POLLOUT, 0};
    (void)::poll(&p, 1, 1);
  }
}

svh::Frame SvhHand::request(const svh::Frame& frame, const char* what) {
  svh::Frame f = frame;
  for (int attempt = 0; attempt < config_.retries; ++attempt) {
    awaited_address_ = f.address;
    awaited_index_ = f.index;
    awaited_found_ = false;
    sendBlocking(f);
    const TimeNs deadline = monotonicNs() + config_.reply_wait;
    while (!awaited_found_) {
      const TimeNs left = deadline - monotonicNs();
      if (left <= 0) break;
      pollfd p{fd_, POLLIN, 0};
      (void)::poll(&p, 1, pollMs(left));
      drain(monotonicNs());
      if (hung_up_) break;
    }
    awaited_address_ = -1;
    if (awaited_found_) return awaited_reply_;
    if (hung_up_) break;
    f.index = nextIndex();  // a retry is a new packet
  }
  throw ConfigurationError(std::string("no reply to ") + what + " from '" + path_ + "' after " +
                           std::to_string(config_.retries) + " attempt(s) of " +
                           std::to_string(config_.reply_wait / 1'000'000) + " ms");
}

void SvhHand::waitFeedback(const char* what) {
  const svh::Frame reply =
      request(svh::makeRequest(nextIndex(), svh::Command::kGetFeedbackAll), what);
  if (!svh::decodeFeedbackAll(reply, feedback_)) {
    throw ConfigurationError(std::string("short reply to ") + what + " from '" + path_ + "'");
  }
}

void SvhHand::home() {
  homed_ = false;
  waitFeedback("feedback before homing");
  target_ticks_ = feedback_.position_ticks;  // everyone holds
  for (const std::uint8_t c : svh::kHomingOrder) homeChannel(c);
  homed_ = true;
}

void SvhHand::homeChannel(std::size_t c) {
  const svh::ChannelSpec& spec = svh::kChannelSpecs[c];
  const double threshold_mA = spec.home.reset_factor * static_cast<double>(spec.current_limit_mA);
  const TimeNs deadline = monotonicNs() + config_.homing_timeout;
  target_ticks_[c] = spec.home.direction * kHomingTarget;
  bool found = false;
  while (true) {
    const svh::Frame reply =
        request(svh::encodeTargetAll(nextIndex(), target_ticks_), "homing target");
    if (!svh::decodeFeedbackAll(reply, feedback_)) {
      throw ConfigurationError("short feedback while homing " + std::string(spec.name));
    }
    const std::int32_t position = feedback_.position_ticks[c];
    if (!found && std::abs(static_cast<double>(feedback_.current_mA[c])) > threshold_mA) {
      // The hard stop: soft limits and idle from here; then leave it for idle.
      found = true;
      limits_[c] = svh::softLimitsFrom(position, spec.home);
      target_ticks_[c] = limits_[c].idle_ticks;
    } else if (found && std::abs(position - limits_[c].idle_ticks) <= kIdleTolerance) {
      return;
    }
    if (monotonicNs() > deadline) {
      throw ConfigurationError(
          "homing " + std::string(spec.name) + " timed out after " +
          std::to_string(config_.homing_timeout / 1'000'000) + " ms (" +
          (found ? "idle position not reached"
                 : "no hard stop: current stayed below " + std::to_string(threshold_mA) + " mA") +
          ")");
    }
    sleepNs(config_.homing_period);
  }
}

// ---------------------------------------------------------------------------------------------
// Either side of the loop (noexcept, no allocation)

bool SvhHand::flushTx() noexcept {
  while (tx_sent_ < tx_size_) {
    const ssize_t w = ::write(fd_, tx_.data() + tx_sent_, tx_size_ - tx_sent_);
    if (w > 0) {
      if (static_cast<std::size_t>(w) < tx_size_ - tx_sent_) ++counters_.tx_incomplete;
      tx_sent_ += static_cast<std::size_t>(w);
      continue;
    }
    if (w < 0 && (errno == EAGAIN || errno == EWOULDBLOCK || errno == EINTR)) return false;
    ++counters_.io_errors;
    if (w < 0 && (errno == EIO || errno == ENXIO || errno == EBADF)) hung_up_ = true;
    tx_size_ = tx_sent_ = 0;  // the frame is lost
    return false;
  }
  tx_size_ = tx_sent_ = 0;
  return true;
}

bool SvhHand::sendFrame(const svh::Frame& frame) noexcept {
  if (fd_ < 0) return false;
  if (!flushTx()) {
    ++counters_.tx_skipped;
    return false;
  }
  const std::size_t n = svh::encodeFrame(frame, tx_);
  if (n == 0) return false;
  tx_size_ = n;
  tx_sent_ = 0;
  last_send_ = monotonicNs();
  ++counters_.frames_sent;
  (void)flushTx();  // whatever the tty did not take goes first next time
  return true;
}

void SvhHand::drain(TimeNs t_now) noexcept {
  if (fd_ < 0) return;
  for (int k = 0; k < kMaxReadsPerDrain; ++k) {
    const ssize_t n = ::read(fd_, rx_.data(), rx_.size());
    if (n > 0) {
      parser_.feed(std::span<const std::uint8_t>(rx_.data(), static_cast<std::size_t>(n)),
                   [this, t_now](const svh::Frame& f) { accept(f, t_now); });
      if (static_cast<std::size_t>(n) < rx_.size()) return;
      continue;
    }
    // n == 0: nothing pending (raw mode, VMIN = VTIME = 0) or a hung-up line; the write side
    // and the timeout tell those apart.
    if (n < 0 && errno != EAGAIN && errno != EWOULDBLOCK && errno != EINTR) {
      ++counters_.io_errors;
      if (errno == EIO || errno == ENXIO || errno == EBADF) hung_up_ = true;
    }
    return;
  }
}

void SvhHand::accept(const svh::Frame& frame, TimeNs t_now) noexcept {
  if (awaited_address_ >= 0 && frame.address == awaited_address_ && frame.index == awaited_index_) {
    awaited_found_ = true;
    awaited_reply_ = frame;
  }
  const std::uint8_t code = frame.command();
  if (code == static_cast<std::uint8_t>(svh::Command::kGetFeedbackAll) ||
      code == static_cast<std::uint8_t>(svh::Command::kSetTargetAll)) {
    if (!svh::decodeFeedbackAll(frame, feedback_)) {
      ++counters_.short_payload;
      return;
    }
    ++counters_.feedback_received;
    have_feedback_ = true;
    last_valid_ = t_now;
    state_time_ = t_now;
    return;
  }
  ++counters_.other_replies;
}

void SvhHand::closeDevice() noexcept {
  if (fd_ >= 0) ::close(fd_);
  fd_ = -1;
  tx_size_ = tx_sent_ = 0;
}

Status SvhHand::doRead(TimeNs /*now*/, HandState& state) {
  if (fd_ < 0) return Status::Disconnected(kClosed);
  const TimeNs t = monotonicNs();
  drain(t);
  if (t - last_send_ >= config_.feedback_poll_interval) {
    (void)sendFrame(svh::makeRequest(nextIndex(), svh::Command::kGetFeedbackAll));
  }
  state.channel_count = static_cast<std::uint8_t>(svh::kChannels);
  state.homed = homed_;
  state.time = state_time_;
  for (std::size_t i = 0; i < svh::kChannels; ++i) {
    state.position[i] = homed_ ? svh::ticksToRad(feedback_.position_ticks[i], limits_[i],
                                                 svh::kChannelSpecs[i].home)
                               : 0.0;
    state.current[i] = static_cast<double>(feedback_.current_mA[i]) * 1e-3;
  }
  if (hung_up_) return Status::Disconnected(kHungUp);
  if (!have_feedback_ || t - last_valid_ > config_.timeout) return Status::Disconnected(kNoReply);
  return Status::Ok();
}

Status SvhHand::doWrite(TimeNs /*now*/, const HandCommand& command) {
  if (fd_ < 0) return Status::Disconnected(kClosed);
  for (std::size_t i = 0; i < svh::kChannels; ++i) {
    target_ticks_[i] =
        svh::radToTicks(command.position_d[i], limits_[i], svh::kChannelSpecs[i].home);
  }
  const TimeNs t = monotonicNs();
  if (t - last_send_ >= config_.min_command_interval) {
    (void)sendFrame(svh::encodeTargetAll(nextIndex(), target_ticks_));
  }
  if (hung_up_) return Status::Disconnected(kHungUp);
  if (!have_feedback_ || t - last_valid_ > config_.timeout) return Status::Disconnected(kNoReply);
  return Status::Ok();
}

}  // namespace hil::drivers
