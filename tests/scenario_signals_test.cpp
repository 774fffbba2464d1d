// The signal list of a scenario follows its stations: counts and names worked out by hand from
// the table in scenarios/README.md.
#include <gtest/gtest.h>

#include <algorithm>
#include <string>

#include "hil/scenario/signals.hpp"

namespace hil::scenario {
namespace {

const SignalInfo* find(const std::vector<SignalInfo>& signals, const std::string& name) {
  const auto it = std::find_if(signals.begin(), signals.end(),
                               [&](const SignalInfo& s) { return s.name == name; });
  return it == signals.end() ? nullptr : &*it;
}

TEST(ScenarioSignals, EverythingSimulated) {
  const auto signals = listSignals(Stations{});
  // Per operator side: arm 7 (q, dq, tau_J, tau_c, tau_ext, mode, palm_pose), ft 2, glove 4,
  // human 4, ctrl 9 (tau_cmd, tau_h, tau_lo, tau_la, tau_no, tau_co, alpha, q_avatar_pred,
  // q_avatar) = 26.
  // Per avatar side: arm 9 (the 7 + palm_pose_d, controller_mode), ft 2, hand 3, ctrl 5
  // (tau_cmd, tau_init, tau_na, tau_ca, state) = 19. Link: 6 per direction (delay, latency,
  // outage, sent, delivered, lost).
  // 2 * 26 + 2 * 19 + 2 * 6 = 102.
  EXPECT_EQ(signals.size(), 102U);
  EXPECT_TRUE(std::is_sorted(signals.begin(), signals.end(),
                             [](const auto& a, const auto& b) { return a.name < b.name; }));
  for (const char* name : {"avatar/right/arm/q", "avatar/right/arm/tau_c", "avatar/right/arm/mode",
                           "avatar/right/ft/wrench", "avatar/right/hand/current",
                           "operator/left/glove/flexion", "operator/left/glove/brake",
                           "operator/right/human/force", "link/up/delay", "link/down/lost"}) {
    EXPECT_NE(find(signals, name), nullptr) << name;
  }
  EXPECT_EQ(find(signals, "operator/right/arm/palm_pose_d"), nullptr);  // avatar only
  EXPECT_EQ(find(signals, "avatar/right/glove/flexion"), nullptr);
  EXPECT_EQ(find(signals, "avatar/right/human/force"), nullptr);

  const SignalInfo* q = find(signals, "avatar/right/arm/q");
  ASSERT_NE(q, nullptr);
  EXPECT_EQ(q->size, 7U);
  EXPECT_EQ(q->unit, "rad");
  EXPECT_EQ(q->rate_hz, 1000.0);
  const SignalInfo* wrench = find(signals, "avatar/left/ft/wrench");
  ASSERT_NE(wrench, nullptr);
  EXPECT_EQ(wrench->size, 6U);
  EXPECT_EQ(wrench->rate_hz, 500.0);
  // The simulated right hand is an SVH (9 channels), the left an SIH (5).
  EXPECT_EQ(find(signals, "avatar/right/hand/current")->size, 9U);
  EXPECT_EQ(find(signals, "avatar/left/hand/current")->size, 5U);
  EXPECT_EQ(find(signals, "operator/left/glove/angle")->size, 20U);

  // The controllers' terms: the paper's symbols, 7 joint values each, at the arms' 1 kHz.
  for (const char* side : {"left", "right"}) {
    const std::string op = std::string("operator/") + side + "/ctrl/";
    for (const char* term : {"tau_cmd", "tau_h", "tau_lo", "tau_la", "tau_no", "tau_co", "alpha",
                             "q_avatar_pred", "q_avatar"}) {
      const SignalInfo* s = find(signals, op + term);
      ASSERT_NE(s, nullptr) << op + term;
      EXPECT_EQ(s->size, 7U) << op + term;
      EXPECT_EQ(s->rate_hz, 1000.0) << op + term;
    }
    const std::string av = std::string("avatar/") + side + "/ctrl/";
    for (const char* term : {"tau_cmd", "tau_init", "tau_na", "tau_ca"}) {
      const SignalInfo* s = find(signals, av + term);
      ASSERT_NE(s, nullptr) << av + term;
      EXPECT_EQ(s->size, 7U) << av + term;
      EXPECT_EQ(s->unit, "Nm") << av + term;
      EXPECT_EQ(s->rate_hz, 1000.0) << av + term;
    }
    ASSERT_NE(find(signals, av + "state"), nullptr);
    EXPECT_EQ(find(signals, av + "state")->size, 1U);
  }
  EXPECT_EQ(find(signals, "operator/right/ctrl/tau_lo")->unit, "Nm");
  EXPECT_EQ(find(signals, "operator/right/ctrl/alpha")->unit, "1");
  EXPECT_EQ(find(signals, "operator/right/ctrl/q_avatar_pred")->unit, "rad");
  EXPECT_EQ(find(signals, "operator/right/ctrl/q_avatar")->unit, "rad");
  EXPECT_EQ(find(signals, "avatar/right/ctrl/q_avatar"), nullptr);    // the operator's input
  EXPECT_EQ(find(signals, "avatar/right/ctrl/tau_lo"), nullptr);      // the operator's term
  EXPECT_EQ(find(signals, "operator/right/ctrl/tau_init"), nullptr);  // the avatar's
}

TEST(ScenarioSignals, AbsentAndRealDevices) {
  Stations stations;
  stations.avatar.arms[static_cast<std::size_t>(Side::kLeft)].kind = DeviceBinding::Kind::kNone;
  stations.avatar.ft[static_cast<std::size_t>(Side::kLeft)].kind = DeviceBinding::Kind::kNone;
  stations.operator_station.arms[static_cast<std::size_t>(Side::kRight)] =
      DeviceBinding{DeviceBinding::Kind::kReal, "fci://172.16.0.3", {}};
  stations.avatar.hands[static_cast<std::size_t>(Side::kRight)] =
      DeviceBinding{DeviceBinding::Kind::kReal, "smp+can://can0?module=12", {}};
  const auto signals = listSignals(stations);
  // 102 - avatar left arm (9) and its controller (5) - avatar left ft (2) - operator right human
  // (4: a real arm, a real person) = 82. The real operator arm keeps its controller's terms.
  EXPECT_EQ(signals.size(), 82U);
  EXPECT_EQ(find(signals, "avatar/left/arm/q"), nullptr);
  EXPECT_EQ(find(signals, "avatar/left/ctrl/tau_cmd"), nullptr);
  EXPECT_NE(find(signals, "operator/right/ctrl/tau_lo"), nullptr);
  EXPECT_NE(find(signals, "avatar/left/hand/position"), nullptr);
  EXPECT_EQ(find(signals, "operator/right/human/force"), nullptr);
  EXPECT_NE(find(signals, "operator/right/arm/q"), nullptr);
  EXPECT_EQ(find(signals, "avatar/right/hand/current")->size, 5U);  // an SIH on the right
}

TEST(ScenarioSignals, NameForm) {
  EXPECT_FALSE(signalNameError("avatar/right/arm/q").has_value());
  EXPECT_FALSE(signalNameError("link/down/delay").has_value());
  EXPECT_FALSE(signalNameError("link/up/latency").has_value());
  EXPECT_FALSE(signalNameError("link/down/latency").has_value());
  EXPECT_FALSE(signalNameError("operator/left/human/force").has_value());
  EXPECT_FALSE(signalNameError("operator/left/ctrl/tau_lo").has_value());
  EXPECT_FALSE(signalNameError("avatar/right/ctrl/state").has_value());
  EXPECT_TRUE(signalNameError("operator/left/ctrl/tau_x").has_value());
  // tau_cmd is both controllers' quantity: listed once.
  const std::string known = *signalNameError("operator/left/ctrl/tau_x");
  EXPECT_EQ(known.find("tau_cmd"), known.rfind("tau_cmd")) << known;
  for (const char* bad :
       {"", "avatar", "avatar/right/q", "avatar/right/arm/q/x", "robot/right/arm/q",
        "avatar/middle/arm/q", "avatar/right/leg/q", "avatar/right/arm/qq", "link/up",
        "link/left/delay", "link/up/jitter", "avatar//arm/q"}) {
    EXPECT_TRUE(signalNameError(bad).has_value()) << bad;
  }
  EXPECT_NE(signalNameError("avatar/right/arm/qq")->find("known: q, dq"), std::string::npos);
}

}  // namespace
}  // namespace hil::scenario
