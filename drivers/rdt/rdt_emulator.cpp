#include "drivers/rdt/rdt_emulator.hpp"
#include "drivers/monotonic_clock.hpp"

#include <arpa/inet.h>
#include <netinet/in.h>
#include <sys/socket.h>
#include <time.h>
#include <unistd.h>

#include <algorithm>
#include <cerrno>
#include <cmath>
#include <cstring>
#include <numbers>
#include <stdexcept>
#include <string>
#include <utility>

namespace hil::drivers::rdt {

namespace {

// Requests are answered within this [ns] even while nothing streams.
constexpr TimeNs kServicePeriod = 1'000'000;
// Most records one wake-up sends to catch up after a late wake-up.
constexpr int kMaxBurst = 16;

}  // namespace

RdtEmulator::RdtEmulator(RdtEmulatorConfig config)
    : config_(std::move(config)),
      S_F_constant_(config_.S_F_constant),
      sequence_(config_.first_sequence),
      rng_(config_.seed) {
  if (config_.rate_hz == 0 || config_.rate_hz > 1000) {
    throw std::runtime_error("RdtEmulator: rate_hz " + std::to_string(config_.rate_hz) +
                             " is outside 1..1000 Hz");
  }
  period_ = controllers::kNsPerSecond / config_.rate_hz;
  stats_.rate_hz = config_.rate_hz;
  stats_.filter_code = static_cast<std::uint32_t>(config_.filter);

  const std::uint32_t a = config_.loopback_address;
  const std::string address = std::to_string(a >> 24) + "." + std::to_string((a >> 16) & 0xFF) +
                              "." + std::to_string((a >> 8) & 0xFF) + "." +
                              std::to_string(a & 0xFF);
  if ((a >> 24) != 127) {
    throw std::runtime_error("RdtEmulator: " + address +
                             " is not a loopback address (127.0.0.0/8): an emulator never "
                             "listens on the network");
  }
  fd_ = ::socket(AF_INET, SOCK_DGRAM | SOCK_NONBLOCK | SOCK_CLOEXEC, 0);
  if (fd_ < 0) {
    throw std::runtime_error(std::string("RdtEmulator: socket: ") + std::strerror(errno));
  }
  const int one = 1;
  // Pumped emulators stand in for a sensor at an address a scenario names: a port someone else
  // holds must fail the bind (Linux lets UDP sockets that all set SO_REUSEADDR share a port, and
  // two emulators on one port would silently split the stream).
  if (!config_.pumped) (void)::setsockopt(fd_, SOL_SOCKET, SO_REUSEADDR, &one, sizeof one);
  sockaddr_in addr{};
  addr.sin_family = AF_INET;
  addr.sin_port = htons(config_.port);
  addr.sin_addr.s_addr = htonl(a);  // loopback only (checked above), never the network
  if (::bind(fd_, reinterpret_cast<const sockaddr*>(&addr), sizeof addr) != 0) {
    const int e = errno;
    ::close(fd_);
    throw std::runtime_error("RdtEmulator: cannot bind " + address + ":" +
                             std::to_string(config_.port) + ": " + std::strerror(e));
  }
  socklen_t len = sizeof addr;
  (void)::getsockname(fd_, reinterpret_cast<sockaddr*>(&addr), &len);
  port_ = ntohs(addr.sin_port);
  if (config_.pumped) {
    t_start_ = 0;  // the caller's clock is the emulator's
    return;
  }
  t_start_ = monotonicNs();
  thread_.start([this](std::stop_token stop) { run(std::move(stop)); });
}

RdtEmulator::~RdtEmulator() { stop(); }

void RdtEmulator::stop() {
  thread_.stop();
  std::lock_guard lock(mutex_);
  if (fd_ >= 0) ::close(fd_);
  fd_ = -1;
  stats_.streaming = false;
}

void RdtEmulator::setWrench(const std::array<double, 6>& S_F) {
  std::lock_guard lock(mutex_);
  S_F_constant_ = S_F;
}

void RdtEmulator::injectMalformed(Malformed kind, std::uint32_t count) {
  std::lock_guard lock(mutex_);
  malformed_kind_ = kind;
  malformed_pending_ += count;
}

void RdtEmulator::injectGap(std::uint32_t missing) {
  std::lock_guard lock(mutex_);
  gap_pending_ += missing;
}

void RdtEmulator::setStatus(std::uint32_t status) {
  std::lock_guard lock(mutex_);
  status_ = status;
}

void RdtEmulator::setSilent(bool silent) {
  std::lock_guard lock(mutex_);
  silent_ = silent;
}

RdtEmulatorStats RdtEmulator::stats() const {
  std::lock_guard lock(mutex_);
  return stats_;
}

void RdtEmulator::run(std::stop_token stop) {
  next_send_ = monotonicNs();
  runDeadlines(stop, [this] {
    // One lock per wake-up: the control methods are rare, so this never contends for long.
    std::lock_guard lock(mutex_);
    const TimeNs t = monotonicNs();
    serviceRequests(t);
    // A sensor has its own clock: a late wake-up sends the records that fell due meanwhile
    // (as datagrams queued in a switch arrive late, in a burst), up to kMaxBurst; beyond that
    // the deadlines are skipped and counted, so a stalled emulator never floods the driver.
    if (stats_.streaming && t >= next_send_) {
      stats_.max_late = std::max(stats_.max_late, t - next_send_);
      if (t - next_send_ >= period_) ++stats_.late_wakeups;
    }
    for (int burst = 0; stats_.streaming && t >= next_send_ && burst < kMaxBurst; ++burst) {
      sendRecord(next_send_);
      next_send_ += period_;
    }
    if (stats_.streaming && t >= next_send_) {
      const TimeNs missed = (t - next_send_) / period_ + 1;
      stats_.skipped += static_cast<std::uint64_t>(missed);
      next_send_ += missed * period_;
    }
    return stats_.streaming ? std::min(next_send_, t + kServicePeriod) : t + kServicePeriod;
  });
}

void RdtEmulator::pump(TimeNs now) noexcept {
  if (!config_.pumped) return;
  std::lock_guard lock(mutex_);
  if (fd_ < 0) return;  // stopped: the process is gone
  serviceRequests(now);
  if (!stats_.streaming || now < next_send_) return;
  // Grid instants between the deadline and `now` that no pump() saw are not replayed.
  if (now - next_send_ >= period_) {
    stats_.skipped += static_cast<std::uint64_t>((now - next_send_) / period_);
  }
  sendRecord(now);
  next_send_ = (now / period_ + 1) * period_;  // the next multiple of the period
}

void RdtEmulator::serviceRequests(TimeNs t) {
  std::array<std::uint8_t, 64> buffer{};
  for (int i = 0; i < 64; ++i) {  // bounded: a flood of requests cannot starve the stream
    sockaddr_storage from{};
    socklen_t from_len = sizeof from;
    const ssize_t n = ::recvfrom(fd_, buffer.data(), buffer.size(), MSG_DONTWAIT | MSG_TRUNC,
                                 reinterpret_cast<sockaddr*>(&from), &from_len);
    if (n < 0) return;      // EAGAIN, or an ICMP error from a vanished owner: nothing to answer
    if (silent_) continue;  // unplugged: the request never reaches the box
    Request request;
    const std::size_t size = static_cast<std::size_t>(n);
    if (size > buffer.size() || parseRequest(std::span<const std::uint8_t>(buffer.data(), size),
                                             request) != ParseResult::kOk) {
      ++stats_.bad_requests;
      continue;
    }
    handle(request, &from, from_len, t);
  }
}

void RdtEmulator::handle(const Request& request, const void* from, unsigned from_len, TimeNs t) {
  ++stats_.requests;
  switch (request.command) {
    case Command::kStartRealtime:
      std::memcpy(owner_.data(), from, std::min<std::size_t>(from_len, owner_.size()));
      owner_len_ = from_len;
      remaining_ = request.data;
      stats_.streaming = true;
      next_send_ = t;  // the first record goes out now
      ++stats_.starts;
      return;
    case Command::kStopStreaming:
      stats_.streaming = false;
      ++stats_.stops;
      return;
    case Command::kSetSoftwareBias:
      ++stats_.bias_requests;
      stats_.biased = request.data != kBiasOff;
      S_F_bias_ = stats_.biased ? S_F_output_ : std::array<double, 6>{};
      return;
    case Command::kSetFilter:
      if (request.data > static_cast<std::uint32_t>(Filter::k1_5Hz)) {
        ++stats_.bad_requests;
        return;
      }
      stats_.filter_code = request.data;
      return;
    case Command::kSetRate:
      if (request.data == 0 || request.data > 1000) {
        ++stats_.bad_requests;
        return;
      }
      period_ = static_cast<TimeNs>(request.data) * 1'000'000;
      stats_.rate_hz = 1000 / request.data;
      return;
    case Command::kResetThresholdLatch: return;
    case Command::kStartBuffered:
    case Command::kStartMultiUnit: break;
  }
  --stats_.requests;
  ++stats_.bad_requests;
}

RdtSample RdtEmulator::trueSample(TimeNs t) {
  if (config_.sample_source) return config_.sample_source(t);
  return {trueWrench(t), 0};
}

std::array<double, 6> RdtEmulator::trueWrench(TimeNs t) {
  if (config_.source) return config_.source(t);
  std::array<double, 6> S_F = S_F_constant_;
  for (std::size_t i = 0; i < 6; ++i) {
    const double sigma = i < 3 ? config_.force_noise_std : config_.torque_noise_std;
    if (sigma > 0.0) S_F[i] += sigma * unit_normal_(rng_);
  }
  return S_F;
}

void RdtEmulator::sendRecord(TimeNs t) {
  if (malformed_pending_ > 0) {
    --malformed_pending_;
    if (!silent_) sendMalformed(malformed_kind_);
    return;
  }
  // The sensor samples and filters whether or not the datagram reaches anyone.
  const RdtSample sample = trueSample(t - t_start_);
  const std::array<double, 6>& S_F_true = sample.S_F;
  const double cutoff =
      config_.source_filters ? 0.0 : cutoffHz(static_cast<Filter>(stats_.filter_code));
  if (cutoff <= 0.0 || !filter_primed_) {
    S_F_filtered_ = S_F_true;
    filter_primed_ = true;
  } else {
    // First-order low-pass at the output rate: y += alpha (x - y), alpha = 1 - exp(-2 pi fc T).
    const double alpha =
        1.0 - std::exp(-2.0 * std::numbers::pi * cutoff * static_cast<double>(period_) * 1e-9);
    for (std::size_t i = 0; i < 6; ++i) {
      S_F_filtered_[i] += alpha * (S_F_true[i] - S_F_filtered_[i]);
    }
  }
  S_F_output_ = S_F_filtered_;
  std::array<double, 6> S_F_wire{};
  for (std::size_t i = 0; i < 6; ++i) S_F_wire[i] = S_F_output_[i] - S_F_bias_[i];

  sequence_ += gap_pending_;
  ft_sequence_ += gap_pending_;
  gap_pending_ = 0;
  Record record;
  record.rdt_sequence = sequence_++;
  record.ft_sequence = ft_sequence_++;
  record.status = status_ | sample.status;
  record.counts = toCounts(S_F_wire, config_.scaling);
  // Behind a pulled cable the sensor keeps counting: the numbers are used up, the data is lost.
  if (!silent_) {
    std::array<std::uint8_t, kRecordSize> bytes{};
    encodeRecord(record, bytes);
    if (::sendto(fd_, bytes.data(), bytes.size(), MSG_DONTWAIT,
                 reinterpret_cast<const sockaddr*>(owner_.data()),
                 static_cast<socklen_t>(owner_len_)) == static_cast<ssize_t>(bytes.size())) {
      ++stats_.records_sent;
    }
  }
  if (remaining_ > 0 && --remaining_ == 0) stats_.streaming = false;  // finite stream done
}

void RdtEmulator::sendMalformed(Malformed kind) {
  std::array<std::uint8_t, 200> bytes{};
  Record record;
  record.rdt_sequence = sequence_;
  encodeRecord(record, std::span<std::uint8_t, kRecordSize>(bytes.data(), kRecordSize));
  std::size_t size = 0;
  switch (kind) {
    case Malformed::kEmpty: size = 0; break;
    case Malformed::kTruncated: size = 20; break;
    case Malformed::kOversize: size = kRecordSize + 4; break;
    case Malformed::kHuge: size = bytes.size(); break;
  }
  if (::sendto(fd_, bytes.data(), size, MSG_DONTWAIT,
               reinterpret_cast<const sockaddr*>(owner_.data()),
               static_cast<socklen_t>(owner_len_)) == static_cast<ssize_t>(size)) {
    ++stats_.malformed_sent;
  }
}

}  // namespace hil::drivers::rdt
