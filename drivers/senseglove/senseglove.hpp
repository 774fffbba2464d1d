// SenseGloveT: the glove interface (drivers/glove.hpp) over SGCore's v1.x C++ API, for the
// SenseGlove DK1. A template over a bundle of SGCore's types (`Sg`, see sgcore_api.hpp), so this
// file includes nothing of SGCore: the real driver instantiates it with the SDK's types (built
// only when CMake finds SGCore), the tests with an API-shaped stand-in
// (tests/support/sgcore_shim/). SGCore calls used, each as SGCore v1 declares it:
//   DeviceList::SenseCommRunning()                  configure: SenseCom must run (it owns the
//                                                   serial port; SGCore reads its shared memory)
//   SenseGlove::GetSenseGlove(bool rightHanded, SenseGlove&)     configure
//   SenseGlove::GetSensorData(SG_SensorData&)       the worker, every poll_period
//   SenseGlove::SendHaptics(SG_FFBCmd(thumb, index, middle, ring, pinky))   on a brake change
//   SenseGlove::StopFeedback()                      deactivate, shutdown
//
// Why a worker thread: SG_SensorData holds std::vector<std::vector<float>>, so every
// GetSensorData allocates, and SendHaptics builds strings: neither belongs on the 1 kHz loop.
// The worker polls SGCore and keeps the newest GloveState; read() copies it under a try-lock
// (when the worker holds the lock, read() returns the copy it made last time), and write()
// stores the five brakes in one atomic byte that the worker sends when it changes. So read()
// and write() are real-time: noexcept at the boundary, no allocation, no blocking.
//
// Before asking SGCore for a glove, configure() checks that this process may open the glove's
// serial port (senseglove_uri.hpp): a user outside the dialout group otherwise sees only
// "no glove found". GloveState::time is the wall clock (CLOCK_MONOTONIC) when the worker got
// the sample; brake_engaged reports the brakes as last sent (the DK1 does not report them).
#pragma once

#include <unistd.h>

#include <array>
#include <atomic>
#include <cstdint>
#include <mutex>
#include <string>
#include <thread>
#include <vector>

#include "drivers/glove.hpp"
#include "drivers/monotonic_clock.hpp"
#include "drivers/senseglove/senseglove_mapping.hpp"
#include "drivers/senseglove/senseglove_uri.hpp"

namespace hil::drivers::senseglove {

struct SenseGloveConfig {
  std::string uri;                ///< senseglove://right|left[?port=...]
  int brake_level{kFfbLevelMax};  ///< SG_FFBCmd level of an engaged brake [%], 1..100
  TimeNs poll_period{2'000'000};  ///< how often the worker asks SGCore for data [ns]
  TimeNs timeout{500'000'000};    ///< no new sample for this long: read() is disconnected [ns]
  AccessFn access_fn{&::access};  ///< permission check of the serial port (tests inject one)
  std::vector<std::string> (*list_ports)(){&usbSerialPorts};  ///< ports to check without port=
};

template <typename Sg>
class SenseGloveT final : public Glove {
 public:
  /// @throws ConfigurationError for a malformed URI or a brake level outside 1..100.
  SenseGloveT(std::string name, SenseGloveConfig config)
      : Glove(std::move(name)), config_(std::move(config)) {
    const GloveUriParse parsed = parseGloveUri(config_.uri);
    if (!parsed.ok)
      throw ConfigurationError(this->name() + ": '" + config_.uri + "': " + parsed.error);
    if (config_.brake_level < 1 || config_.brake_level > kFfbLevelMax) {
      throw ConfigurationError(this->name() + ": brake_level must be in 1..100 %");
    }
    endpoint_ = parsed.endpoint;
  }
  ~SenseGloveT() override { stopWorker(); }

  /// Samples the worker got and SGCore refused or gave malformed (worker thread's counters).
  [[nodiscard]] std::uint64_t samples() const noexcept { return samples_.load(); }
  [[nodiscard]] std::uint64_t badSamples() const noexcept { return bad_samples_.load(); }
  [[nodiscard]] std::uint64_t hapticsSent() const noexcept { return haptics_sent_.load(); }

