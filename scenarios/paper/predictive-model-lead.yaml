scenario: predictive-model-lead
description: >
  The paper's Fig. 6: the predicted avatar joints (operator/right/ctrl/q_avatar_pred) run ahead
  of the measured ones as the operator side receives them (ctrl/q_avatar) during a grasping
  motion: a fast reach forward and up (0.15 m in 0.5 s), then a slow approach down to the grasp.
  It stays clear of every joint limit (the avatar's closest, joint 5, 0.29 rad away), so tau_la
  is zero and does not shape the motion. The link is under 1 ms (0.5 ms), as in the paper, so
  the lag is the avatar's own execution lag: its Cartesian impedance trails the commanded pose.
  The paper gives no stiffness ("empirically tuned"), only the lag it causes, up to 200 ms. A
  spring-damper K, D = 2 sqrt(K) following a goal at constant speed trails it by
  D/K = 2/sqrt(K); the fast segment adds the arm's inertia. Measured lead of this motion:
  97 ms at the controller default 800 N/m, 40 Nm/rad (D/K 71 ms), 161 ms at 400 N/m, 20 Nm/rad
  (D/K 100 ms), 262 ms at 200 N/m, 10 Nm/rad (D/K 141 ms). This scenario runs the avatar at
  400 N/m and 20 Nm/rad, half the default: the lag then falls inside the paper's range. The
  criterion: the lead that best aligns the two q1 (least squares over shifts of +-0.4 s) is at
  least 100 ms and at most 250 ms (the paper's 200 ms with room; much longer would mean the
  prediction has come loose from the measured joints), and at that lead the RMS difference is at
  most 0.06 rad, a tenth of q1's 0.60 rad swing in the window (measured 0.028 rad; unshifted the
  difference is 0.138 rad, more than twice the bound). With the model off there is no
  prediction (NaN) and the criterion fails.
duration: 3.0
seed: 5
world: fixtures/worlds/bimanual.yaml
link: {latency: 0.0005, jitter: 0.0001}
controllers:
  avatar:
    init_duration: 0.5
    stiffness: [400, 400, 400, 20, 20, 20]
    damping: [40.0, 40.0, 40.0, 8.94, 8.94, 8.94]   # 2 sqrt(stiffness)
operator:
  right:
    hand:
      - {t: 0.0, pose: start}
      - {t: 1.2, pose: start}
      - {t: 1.7, offset: [0.08, 0.05, 0.12]}     # the fast reach, forward and up
      - {t: 2.4, offset: [0.10, 0.06, 0.08]}     # the slow approach down to the grasp
criteria:
  - {id: prediction-leads, type: lead, signal: operator/right/ctrl/q_avatar_pred, reference: operator/right/ctrl/q_avatar, component: 0, min_lead: 0.1, max_lead: 0.25, max_error: 0.06, search: 0.4, during: [1.1, 2.0]}
  - {type: no_reflex, arm: all}
  - {type: within_limits, arm: all}
