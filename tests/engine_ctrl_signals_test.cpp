// The controllers' terms as signals (operator/<side>/ctrl/*, avatar/<side>/ctrl/*), checked in
// closed loop against what the paper's equations give from the other signals of the same cycle:
//
//   operator: tau_o = alpha tau_cmd + tau_h + tau_lo + tau_la + tau_no + tau_co   (= arm/tau_c)
//   avatar:   tau_a = tau_cmd + tau_init + tau_na + tau_ca                         (= arm/tau_c)
//   tau_lo, alpha: the avoidance law typed in again here from the paper (t_p = 10 deg,
//   t_v = 40 deg/s, beta_p = 1, beta_v = 2, saturation a quarter of tau_max) with the Panda's
//   published limits (libfranka.md 5), fed with arm/q and arm/dq.
//
// arm/tau_c is after the bench's torque-rate limit (1 Nm per cycle): a cycle whose sum is within
// 1 Nm of the previous tau_c on every joint passes the limiter unchanged, and only those are
// compared (the others are counted), and only in a motion (a refused write restarts it at 0).
#include <gtest/gtest.h>

#include <Eigen/Core>
#include <algorithm>
#include <array>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <iterator>
#include <numbers>
#include <span>
#include <string>

#include "hil/engine/engine.hpp"
#include "hil/engine/signal_bus.hpp"
#include "hil/scenario/parser.hpp"

namespace hil::engine {
namespace {

using Vec7 = Eigen::Matrix<double, 7, 1>;

const std::string kRoot = HIL_SOURCE_DIR;

// libfranka.md 5, "Limits for Panda".
const Vec7 kQMin =
    (Vec7() << -2.8973, -1.7628, -2.8973, -3.0718, -2.8973, -0.0175, -2.8973).finished();
const Vec7 kQMax = (Vec7() << 2.8973, 1.7628, 2.8973, -0.0698, 2.8973, 3.7525, 2.8973).finished();
const Vec7 kDqMax = (Vec7() << 2.175, 2.175, 2.175, 2.175, 2.61, 2.61, 2.61).finished();
const Vec7 kSat = (Vec7() << 20, 20, 20, 20, 3, 3, 3).finished();  // tau_max / 4
constexpr double kTp = 10.0 * std::numbers::pi / 180.0;
constexpr double kTv = 40.0 * std::numbers::pi / 180.0;

/// The paper's avoidance law for one joint: beta (1/d - 1/t) inside the band, saturated.
double push(double d, double t, double beta, double sat) {
  if (d >= t) return 0.0;
  if (d <= 0.0) return sat;
  return std::min(beta * (1.0 / d - 1.0 / t), sat);
}

Vec7 vec(std::span<const double> v) {
  Vec7 x;
  for (int i = 0; i < 7; ++i) x[i] = v[static_cast<std::size_t>(i)];
  return x;
}

struct Stats {
  int cycles{0};
  int compared{0};           ///< operator cycles outside the rate limiter
  double worst_sum{0.0};     ///< [Nm] |tau_c - (alpha tau_cmd + ...)|
  double worst_avatar{0.0};  ///< [Nm] |tau_c - (tau_cmd + tau_init + tau_na + tau_ca)|
  int avatar_compared{0};
  double worst_lo{0.0};  ///< [Nm] |tau_lo - the law from q, dq|
  double worst_alpha{0.0};
  double tau_lo_max_at_rest{0.0};  ///< [Nm] |tau_lo| over t < 3.5 s (far from every limit)
  double tau_lo4_peak{0.0};        ///< [Nm] the largest tau_lo on joint 4
  double q4_at_peak{0.0};          ///< [rad]
  bool state_matches_mode{true};
  bool spring_split{true};  ///< tau_cmd only in teleop (2), tau_init only outside it
  int pred_finite{0}, pred_nan{0};
  double tau_la_max{0.0};
  // ctrl/q_avatar against avatar/right/arm/q of the cycle before: cycles where it is that,
  // something else, NaN.
  int q_avatar_previous{0}, q_avatar_other{0}, q_avatar_nan{0};
};

class Check final : public RunObserver {
 public:
  void onStart(const scenario::Scenario&, const sim::WorldView&, const SignalBus& bus) override {
    const std::string o = "operator/right/", a = "avatar/right/";
    for (const char* n :
         {"tau_cmd", "tau_h", "tau_lo", "tau_la", "tau_no", "tau_co", "alpha", "q_avatar_pred"}) {
      op_.push_back(bus.find(o + "ctrl/" + n));
      EXPECT_TRUE(op_.back().valid()) << n;
    }
    for (const char* n : {"tau_cmd", "tau_init", "tau_na", "tau_ca", "state"}) {
      av_.push_back(bus.find(a + "ctrl/" + n));
      EXPECT_TRUE(av_.back().valid()) << n;
    }
    op_q_avatar_ = bus.find(o + "ctrl/q_avatar");
    EXPECT_TRUE(op_q_avatar_.valid());
    av_q_ = bus.find(a + "arm/q");
    op_q_ = bus.find(o + "arm/q");
    op_dq_ = bus.find(o + "arm/dq");
    op_tau_c_ = bus.find(o + "arm/tau_c");
    av_tau_c_ = bus.find(a + "arm/tau_c");
    av_mode_ = bus.find(a + "arm/controller_mode");
    op_mode_ = bus.find(o + "arm/mode");
    av_arm_mode_ = bus.find(a + "arm/mode");
  }