 protected:
  void onConfigure() override {
    const bool named = !endpoint_.port.empty();
    const SerialCheck serial =
        checkSerialAccess(named ? std::vector<std::string>{endpoint_.port} : config_.list_ports(),
                          named, config_.access_fn);
    if (!serial.ok) throw ConfigurationError(serial.error);
    if (!Sg::senseComRunning()) {
      throw ConfigurationError(
          "SenseCom is not running (SGCore reads the gloves through it): "
          "start SenseCom, then configure again");
    }
    if (!Sg::SenseGlove::GetSenseGlove(endpoint_.right_handed, glove_)) {
      throw ConfigurationError(std::string("SenseCom sees no ") +
                               (endpoint_.right_handed ? "right" : "left") +
                               "-handed SenseGlove: is it plugged in (or paired) and on?");
    }
    have_glove_ = true;
    brake_bits_.store(0);
    sent_bits_ = 0xFF;  // sends "all released" first
    stop_.store(false);
    worker_ = std::thread([this] { work(); });
  }

  void onActivate() override { brake_bits_.store(0); }
  void onDeactivate() noexcept override { brake_bits_.store(0); }  // the worker releases them
  void onShutdown() noexcept override {
    stopWorker();
    if (have_glove_) (void)glove_.StopFeedback();
  }

  [[nodiscard]] Status doRead(TimeNs /*now*/, controllers::GloveState& state) override {
    if (mutex_.try_lock()) {
      cache_ = shared_;
      cache_time_ = last_sample_wall_;
      mutex_.unlock();
    }
    state = cache_;
    if (cache_time_ == 0) return Status::Disconnected("no sample from the glove yet");
    if (monotonicNs() - cache_time_ > config_.timeout) {
      return Status::Disconnected("no new sample from the glove (SenseCom or USB gone?)");
    }
    return Status::Ok();
  }

  [[nodiscard]] Status doWrite(TimeNs /*now*/, const controllers::GloveCommand& command) override {
    std::uint8_t bits = 0;
    for (std::size_t f = 0; f < controllers::kFingers; ++f) {
      if (command.brake[f]) bits = static_cast<std::uint8_t>(bits | (1u << f));
    }
    brake_bits_.store(bits);
    return Status::Ok();
  }

 private:
  void stopWorker() noexcept {
    stop_.store(true);
    if (worker_.joinable()) worker_.join();
  }

  void work() {
    typename Sg::SensorData data;
    while (!stop_.load()) {
      const TimeNs started = monotonicNs();
      const std::uint8_t bits = brake_bits_.load();
      std::array<bool, controllers::kFingers> brakes{};
      for (std::size_t f = 0; f < controllers::kFingers; ++f) brakes[f] = (bits >> f) & 1u;
      if (bits != sent_bits_) {
        const std::array<int, controllers::kFingers> l = ffbLevels(brakes, config_.brake_level);
        if (glove_.SendHaptics(typename Sg::FFBCmd(l[0], l[1], l[2], l[3], l[4]))) {
          sent_bits_ = bits;
          haptics_sent_.fetch_add(1);
        }
      }
      controllers::GloveState sample;
      if (glove_.GetSensorData(data) && toGloveAngles(data, sample)) {
        for (std::size_t f = 0; f < controllers::kFingers; ++f) {
          sample.brake_engaged[f] = (sent_bits_ >> f) & 1u;
        }
        sample.time = monotonicNs();
        std::lock_guard lock(mutex_);
        shared_ = sample;
        last_sample_wall_ = sample.time;
        samples_.fetch_add(1);
      } else {
        bad_samples_.fetch_add(1);
      }
      sleepUntilNs(started + config_.poll_period);
    }
  }

  SenseGloveConfig config_;
  GloveEndpoint endpoint_;
  typename Sg::SenseGlove glove_;
  bool have_glove_{false};
  std::thread worker_;
  std::atomic<bool> stop_{false};
  std::atomic<std::uint8_t> brake_bits_{0};
  std::uint8_t sent_bits_{0xFF};  ///< worker's: the brakes last sent (0xFF: none yet)
  std::atomic<std::uint64_t> samples_{0}, bad_samples_{0}, haptics_sent_{0};

  std::mutex mutex_;  ///< shared_ and last_sample_wall_
  controllers::GloveState shared_;
  TimeNs last_sample_wall_{0};

  controllers::GloveState cache_;  ///< read()'s copy (loop thread)
  TimeNs cache_time_{0};
};

}  // namespace hil::drivers::senseglove
