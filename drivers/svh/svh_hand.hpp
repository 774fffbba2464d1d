// SvhHand: the Schunk SVH five-finger hand (9 channels) over its binary serial protocol
// (svh_protocol.hpp; 921600 baud 8N1, no flow control, via a USB-serial dongle).
//
// URI: svh://<device path>, e.g. "svh:///dev/ttyUSB0" (everything after "svh://" is the path).
//
// Lifecycle:
//   configure  opens the device (O_NONBLOCK, raw termios, 921600 baud 8N1), asks for the
//              firmware info (bounded wait, retried), runs the enable sequence (clear faults
//              pwm_fault = pwm_otw = 0x001F; pwm_reset = pwm_active = 0x0200 | 0x01FF;
//              pos_ctrl = cur_ctrl = 1) and, unless `home_on_configure` is off, homes every
//              channel (below). Throws ConfigurationError naming the device on any failure.
//   activate   homes first if configure did not; reads the feedback (bounded wait) and holds
//              the measured positions, so a stale set point is never resumed.
//   deactivate keeps the hand holding its last target (nothing is sent).
//   shutdown   sends the disable state (only pwm_fault = pwm_otw = 0x001F) and closes.
//
// Homing (off the loop), per channel in kHomingOrder: drive toward direction * 1e6 ticks until
// |current| > reset_factor * current limit (the hard stop), take soft limits and idle from the
// hard stop's encoder reading (softLimitsFrom), drive to idle (within 1000 ticks), bounded by
// `homing_timeout` per channel. The other channels hold (homed ones at idle).
//
// read()/write() (real-time: no allocation, no blocking call, no exception):
//   write() converts each channel's position_d [rad] to ticks (radToTicks: the home settings'
//   direction, offsets and range; saturated to the soft limits, since the URDF upper limits
//   exceed the ranges by up to 0.5 %) and sends one set-targets-all frame (not more often than
//   `min_command_interval`; a frame the tty could not take whole is finished first).
//   read() drains the device (read() into a fixed buffer, bounded), parses, and keeps the
//   newest feedback (positions in rad from the soft stop, currents in A). When nothing was sent
//   for `feedback_poll_interval` it sends a get-feedback-all, so an inactive hand still reports.
//   No valid feedback for `timeout` (100 ms), or a hung-up device -> kDisconnected.
//
// Time: feedback carries no time stamp; the state is stamped with CLOCK_MONOTONIC [ns] at the
// read() that received it. The timeout runs on the same clock, whatever `now` is passed.
// Not thread-safe: one thread calls read()/write() and the lifecycle.
#pragma once

#include <array>
#include <cstddef>
#include <cstdint>
#include <string>

#include "drivers/hand.hpp"
#include "drivers/svh/svh_protocol.hpp"

namespace hil::drivers {

struct SvhHandConfig {
  std::string uri;                                     ///< svh://<device path>
  TimeNs timeout{100'000'000};                         ///< no valid feedback -> kDisconnected [ns]
  TimeNs reply_wait{200'000'000};                      ///< configure: wait per request [ns]
  int retries{3};                                      ///< configure: attempts per request
  TimeNs homing_timeout{10'000'000'000};               ///< per channel [ns]
  TimeNs homing_period{2'000'000};                     ///< homing: one target frame per [ns]
  bool home_on_configure{true};                        ///< false: activate() homes
  TimeNs min_command_interval{svh::kFrameWireTimeNs};  ///< write(): frames at most this often
  TimeNs feedback_poll_interval{10'000'000};  ///< read(): poll feedback when idle this long
};

struct SvhCounters {
  std::uint64_t frames_sent{0};
  std::uint64_t feedback_received{0};  ///< feedback-all replies accepted
  std::uint64_t other_replies{0};      ///< valid replies that carry no all-channel feedback
  std::uint64_t short_payload{0};      ///< feedback replies too short to decode (dropped)
  std::uint64_t tx_incomplete{0};      ///< frames the tty took only in part (rest sent later)
  std::uint64_t tx_skipped{0};         ///< write() calls that sent nothing: backlog or EAGAIN
  std::uint64_t io_errors{0};          ///< read()/write() errors other than EAGAIN
  svh::ParserCounters parser;          ///< garbage, bad length, bad checksum
};

class SvhHand final : public Hand {
 public:
  SvhHand(std::string name, SvhHandConfig config);
  ~SvhHand() override;

  [[nodiscard]] std::size_t channelCount() const noexcept override { return svh::kChannels; }
  [[nodiscard]] HandChannelInfo channel(std::size_t index) const noexcept override;

  [[nodiscard]] const SvhCounters& counters() const noexcept;
  [[nodiscard]] bool homed() const noexcept { return homed_; }
  /// Soft limits found by homing (valid once homed()).
  [[nodiscard]] const svh::SoftLimits& softLimits(std::size_t channel) const noexcept {
    return limits_[channel < svh::kChannels ? channel : 0];
  }
  [[nodiscard]] const svh::FirmwareInfo& firmware() const noexcept { return firmware_; }
  /// The serial device path from the URI (valid after configure()).
  [[nodiscard]] const std::string& devicePath() const noexcept { return path_; }
  /// Targets last sent [ticks].
  [[nodiscard]] const std::array<std::int32_t, svh::kChannels>& targetTicks() const noexcept {
    return target_ticks_;
  }

 protected:
  void onConfigure() override;
  void onActivate() override;
  void onDeactivate() noexcept override {}
  void onShutdown() noexcept override;
  [[nodiscard]] Status doRead(TimeNs now, HandState& state) override;
  [[nodiscard]] Status doWrite(TimeNs now, const HandCommand& command) override;

 private:
  // Off the loop.
  void openDevice();
  void sendBlocking(const svh::Frame& frame);
  /// Sends `frame` and waits (bounded) for a reply with its address; retries. Throws.
  svh::Frame request(const svh::Frame& frame, const char* what);
  void home();
  void homeChannel(std::size_t channel);
  void waitFeedback(const char* what);
  // Either side of the loop.
  bool sendFrame(const svh::Frame& frame) noexcept;  // false: not sent (backlog, EAGAIN)
  bool flushTx() noexcept;                           // true: nothing left to send
  void drain(TimeNs t_now) noexcept;
  void accept(const svh::Frame& frame, TimeNs t_now) noexcept;
  void closeDevice() noexcept;
  std::uint8_t nextIndex() noexcept { return index_++; }

  SvhHandConfig config_;
  std::string path_;
  int fd_{-1};
  std::uint8_t index_{0};

  svh::StreamParser parser_;
  std::array<std::uint8_t, 1024> rx_{};
  std::array<std::uint8_t, svh::kFrameSize> tx_{};
  std::size_t tx_size_{0};  // bytes of tx_ still to send
  std::size_t tx_sent_{0};  // of which already sent

  svh::FirmwareInfo firmware_{};
  std::array<svh::SoftLimits, svh::kChannels> limits_{};
  bool homed_{false};
  std::array<std::int32_t, svh::kChannels> target_ticks_{};
  svh::FeedbackAll feedback_{};
  bool have_feedback_{false};
  bool hung_up_{false};
  // request(): the reply awaited (address and index) and whether it came.
  int awaited_address_{-1};
  std::uint8_t awaited_index_{0};
  bool awaited_found_{false};
  svh::Frame awaited_reply_{};

  TimeNs last_valid_{0};  // CLOCK_MONOTONIC of the newest feedback [ns]
  TimeNs last_send_{0};   // CLOCK_MONOTONIC of the newest frame sent [ns]
  TimeNs state_time_{0};
  mutable SvhCounters counters_;
};

}  // namespace hil::drivers
