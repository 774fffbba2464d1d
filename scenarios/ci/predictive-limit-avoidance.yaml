scenario: predictive-limit-avoidance
description: >
  The operator drives the right hand outward (0.3 m forward, 0.3 m to the right) to where the
  avatar arm's wrist (joint 5, upper limit 2.8973 rad) cannot follow without crossing its limit.
  The link is under 1 ms, as in the paper: what the predictive avatar model has to beat is the
  avatar's own execution lag (its Cartesian impedance trails the command by about 0.1 s, see
  predictive-model-lead), not a network delay. The model (tau_la) renders the avatar's limit on
  the operator's hand, and the avatar's wrist stops short of its limit: at least 50 mrad from it
  (measured 96 mrad), no limit crossed, no arm stops. Its negative control,
  predictive-limit-avoidance-off, runs the same with the model off: the wrist runs into its
  limit and the avatar stops in joint_position_limits_violation.
duration: 6.0
seed: 4
world: fixtures/worlds/bimanual.yaml
link: {latency: 0.0005, jitter: 0.0001}
controllers:
  operator: {predictive_model: true}
  avatar: {init_duration: 0.5}
operator:
  right:
    hand:
      - {t: 0.0, pose: start}
      - {t: 1.0, pose: start}
      - {t: 4.0, offset: [0.30, -0.30, 0.0]}
criteria:
  - {id: avatar-safe, type: within_limits, arm: avatar/right}
  - {id: avatar-no-stop, type: no_reflex, arm: avatar/right}
  # 50 mrad (2.9 deg) from the wrist's upper limit.
  - {id: wrist-margin, type: signal, signal: avatar/right/arm/q, component: 4, max: 2.8473}
  # The model acts: its prediction gets into the wrist's 10 deg band (t_p) and tau_la pushes.
  - {id: tau-la-acts, type: signal, signal: operator/right/ctrl/tau_la, component: norm, reaches: 0.5}
  - {type: within_limits, arm: operator/right}
  - {type: no_reflex, arm: operator/right}
