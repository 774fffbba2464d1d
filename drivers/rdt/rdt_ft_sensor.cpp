#include "drivers/rdt/rdt_ft_sensor.hpp"
#include "drivers/monotonic_clock.hpp"

#include <netdb.h>
#include <poll.h>
#include <sys/types.h>
#include <time.h>
#include <unistd.h>

#include <algorithm>
#include <cerrno>
#include <cstdio>
#include <cstring>
#include <utility>

namespace hil::drivers {

namespace {

constexpr const char* kNoData = "no data from sensor";
constexpr const char* kInactive = "sensor is not streaming (inactive)";
constexpr const char* kStatusFault = "sensor status word reports an error";

// rdt_sequence wraps at 2^32: a difference below 2^31 is forward.
constexpr std::uint32_t kHalfRange = 0x8000'0000u;

}  // namespace

RdtFtSensor::RdtFtSensor(std::string name, RdtFtSensorConfig config)
    : FtSensor(std::move(name)), config_(std::move(config)), timeout_(config_.timeout) {
  for (std::size_t i = 0; i < kBatch; ++i) {
    iovecs_[i].iov_base = buffers_[i].data();
    iovecs_[i].iov_len = buffers_[i].size();
    messages_[i].msg_hdr = {};
    messages_[i].msg_hdr.msg_iov = &iovecs_[i];
    messages_[i].msg_hdr.msg_iovlen = 1;
  }
}

RdtFtSensor::~RdtFtSensor() { shutdown(); }

void RdtFtSensor::onConfigure() {
  const rdt::UriParse parsed = rdt::parseUri(config_.uri);
  if (!parsed.ok) throw ConfigurationError("bad URI '" + config_.uri + "': " + parsed.error);
  endpoint_ = parsed.endpoint;
  timeout_ = endpoint_.timeout_ms ? static_cast<TimeNs>(*endpoint_.timeout_ms) * 1'000'000
                                  : config_.timeout;
  if (timeout_ <= 0) {
    throw ConfigurationError("timeout must be positive (URI '" + config_.uri + "')");
  }

  addrinfo hints{};
  hints.ai_family = AF_UNSPEC;
  hints.ai_socktype = SOCK_DGRAM;
  hints.ai_protocol = IPPROTO_UDP;
  addrinfo* found = nullptr;
  const std::string port = std::to_string(endpoint_.port);
  if (const int rc = getaddrinfo(endpoint_.host.c_str(), port.c_str(), &hints, &found); rc != 0) {
    throw ConfigurationError("cannot resolve host '" + endpoint_.host + "' of URI '" + config_.uri +
                             "': " + gai_strerror(rc));
  }
  int last_errno = 0;
  for (const addrinfo* a = found; a != nullptr && fd_ < 0; a = a->ai_next) {
    const int fd =
        ::socket(a->ai_family, a->ai_socktype | SOCK_NONBLOCK | SOCK_CLOEXEC, a->ai_protocol);
    if (fd < 0) {
      last_errno = errno;
      continue;
    }
    // Connected: the kernel then delivers only the sensor's datagrams, and send() needs no
    // address.
    if (::connect(fd, a->ai_addr, a->ai_addrlen) != 0) {
      last_errno = errno;
      ::close(fd);
      continue;
    }
    fd_ = fd;
  }
  freeaddrinfo(found);
  if (fd_ < 0) {
    throw ConfigurationError("cannot open a UDP socket to " + endpoint_.host + ":" + port +
                             " (URI '" + config_.uri + "'): " + std::strerror(last_errno));
  }
  counters_ = {};
  sample_ = {};
  have_record_ = false;
  status_fault_ = false;
}

void RdtFtSensor::onActivate() {
  // Whatever was queued before belongs to an earlier stream.
  drain(monotonicNs());
  have_record_ = false;
  status_fault_ = false;
  resync_ = true;
  counters_ = {};

  auto startStream = [this] {
    if (endpoint_.rate_hz) send(rdt::Command::kSetRate, *rdt::ratePeriodMs(*endpoint_.rate_hz));
    if (endpoint_.filter) {
      send(rdt::Command::kSetFilter, static_cast<std::uint32_t>(*endpoint_.filter));
    }
    send(rdt::Command::kStartRealtime, 0);  // sample_count 0: stream until stopped
  };
  startStream();
  TimeNs t = monotonicNs();
  last_restart_ = t;
  const TimeNs deadline = t + config_.first_record_wait;
  while (!have_record_) {
    if (t >= deadline) {
      (void)sendNoThrow(rdt::Command::kStopStreaming, 0);
      throw ConfigurationError("no record from the sensor at " + endpoint_.host + ":" +
                               std::to_string(endpoint_.port) + " within " +
                               std::to_string(config_.first_record_wait / 1'000'000) +
                               " ms of the start command (URI '" + config_.uri + "')");
    }
    // A lost start datagram is retried once per timeout, as read() does.
    if (t - last_restart_ >= timeout_) {
      startStream();
      last_restart_ = t;
    }
    const TimeNs wait_ns = std::min(deadline - t, timeout_);
    pollfd p{fd_, POLLIN, 0};
    (void)::poll(&p, 1, static_cast<int>((wait_ns + 999'999) / 1'000'000));
    t = monotonicNs();
    drain(t);
  }
}

void RdtFtSensor::onDeactivate() noexcept {
  (void)sendNoThrow(rdt::Command::kStopStreaming, 0);
  // Off the loop: the last pending log line and a summary of what went wrong, if anything.
  std::array<char, 160> line{};
  if (takeLogLine(line)) std::fprintf(stderr, "%s\n", line.data());
  if (counters_.malformed + counters_.gaps + counters_.status_errors + counters_.stale > 0) {
    std::fprintf(stderr,
                 "rdt %s: stream stopped; %llu records, %llu malformed, %llu gaps (%llu lost), "
                 "%llu stale, %llu status errors\n",
                 name().c_str(), static_cast<unsigned long long>(counters_.received),
                 static_cast<unsigned long long>(counters_.malformed),
                 static_cast<unsigned long long>(counters_.gaps),
                 static_cast<unsigned long long>(counters_.lost),
                 static_cast<unsigned long long>(counters_.stale),
                 static_cast<unsigned long long>(counters_.status_errors));
  }
}

void RdtFtSensor::onShutdown() noexcept { closeSocket(); }

void RdtFtSensor::closeSocket() noexcept {
  if (fd_ >= 0) ::close(fd_);
  fd_ = -1;
}

void RdtFtSensor::setSensorBias() {
  if (fd_ < 0) throw ConfigurationError(name() + ": setSensorBias() needs a configured sensor");
  try {
    send(rdt::Command::kSetSoftwareBias, rdt::kBiasOn);
  } catch (const ConfigurationError& e) {
    throw ConfigurationError(name() + ": " + e.what());
  }
}

void RdtFtSensor::clearSensorBias() {
  if (fd_ < 0) throw ConfigurationError(name() + ": clearSensorBias() needs a configured sensor");
  try {
    send(rdt::Command::kSetSoftwareBias, rdt::kBiasOff);
  } catch (const ConfigurationError& e) {
    throw ConfigurationError(name() + ": " + e.what());
  }
}

bool RdtFtSensor::sendNoThrow(rdt::Command command, std::uint32_t data) noexcept {
  if (fd_ < 0) return false;
  const std::array<std::uint8_t, rdt::kRequestSize> bytes = rdt::encodeRequest(command, data);
  // A connected UDP socket reports an earlier ICMP "port unreachable" on the next call as
  // ECONNREFUSED; that error is consumed by the call, so one retry sends the datagram.
  for (int attempt = 0; attempt < 2; ++attempt) {
    const ssize_t n = ::send(fd_, bytes.data(), bytes.size(), MSG_DONTWAIT | MSG_NOSIGNAL);
    if (n == static_cast<ssize_t>(bytes.size())) return true;
    if (n < 0 && errno != ECONNREFUSED && errno != EINTR) return false;
  }
  return false;
}

void RdtFtSensor::send(rdt::Command command, std::uint32_t data) {
  if (!sendNoThrow(command, data)) {
    throw ConfigurationError("cannot send '" + std::string(rdt::toString(command)) + "' to " +
                             endpoint_.host + ":" + std::to_string(endpoint_.port) + ": " +
                             std::strerror(errno));
  }
}

void RdtFtSensor::drain(TimeNs t_now) noexcept {
  if (fd_ < 0) return;
  for (std::size_t batch = 0; batch < kMaxBatches; ++batch) {
    const int n =
        ::recvmmsg(fd_, messages_.data(), static_cast<unsigned>(kBatch), MSG_DONTWAIT, nullptr);
    if (n < 0) {
      if (errno == EAGAIN || errno == EWOULDBLOCK) return;
      ++counters_.socket_errors;
      // ECONNREFUSED (the sensor's port was closed) is consumed by this call; data may follow.
      if (errno == ECONNREFUSED || errno == EINTR) continue;
      return;
    }
    for (int i = 0; i < n; ++i) {
      const mmsghdr& m = messages_[static_cast<std::size_t>(i)];
      if ((m.msg_hdr.msg_flags & MSG_TRUNC) != 0) {
        noteMalformed(rdt::ParseResult::kTooLong, m.msg_len, t_now);
        continue;
      }
      const std::size_t len = std::min<std::size_t>(m.msg_len, kBufferSize);
      accept(std::span<const std::uint8_t>(buffers_[static_cast<std::size_t>(i)].data(), len),
             t_now);
    }
    if (static_cast<std::size_t>(n) < kBatch) return;
  }
}

void RdtFtSensor::accept(std::span<const std::uint8_t> bytes, TimeNs t_now) noexcept {
  rdt::Record record;
  const rdt::ParseResult parsed = rdt::parseRecord(bytes, record);
  if (parsed != rdt::ParseResult::kOk) {
    noteMalformed(parsed, bytes.size(), t_now);
    return;
  }
  if (have_record_ && !resync_) {
    const std::uint32_t step = record.rdt_sequence - last_sequence_;  // modulo 2^32
    if (step == 0 || step >= kHalfRange) {
      ++counters_.stale;  // repeated or reordered: never let the sample go back in time
      return;
    }
    if (step > 1) {
      ++counters_.gaps;
      counters_.lost += step - 1;
    }
  }
  resync_ = false;
  have_record_ = true;
  last_sequence_ = record.rdt_sequence;
  last_valid_ = t_now;
  ++counters_.received;
  if (record.status != 0) {
    ++counters_.status_errors;
    counters_.last_status = record.status;
    status_fault_ = true;  // the wrench of a faulted record is not trusted; keep the last good one
    return;
  }
  status_fault_ = false;
  sample_.S_F = rdt::toWrench(record, endpoint_.scaling);
  sample_.sequence = record.rdt_sequence;
  sample_.time = t_now > sample_.time ? t_now : sample_.time + 1;  // strictly increasing
}

void RdtFtSensor::noteMalformed(rdt::ParseResult why, std::size_t size, TimeNs t_now) noexcept {
  ++counters_.malformed;
  counters_.last_malformed = why;
  counters_.last_malformed_size = size;
  if (counters_.malformed > 1 && t_now - last_log_ < config_.log_interval) return;
  // snprintf into fixed storage: no allocation on the loop; the line is printed off it.
  const std::string_view what = rdt::toString(why);
  std::snprintf(log_line_.data(), log_line_.size(),
                "rdt %s: %llu malformed datagram(s) dropped (last: %.*s, %zu bytes)",
                name().c_str(),
                static_cast<unsigned long long>(counters_.malformed - malformed_at_last_log_),
                static_cast<int>(what.size()), what.data(), size);
  malformed_at_last_log_ = counters_.malformed;
  last_log_ = t_now;
  log_pending_ = true;
}

bool RdtFtSensor::takeLogLine(std::span<char> out) noexcept {
  if (!log_pending_ || out.empty()) return false;
  const std::size_t n = std::min(out.size() - 1, std::strlen(log_line_.data()));
  std::memcpy(out.data(), log_line_.data(), n);
  out[n] = '\0';
  log_pending_ = false;
  return true;
}

Status RdtFtSensor::doRead(TimeNs /*now: see the header, the timeout runs on wall time*/,
                           WrenchSample& sample) {
  const TimeNs t = monotonicNs();
  drain(t);
  sample = sample_;
  if (!active()) return Status::Disconnected(kInactive);
  if (!have_record_ || t - last_valid_ > timeout_) {
    // The sensor may have been power-cycled (or the emulator restarted): ask it to stream
    // again, once per timeout, and accept whatever sequence number it starts from.
    if (t - last_restart_ >= timeout_) {
      if (endpoint_.rate_hz) {
        (void)sendNoThrow(rdt::Command::kSetRate, *rdt::ratePeriodMs(*endpoint_.rate_hz));
      }
      if (endpoint_.filter) {
        (void)sendNoThrow(rdt::Command::kSetFilter, static_cast<std::uint32_t>(*endpoint_.filter));
      }
      (void)sendNoThrow(rdt::Command::kStartRealtime, 0);
      last_restart_ = t;
      resync_ = true;
      ++counters_.restarts;
    }
    return Status::Disconnected(kNoData);
  }
  if (status_fault_) return Status::Fault(kStatusFault);
  return Status::Ok();
}

}  // namespace hil::drivers
