#include "drivers/smp/smp_hand.hpp"
#include "drivers/monotonic_clock.hpp"

#include <time.h>
#include <unistd.h>

#include <algorithm>
#include <cmath>
#include <limits>
#include <stdexcept>
#include <utility>

namespace hil::drivers {

namespace {

constexpr const char* kClosed = "CAN transport closed";
constexpr const char* kNotOpen = "CAN transport is not open";
constexpr const char* kNoState = "no state from module";
constexpr const char* kModuleError = "module reports an error";
constexpr float kNoTarget = std::numeric_limits<float>::quiet_NaN();
// Reference runs: poll a state this often [ns].
constexpr TimeNs kReferencePoll = 10'000'000;

}  // namespace

SmpHand::SmpHand(std::string name, SmpHandConfig config)
    : Hand(std::move(name)), config_(std::move(config)) {}

SmpHand::~SmpHand() { shutdown(); }

HandChannelInfo SmpHand::channel(std::size_t index) const noexcept {
  if (index >= smp::kSihChannels) return {};
  const smp::ChannelSpec& s = smp::kSihChannelSpecs[index];
  return {s.name, s.position_max_rad, s.current_limit_A};
}

const SmpCounters& SmpHand::counters() const noexcept {
  counters_.parser = parser_.counters();
  return counters_;
}

std::string SmpHand::moduleName(std::size_t index) const {
  return "module " + std::to_string(uri_.first_module + index) + " (" +
         std::string(smp::kSihChannelSpecs[index].name) + ")";
}

void SmpHand::fail(const std::string& what) const {
  throw ConfigurationError("'" + config_.uri + "': " + what);
}

// ---------------------------------------------------------------------------------------------
// Off the loop

void SmpHand::onConfigure() {
  // The descriptor is the driver's from here on, whatever happens.
  const int fd = std::exchange(config_.transport_fd, -1);
  smp::CanTransport adopted;
  if (fd >= 0) {
    try {
      adopted = smp::CanTransport::adopt(fd);
    } catch (const std::exception& e) {
      throw ConfigurationError("'" + config_.uri + "': " + e.what());
    }
  }
  const smp::HandUriParse parsed = smp::parseHandUri(config_.uri, smp::kSihChannels);
  if (!parsed.ok) throw ConfigurationError(parsed.error);
  if (config_.timeout <= 0 || config_.reply_wait <= 0 || config_.retries < 1) {
    throw ConfigurationError("'" + config_.uri +
                             "': timeout, reply_wait and retries must be positive");
  }
  uri_ = parsed.uri;
  timeout_ =
      uri_.timeout_ms > 0 ? static_cast<TimeNs>(uri_.timeout_ms) * 1'000'000 : config_.timeout;
  if (adopted.isOpen()) {
    transport_ = std::move(adopted);
  } else {
    try {
      transport_ = uri_.transport == smp::HandUri::Transport::kUnix
                       ? smp::CanTransport::connectUnix(uri_.socket_path)
                       : smp::CanTransport::openSocketCan(uri_.interface, uri_.first_module,
                                                          smp::kSihChannels);
    } catch (const std::exception& e) {
      throw ConfigurationError("'" + config_.uri + "': " + e.what());
    }
  }
  parser_ = smp::FrameParser(smp::Origin::kModule, uri_.first_module, smp::kSihChannels);
  closed_ = false;
  referenced_ = false;
  streaming_ = false;
  modules_ = {};
  try {
    for (std::size_t i = 0; i < smp::kSihChannels; ++i) {
      const auto id = static_cast<std::uint8_t>(uri_.first_module + i);
      (void)request(smp::makeCommand(id, smp::Command::kAck), "CMD_ACK");
      (void)request(smp::makeGetState(id, 0.0F, smp::kStreamMode), "GET_STATE");
    }
    if (config_.reference_on_configure) referenceModules();
    startStreams();
  } catch (...) {
    transport_.close();
    throw;
  }
}

void SmpHand::onActivate() {
  if (!transport_.isOpen()) throw ConfigurationError("'" + config_.uri + "': " + kNotOpen);
  if (!referenced_) referenceModules();
  if (!streaming_) startStreams();
  // A state streamed after this instant: at most one period old.
  waitFreshStates("state at activation",
                  monotonicNs() - static_cast<TimeNs>(uri_.period_ms) * 1'000'000);
  // Hold where the hand is: never resume a stale set point.
  for (std::size_t i = 0; i < smp::kSihChannels; ++i) {
    const auto id = static_cast<std::uint8_t>(uri_.first_module + i);
    const float hold = std::max(0.0F, modules_[i].state.position_deg);
    (void)request(smp::makeMovePos(id, hold), "MOVE_POS (hold)");
    modules_[i].sent_deg = hold;
    modules_[i].last_command = monotonicNs();
  }
}

void SmpHand::onShutdown() noexcept {
  if (transport_.isOpen() && !closed_) {
    // End the streams (period 0: one last state), best effort, never blocks.
    for (std::size_t i = 0; i < smp::kSihChannels; ++i) {
      (void)sendMessage(smp::makeGetState(static_cast<std::uint8_t>(uri_.first_module + i), 0.0F,
                                          smp::kStreamMode));
    }
  }
  transport_.close();
  // Never configured: the descriptor handed over is still ours to close.
  if (config_.transport_fd >= 0) ::close(std::exchange(config_.transport_fd, -1));
}

void SmpHand::sendBlocking(const smp::Message& message) {
  std::array<can_frame, smp::kMaxFrames> frames{};
  const std::size_t n = smp::encodeMessage(message, frames);
  if (n == 0) fail("cannot encode a message");
  const TimeNs deadline = monotonicNs() + config_.reply_wait;
  for (std::size_t k = 0; k < n;) {
    const smp::IoResult r = transport_.send(frames[k]);
    if (r == smp::IoResult::kOk) {
      ++counters_.frames_sent;
      ++k;
      continue;
    }
    if (r == smp::IoResult::kClosed) {
      closed_ = true;
      fail(kClosed);
    }
    if (r == smp::IoResult::kError) {
      ++counters_.io_errors;
      fail("cannot send on the CAN transport");
    }
    ++counters_.tx_blocked;
    if (monotonicNs() > deadline) fail("CAN transport does not take frames (timed out)");
    sleepNs(100'000);
  }
}

smp::Message SmpHand::request(const smp::Message& message, const char* what) {
  const std::size_t index = static_cast<std::size_t>(message.module - uri_.first_module);
  for (int attempt = 0; attempt < config_.retries; ++attempt) {
    awaited_module_ = message.module;
    awaited_command_ = message.command();
    awaited_found_ = false;
    sendBlocking(message);
    const TimeNs deadline = monotonicNs() + config_.reply_wait;
    while (!awaited_found_ && !closed_) {
      const TimeNs left = deadline - monotonicNs();
      if (left <= 0) break;
      (void)transport_.waitReadable(
          static_cast<int>(std::min<TimeNs>((left + 999'999) / 1'000'000, 100)));
      drain(monotonicNs());
    }
    awaited_module_ = -1;
    if (closed_) fail(std::string(kClosed) + " during " + what + " to " + moduleName(index));
    if (awaited_found_) {
      std::uint8_t command = 0;
      std::uint8_t code = 0;
      if (smp::decodeFailure(awaited_reply_, command, code)) {
        fail(std::string(what) + " refused by " + moduleName(index) + ": error 0x" +
             [](unsigned v) {
               const char* hex = "0123456789ABCDEF";
               return std::string{hex[(v >> 4) & 0xF], hex[v & 0xF]};
             }(code) +
             " (" + std::string(smp::toString(static_cast<smp::ErrorCode>(code))) + ")");
      }
      return awaited_reply_;
    }
  }
  fail("no reply to " + std::string(what) + " from " + moduleName(index) + " after " +
       std::to_string(config_.retries) + " attempt(s) of " +
       std::to_string(config_.reply_wait / 1'000'000) + " ms");
}

void SmpHand::referenceModules() {
  referenced_ = false;
  for (const std::uint8_t i : smp::kReferenceOrder) {
    const auto id = static_cast<std::uint8_t>(uri_.first_module + i);
    if (!config_.always_reference && (modules_[i].state.flags & smp::kFlagReferenced) != 0)
      continue;
    (void)request(smp::makeCommand(id, smp::Command::kReference), "CMD_REFERENCE");
    const TimeNs deadline = monotonicNs() + config_.reference_timeout;
    while (true) {
      sleepNs(kReferencePoll);
      (void)request(smp::makeGetState(id, 0.0F, smp::kStreamMode), "GET_STATE (referencing)");
      const std::uint8_t f = modules_[i].state.flags;
      if ((f & smp::kFlagError) != 0) {
        fail("reference run of " + moduleName(i) + " ended in error 0x" +
             std::to_string(modules_[i].state.error));
      }
      if ((f & smp::kFlagReferenced) != 0 && (f & smp::kFlagMoving) == 0) break;
      if (monotonicNs() > deadline) {
        fail("reference run of " + moduleName(i) + " did not finish within " +
             std::to_string(config_.reference_timeout / 1'000'000) + " ms");
      }
    }
  }
  referenced_ = true;
}

void SmpHand::startStreams() {
  const float period_s = static_cast<float>(static_cast<double>(uri_.period_ms) / 1000.0);
  const TimeNs t0 = monotonicNs();  // the reply to each request is the stream's first state
  for (std::size_t i = 0; i < smp::kSihChannels; ++i) {
    const auto id = static_cast<std::uint8_t>(uri_.first_module + i);
    (void)request(smp::makeGetState(id, period_s, smp::kStreamMode), "GET_STATE (stream)");
  }
  streaming_ = true;
  last_restart_ = monotonicNs();
  waitFreshStates("first streamed state", t0);
}

void SmpHand::waitFreshStates(const char* what, TimeNs t0) {
  const TimeNs deadline = monotonicNs() + config_.reply_wait * config_.retries;
  while (true) {
    drain(monotonicNs());
    if (closed_) fail(std::string(kClosed) + " waiting for the " + what);
    bool all = true;
    for (const Module& m : modules_) all = all && m.have_state && m.last_state >= t0;
    if (all) return;
    if (monotonicNs() > deadline) {
      for (std::size_t i = 0; i < smp::kSihChannels; ++i) {
        if (!(modules_[i].have_state && modules_[i].last_state >= t0)) {
          fail("no " + std::string(what) + " from " + moduleName(i));
        }
      }
    }
    (void)transport_.waitReadable(5);
  }
}

void SmpHand::acknowledgeErrors() {
  if (!transport_.isOpen() || closed_)
    throw ConfigurationError("'" + config_.uri + "': " + kClosed);
  for (std::size_t i = 0; i < smp::kSihChannels; ++i) {
    (void)request(
        smp::makeCommand(static_cast<std::uint8_t>(uri_.first_module + i), smp::Command::kAck),
        "CMD_ACK");
    modules_[i].error_latched = false;
  }
  resetTargets();
}

// ---------------------------------------------------------------------------------------------
// Either side of the loop (noexcept, no allocation)

void SmpHand::resetTargets() noexcept {
  for (Module& m : modules_) m.sent_deg = kNoTarget;
}

bool SmpHand::sendMessage(const smp::Message& message) noexcept {
  if (!transport_.isOpen() || closed_) return false;
  std::array<can_frame, smp::kMaxFrames> frames{};
  const std::size_t n = smp::encodeMessage(message, frames);
  for (std::size_t k = 0; k < n; ++k) {
    const smp::IoResult r = transport_.send(frames[k]);
    if (r == smp::IoResult::kOk) {
      ++counters_.frames_sent;
      continue;
    }
    if (r == smp::IoResult::kClosed) closed_ = true;
    if (r == smp::IoResult::kError) ++counters_.io_errors;
    if (r == smp::IoResult::kWouldBlock) ++counters_.tx_blocked;
    // A fragmented message cut here is completed by nobody: the module discards it (a START
    // or a single frame resets its reassembly). The loop only sends single-frame messages.
    return false;
  }
  return n > 0;
}

void SmpHand::drain(TimeNs t_now) noexcept {
  if (!transport_.isOpen()) return;
  can_frame frame{};
  smp::Message message;
  for (std::size_t k = 0; k < kMaxFramesPerRead; ++k) {
    const smp::IoResult r = transport_.receive(frame);
    if (r == smp::IoResult::kWouldBlock) return;
    if (r == smp::IoResult::kClosed) {
      closed_ = true;
      return;
    }
    if (r == smp::IoResult::kBadSize) {
      ++counters_.bad_size;
      continue;
    }
    if (r == smp::IoResult::kError) {
      ++counters_.io_errors;
      return;
    }
    ++counters_.frames_received;
    if (parser_.feed(frame, message) == smp::FeedResult::kMessage) accept(message, t_now);
  }
}

void SmpHand::accept(const smp::Message& m, TimeNs t_now) noexcept {
  const std::size_t i = static_cast<std::size_t>(m.module - uri_.first_module);
  if (i >= smp::kSihChannels) return;  // the parser only passes our modules
  Module& mod = modules_[i];
  const std::uint8_t command = m.command();
  if (awaited_module_ == m.module && command == awaited_command_ &&
      m.origin == smp::Origin::kModule) {
    awaited_found_ = true;
    awaited_reply_ = m;
  }
  std::uint8_t failed = 0;
  std::uint8_t code = 0;
  if (m.origin == smp::Origin::kDiagnosis ||
      command == static_cast<std::uint8_t>(smp::Command::kError)) {
    if (smp::decodeFailure(m, failed, code)) {
      ++counters_.error_impulses;
      counters_.last_error_module = m.module;
      counters_.last_failed_command = failed;
      counters_.last_error_code = code;
      mod.error_latched = true;
      mod.state.error = code;
    } else {
      ++counters_.other_messages;
    }
    return;
  }
  if (command == static_cast<std::uint8_t>(smp::Command::kGetState)) {
    if (smp::decodeState(m, smp::kStreamMode, mod.state)) {
      ++counters_.states;
      mod.have_state = true;
      mod.last_state = t_now;
      mod.error_latched = false;  // the state's own error bit says what holds now
      return;
    }
    if (smp::decodeFailure(m, failed, code)) {
      ++counters_.failures;
      counters_.last_error_module = m.module;
      counters_.last_failed_command = failed;
      counters_.last_error_code = code;
      return;
    }
    ++counters_.bad_state;
    return;
  }
  float time_s = 0;
  if (smp::decodeMovePosReply(m, time_s)) {
    ++counters_.move_replies;
    return;
  }
  if (m.d_len == 3 && m.body[1] == 'O' && m.body[2] == 'K') {
    ++counters_.ok_replies;
    return;
  }
  if (smp::decodeFailure(m, failed, code)) {
    ++counters_.failures;
    counters_.last_error_module = m.module;
    counters_.last_failed_command = failed;
    counters_.last_error_code = code;
    if (failed == static_cast<std::uint8_t>(smp::Command::kMovePos)) mod.sent_deg = kNoTarget;
    return;
  }
  ++counters_.other_messages;
}

Status SmpHand::connectionStatus(TimeNs t) noexcept {
  if (!transport_.isOpen()) return Status::Disconnected(kNotOpen);
  if (closed_) return Status::Disconnected(kClosed);
  bool stale = false;
  bool error = false;
  for (const Module& m : modules_) {
    stale = stale || !m.have_state || t - m.last_state > timeout_;
    error = error || m.error_latched || (m.state.flags & smp::kFlagError) != 0;
  }
  if (stale) {
    if (streaming_ && t - last_restart_ >= timeout_) {
      // A module that lost power forgot its stream: ask again (as the RDT driver re-starts).
      const float period_s = static_cast<float>(static_cast<double>(uri_.period_ms) / 1000.0);
      for (std::size_t i = 0; i < smp::kSihChannels; ++i) {
        if (t - modules_[i].last_state > timeout_) {
          (void)sendMessage(smp::makeGetState(static_cast<std::uint8_t>(uri_.first_module + i),
                                              period_s, smp::kStreamMode));
        }
      }
      ++counters_.restarts;
      last_restart_ = t;
    }
    return Status::Disconnected(kNoState);
  }
  if (error) return Status::Fault(kModuleError);
  return Status::Ok();
}

Status SmpHand::doRead(TimeNs /*now*/, HandState& state) {
  const TimeNs t = monotonicNs();
  drain(t);
  state.channel_count = static_cast<std::uint8_t>(smp::kSihChannels);
  bool homed = referenced_;
  TimeNs newest = 0;
  for (std::size_t i = 0; i < smp::kSihChannels; ++i) {
    const Module& m = modules_[i];
    const bool ref = (m.state.flags & smp::kFlagReferenced) != 0;
    homed = homed && ref;
    // Angles from the referenced zero (open), clamped >= 0 as the Hand interface measures them.
    state.position[i] =
        ref ? std::max(0.0, static_cast<double>(m.state.position_deg) / smp::kDegPerRad) : 0.0;
    state.current[i] = static_cast<double>(m.state.current_A);
    newest = std::max(newest, m.last_state);
  }
  state.homed = homed;
  state.time = newest;
  return connectionStatus(t);
}

Status SmpHand::doWrite(TimeNs /*now*/, const HandCommand& command) {
  const TimeNs t = monotonicNs();
  if (transport_.isOpen() && !closed_) {
    for (std::size_t i = 0; i < smp::kSihChannels; ++i) {
      Module& m = modules_[i];
      const auto target = static_cast<float>(command.position_d[i] * smp::kDegPerRad);
      const bool changed = !(static_cast<double>(std::fabs(target - m.sent_deg)) <=
                             config_.deadband_deg);  // NaN: yes
      if (!changed || t - m.last_command < config_.min_command_interval) continue;
      if (sendMessage(smp::makeMovePos(static_cast<std::uint8_t>(uri_.first_module + i), target))) {
        m.sent_deg = target;
        m.last_command = t;
      }
    }
  }
  return connectionStatus(t);
}

Status SmpHand::fastStop() noexcept {
  if (!transport_.isOpen() || closed_) return Status::Disconnected(kClosed);
  bool all = true;
  for (std::size_t i = 0; i < smp::kSihChannels; ++i) {
    all = sendMessage(smp::makeCommand(static_cast<std::uint8_t>(uri_.first_module + i),
                                       smp::Command::kFastStop)) &&
          all;
  }
  if (closed_) return Status::Disconnected(kClosed);
  return all ? Status::Ok() : Status::Fault("fast stop could not be sent to every module");
}

}  // namespace hil::drivers
