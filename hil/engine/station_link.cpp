// One station of a scenario against its peer process over UDP (`hil station`, RunOptions::
// station): the link part of the real-time runtime's world-loop cycle, with the endpoint in
// place of the two in-process links.
//
// Time. Each process stamps with its own bench clock (CLOCK_MONOTONIC since its own start), so
// a received message's `sent` is moved into the receiver's clock with the endpoint's offset
// estimate (udp_clock.hpp: sent - theta) before the station judges its age; before the first
// estimate (the peer has not heard this endpoint yet) a message counts as sent when it arrived.
// Staleness is judged on arrival (stations.hpp), so the safe state on a silent peer is the
// stations' own: the avatar holds once nothing arrived for stale_timeout (20 ms), the operator
// renders no avatar wrench after the same time; both come back by themselves when messages
// arrive again (the avatar through kInit, its fade).
#include <cmath>

#include "drivers/monotonic_clock.hpp"
#include "hil/engine/bench.hpp"

namespace hil::engine {

namespace {

constexpr link::wire::Side wireSide(Side side) noexcept {
  return side == Side::kLeft ? link::wire::Side::kLeft : link::wire::Side::kRight;
}

/// `sent` [peer's clock, ns] in this station's clock; `now` when there is no estimate yet.
TimeNs toOwnClock(const link::ClockEstimator& clock, TimeNs sent, TimeNs now) noexcept {
  if (!clock.valid()) return now;
  return sent - static_cast<TimeNs>(std::llround(clock.offset() * 1e9));
}

/// The bench clock [ns] (CLOCK_MONOTONIC since the run's start `*t0`): the endpoint's stamps.
TimeNs benchClock(const void* t0) noexcept {
  return drivers::monotonicNs() - *static_cast<const TimeNs*>(t0);
}

link::LinkParams toLink(const scenario::LinkParams& p) {
  return link::LinkParams{p.latency, p.jitter, p.loss, p.reorder};
}

}  // namespace

void Bench::openStationLink(const RunOptions::StationRun& station) {
  role_ = station.role;
  only_world_ = world_of_[static_cast<std::size_t>(station.role)];
  link::UdpEndpointConfig cfg;
  cfg.bind = station.bind;
  cfg.peer = station.peer;
  cfg.key = station.key;
  std::uint16_t port = 0;
  // The sender's impairment, from the same seed stream the in-process link of that direction
  // and side draws from: the same decisions on both transports.
  if (station.role == Station::kOperator) {
    op_ep_ = std::make_unique<link::OperatorEndpoint>(cfg);
    for (Side side : scenario::kSides) {
      op_ep_->setImpairment(wireSide(side), toLink(sc_.link.up),
                            runtime::Rng::stream(seed_, kStreamLinkUp + idx(side)));
    }
    op_ep_->setStampClock(&benchClock, &t0_);
    port = op_ep_->port();
  } else {
    av_ep_ = std::make_unique<link::AvatarEndpoint>(cfg);
    for (Side side : scenario::kSides) {
      av_ep_->setImpairment(wireSide(side), toLink(sc_.link.down),
                            runtime::Rng::stream(seed_, kStreamLinkDown + idx(side)));
    }
    av_ep_->setStampClock(&benchClock, &t0_);
    port = av_ep_->port();
  }
  if (station.on_bound) station.on_bound(port);
}

void Bench::syncStationImpairment() noexcept {
  for (Side side : scenario::kSides) {
    if (op_ep_) {
      op_ep_->setImpairmentParams(wireSide(side), up_[idx(side)]->params());
      op_ep_->setOutage(wireSide(side), outage_from_[1], outage_until_[1]);
    }
    if (av_ep_) {
      av_ep_->setImpairmentParams(wireSide(side), down_[idx(side)]->params());
      av_ep_->setOutage(wireSide(side), outage_from_[0], outage_until_[0]);
    }
  }
}

void Bench::stationLinkCycle(TimeNs now) noexcept {
  // The impairment runs on the tick's time, as the in-process link does: a 1 ms latency then
  // releases every message at the next tick, where the wall clock (the tick plus the loop's
  // lateness, which varies) would release two at once now and then, of which only the newest
  // goes out. The datagrams' stamps are the bench clock read when they leave (the stamp clock)
  // and arrive (poll): the round trip and offset are the wire's, not the 1 ms grid's.
  const auto wall = [this] { return drivers::monotonicNs() - t0_; };
  if (op_ep_) {
    link::OperatorEndpoint& ep = *op_ep_;
    for (Side side : scenario::kSides) {
      if (ArmSlot* op = slot(Station::kOperator, side); op && op->loop) {
        Envelope<link::UpMessage> e;
        while (op->loop->up_out.pop(e)) ep.send(now, wireSide(side), e.message);
      }
    }
    ep.service(now);
    ep.poll(wall());
    for (Side side : scenario::kSides) {
      OperatorSideStation* op = operator_[idx(side)].get();
      ArmSlot* s = slot(Station::kOperator, side);
      if (!op) continue;
      std::optional<link::DownMessage> down = ep.receive(wireSide(side));
      if (down) {
        down->sent = toOwnClock(ep.clock(wireSide(side)), down->sent, now);
        link_latency_[0][idx(side)] = ep.latency(wireSide(side));
      }
      if (s->loop) {
        if (down && !s->loop->down_in.push({now, *down})) ++s->loop->inbox_full;
        continue;
      }
      if (now < s->stalled_until.load(std::memory_order_relaxed)) continue;
      if (op->step(now, down, up_msg_[idx(side)])) {
        ep.send(now, wireSide(side), up_msg_[idx(side)]);
      }
    }
    return;
  }
  link::AvatarEndpoint& ep = *av_ep_;
  for (Side side : scenario::kSides) {
    if (ArmSlot* av = slot(Station::kAvatar, side); av && av->loop) {
      Envelope<link::DownMessage> e;
      while (av->loop->down_out.pop(e)) ep.send(now, wireSide(side), e.message);
    }
  }
  ep.service(now);
  ep.poll(wall());
  for (Side side : scenario::kSides) {
    AvatarSideStation* av = avatar_[idx(side)].get();
    ArmSlot* s = slot(Station::kAvatar, side);
    if (!av) continue;
    std::optional<link::UpMessage> up = ep.receive(wireSide(side));
    if (up) {
      up->sent = toOwnClock(ep.clock(wireSide(side)), up->sent, now);
      link_latency_[1][idx(side)] = ep.latency(wireSide(side));
    }
    if (s->loop) {
      if (up && !s->loop->up_in.push({now, *up})) ++s->loop->inbox_full;
      continue;
    }
    if (now < s->stalled_until.load(std::memory_order_relaxed)) continue;
    if (av->step(now, up, down_msg_[idx(side)])) {
      ep.send(now, wireSide(side), down_msg_[idx(side)]);
    }
  }
}

namespace {

template <typename Endpoint>
void endpointFigures(const Endpoint& ep, const std::string& rx, const std::string& tx,
                     ScenarioResult& result) {
  const link::RxCounters& r = ep.rxCounters();
  const auto add = [&result](const std::string& name, double v, const char* unit) {
    result.figures.push_back({name, v, unit});
  };
  const std::string p = "udp_" + rx + "_";
  add(p + "received", static_cast<double>(r.received), "datagrams");
  add(p + "late", static_cast<double>(r.late), "datagrams");
  add(p + "bad_tag", static_cast<double>(r.bad_tag), "datagrams");
  add(p + "replay", static_cast<double>(r.replay), "datagrams");
  add(p + "truncated", static_cast<double>(r.truncated), "datagrams");
  add(p + "oversized", static_cast<double>(r.oversized), "datagrams");
  add(p + "malformed", static_cast<double>(r.malformed), "datagrams");
  add(p + "wrong_version", static_cast<double>(r.wrong_version), "datagrams");
  const link::TxCounters& t = ep.txCounters();
  const std::string q = "udp_" + tx + "_";
  add(q + "sent", static_cast<double>(t.sent), "datagrams");
  add(q + "send_failed", static_cast<double>(t.send_failed), "datagrams");
  add(q + "no_peer", static_cast<double>(t.no_peer), "datagrams");
  for (Side side : scenario::kSides) {
    const link::ClockEstimator& c = ep.clock(wireSide(side));
    const std::string s = std::string("udp_") + scenario::toString(side) + "_";
    add(s + "rtt", c.rtt(), "s");
    add(s + "rtt_min", c.minRtt(), "s");
    add(s + "clock_offset", c.offset(), "s");
    add(s + "clock_samples", static_cast<double>(c.samples()), "samples");
  }
}

}  // namespace

void Bench::stationFigures(ScenarioResult& result) const {
  result.figures.push_back(
      {"station_start_late", static_cast<double>(station_start_late_) * 1e-9, "s"});
  if (op_ep_) endpointFigures(*op_ep_, "down", "up", result);
  if (av_ep_) endpointFigures(*av_ep_, "up", "down", result);
}

namespace {

std::optional<Station> armStation(const scenario::ArmRef& a) {
  if (a.all) return std::nullopt;
  return a.station;
}

std::optional<Station> signalStation(const std::string& signal) {
  if (signal.rfind("operator/", 0) == 0) return Station::kOperator;
  if (signal.rfind("avatar/", 0) == 0) return Station::kAvatar;
  if (signal.rfind("link/up/", 0) == 0) return Station::kAvatar;
  if (signal.rfind("link/down/", 0) == 0) return Station::kOperator;
  return std::nullopt;
}

}  // namespace

std::optional<Station> criterionStation(const scenario::Criterion& c) {
  using namespace scenario;  // NOLINT: the criterion types
  return std::visit(
      [](const auto& k) -> std::optional<Station> {
        using T = std::decay_t<decltype(k)>;
        if constexpr (std::is_same_v<T, FeedbackCriterion> || std::is_same_v<T, BrakeCriterion>) {
          return Station::kOperator;
        } else if constexpr (std::is_same_v<T, GraspCriterion> ||
                             std::is_same_v<T, ObjectPoseCriterion>) {
          return Station::kAvatar;
        } else if constexpr (std::is_same_v<T, SignalCriterion> ||
                             std::is_same_v<T, LeadCriterion>) {
          return signalStation(k.signal);
        } else {
          return armStation(k.arm);
        }
      },
      c.spec);
}

}  // namespace hil::engine