  void onCycle(double t, const SignalBus& bus) override {
    ++s.cycles;
    const Vec7 q = vec(bus.values(op_q_)), dq = vec(bus.values(op_dq_));
    const Vec7 tau_cmd = vec(bus.values(op_[0])), tau_h = vec(bus.values(op_[1]));
    const Vec7 tau_lo = vec(bus.values(op_[2])), tau_la = vec(bus.values(op_[3]));
    const Vec7 tau_no = vec(bus.values(op_[4])), tau_co = vec(bus.values(op_[5]));
    const Vec7 alpha = vec(bus.values(op_[6])), q_pred = vec(bus.values(op_[7]));
    const Vec7 tau_c = vec(bus.values(op_tau_c_));
    if (!q.allFinite() || !tau_c.allFinite()) return;

    const Vec7 sum = alpha.cwiseProduct(tau_cmd) + tau_h + tau_lo + tau_la + tau_no + tau_co;
    // In a motion this cycle and the last (a refused write restarts the limiter from zero).
    const bool moving = bus.values(op_mode_)[0] == 2.0;
    if (have_last_ && moving && ((sum - last_tau_c_).cwiseAbs().array() < 0.999).all()) {
      ++s.compared;
      s.worst_sum = std::max(s.worst_sum, (tau_c - sum).cwiseAbs().maxCoeff());
    }
    last_tau_c_ = tau_c;
    have_last_ = moving;

    // tau_lo and alpha by the paper's law.
    Vec7 lo, al;
    for (int i = 0; i < 7; ++i) {
      const double up = kQMax[i] - q[i], down = q[i] - kQMin[i];
      const bool upper = up < down;
      const double d_p = upper ? up : down, d_v = kDqMax[i] - std::abs(dq[i]);
      const double p = push(d_p, kTp, 1.0, kSat[i]), v = push(d_v, kTv, 2.0, kSat[i]);
      lo[i] = (upper ? -p : p) + (dq[i] > 0 ? -v : (dq[i] < 0 ? v : 0.0));
      al[i] = std::clamp(2.0 * std::min(d_p / kTp, d_v / kTv) - 1.0, 0.0, 1.0);
    }
    s.worst_lo = std::max(s.worst_lo, (tau_lo - lo).cwiseAbs().maxCoeff());
    s.worst_alpha = std::max(s.worst_alpha, (alpha - al).cwiseAbs().maxCoeff());
    if (t < 3.5)
      s.tau_lo_max_at_rest = std::max(s.tau_lo_max_at_rest, tau_lo.cwiseAbs().maxCoeff());
    if (tau_lo[3] > s.tau_lo4_peak) {
      s.tau_lo4_peak = tau_lo[3];
      s.q4_at_peak = q[3];
    }
    if (q_pred.allFinite()) {
      ++s.pred_finite;
    } else {
      ++s.pred_nan;
    }
    s.tau_la_max = std::max(s.tau_la_max, tau_la.cwiseAbs().maxCoeff());

    // The received avatar joints are exactly the avatar's measured ones of the cycle before.
    av_q_history_.insert(av_q_history_.begin(), vec(bus.values(av_q_)));
    if (av_q_history_.size() > 2) av_q_history_.pop_back();
    const Vec7 q_received = vec(bus.values(op_q_avatar_));
    if (!q_received.allFinite()) {
      ++s.q_avatar_nan;
    } else if (av_q_history_.size() == 2 && av_q_history_[1] == q_received) {
      ++s.q_avatar_previous;
    } else {
      ++s.q_avatar_other;
    }

    // Avatar.
    const Vec7 a_cmd = vec(bus.values(av_[0])), a_init = vec(bus.values(av_[1]));
    const Vec7 a_na = vec(bus.values(av_[2])), a_ca = vec(bus.values(av_[3]));
    const double state = bus.values(av_[4])[0];
    const Vec7 a_tau_c = vec(bus.values(av_tau_c_));
    if (!a_tau_c.allFinite() || std::isnan(state)) return;
    if (state != bus.values(av_mode_)[0]) s.state_matches_mode = false;
    if (state == 2.0 ? !a_init.isZero() : !a_cmd.isZero()) s.spring_split = false;
    const Vec7 a_sum = a_cmd + a_init + a_na + a_ca;
    const bool a_moving = bus.values(av_arm_mode_)[0] == 2.0;
    if (have_av_last_ && a_moving && ((a_sum - av_last_).cwiseAbs().array() < 0.999).all()) {
      ++s.avatar_compared;
      s.worst_avatar = std::max(s.worst_avatar, (a_tau_c - a_sum).cwiseAbs().maxCoeff());
    }
    av_last_ = a_tau_c;
    have_av_last_ = a_moving;
  }
  void onEvent(const std::string&, double) override {}
  void onFinish(const ScenarioResult&) override {}

  Stats s;

 private:
  std::vector<SignalId> op_, av_;
  SignalId op_q_, op_dq_, op_tau_c_, av_tau_c_, av_mode_, op_mode_, av_arm_mode_;
  SignalId op_q_avatar_, av_q_;
  std::vector<Vec7> av_q_history_;  // avatar/right/arm/q of the previous cycles, newest first
  Vec7 last_tau_c_{Vec7::Zero()}, av_last_{Vec7::Zero()};
  bool have_last_{false}, have_av_last_{false};
};

Stats run(const std::string& file, const std::string& extra = "") {
  scenario::ParseResult r;
  if (extra.empty()) {
    r = scenario::parseScenarioFile(std::filesystem::path(kRoot) / file);
  } else {
    // The scenario with `extra` (a controllers block) put in front of its operator block.
    std::ifstream in(std::filesystem::path(kRoot) / file);
    std::string text((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
    text.replace(text.find("\noperator:"), 10, "\n" + extra + "operator:");
    r = scenario::parseScenarioText(text, std::filesystem::path(kRoot) / file);
  }
  EXPECT_TRUE(r.ok()) << (r.errors.empty() ? "" : r.errors.front().str());
  Check check;
  RunOptions options;
  options.observer = &check;
  const ScenarioResult result = runScenario(*r.scenario, options);
  EXPECT_TRUE(result.completed) << result.error;
  return check.s;
}

TEST(EngineCtrlSignals, TermsAddUpAndTauLoFollowsThePapersLaw) {
  // The operator's elbow (joint 4) is pulled toward its lower limit -3.0718 rad.
  const Stats s = run("scenarios/ci/operator-limit-avoidance.yaml");
  EXPECT_EQ(s.cycles, 10000);
  EXPECT_GT(s.compared, 9000);   // the rate limiter acts in few cycles
  EXPECT_LT(s.worst_sum, 1e-9);  // eq. tau_o, term by term
  // The avatar's command moves by more than the limiter's 1 Nm per cycle in most cycles of
  // this run (README, "What is not done"): fewer cycles to compare.
  EXPECT_GT(s.avatar_compared, 1000);
  EXPECT_LT(s.worst_avatar, 1e-9);  // eq. tau_a
  EXPECT_LT(s.worst_lo, 1e-9);      // the paper's law, from arm/q and arm/dq
  EXPECT_LT(s.worst_alpha, 1e-9);
  EXPECT_EQ(s.tau_lo_max_at_rest, 0.0);  // far from every limit: no avoidance torque
  // Near the lower limit the torque is positive: it pushes the elbow up, away from it. Where
  // it peaks the joint is inside the 10 deg band.
  EXPECT_GT(s.tau_lo4_peak, 1.0);
  EXPECT_LT(s.q4_at_peak - kQMin[3], kTp);
  EXPECT_TRUE(s.state_matches_mode);
  EXPECT_TRUE(s.spring_split);
  // The predictive model is on by default and the avatar answers: predictions from the first
  // avatar message on (before it, NaN).
  EXPECT_GT(s.pred_finite, 9900);
  EXPECT_GT(s.pred_nan, 0);
  // The model's input, ctrl/q_avatar, is the avatar's arm/q of the cycle before, exactly: the
  // ideal link of this scenario delivers at once, and in a cycle the operator side steps
  // before the avatar side (engine.cpp), so it has what the avatar sent one cycle earlier.
  EXPECT_EQ(s.q_avatar_other, 0);
  EXPECT_GT(s.q_avatar_previous, 9900);
  EXPECT_GT(s.q_avatar_nan, 0);  // before the first avatar message
}

TEST(EngineCtrlSignals, SwitchedOffTermsAreZeroOrNaN) {
  const Stats s = run("scenarios/ci/operator-limit-avoidance.yaml",
                      "controllers:\n  operator: {limit_avoidance_gain: 0, predictive_model: "
                      "false}\n");
  EXPECT_LT(s.worst_sum, 1e-9);
  EXPECT_EQ(s.tau_lo4_peak, 0.0);  // gain 0: no avoidance torque anywhere ...
  EXPECT_GT(s.worst_lo, 0.5);      // ... where the law (gain 1) would have pushed
  EXPECT_LT(s.worst_alpha, 1e-9);  // alpha still scales tau_cmd near the limit
  EXPECT_EQ(s.pred_finite, 0);     // no prediction: NaN throughout
  EXPECT_EQ(s.tau_la_max, 0.0);
  // The measurement is received with the model off too.
  EXPECT_EQ(s.q_avatar_other, 0);
  EXPECT_GT(s.q_avatar_previous, 9900);
}

}  // namespace
}  // namespace hil::engine
