scenario: link-cut-hold-off
description: >
  Negative control of link-cut-drift: the same run and the same criteria with the avatar's
  hold on a stale command broken on purpose (stale_timeout and max_command_age of 100 s: no
  gap and no age is ever stale in this run). The arms keep following the last command they
  got, never hold, and drift past every speed's bound (the lag of the impedance behind a moving
  goal, v D/S, plus its overshoot). It passes only when exactly those criteria fail.
duration: 4.4
seed: 1
world: fixtures/worlds/bimanual.yaml
link: {latency: 0.002, jitter: 0.0005}
controllers:
  # The hold on a stale command broken on purpose: no gap and no age is ever stale in this run.
  avatar: {init_duration: 0.5, stale_timeout: 100.0, max_command_age: 100.0}
operator:
  right:
    hand:
      - {t: 0.0, pose: start}
      - {t: 0.8, pose: start}
      - {t: 2.1, offset: [0.039, 0.0, 0.0]}     # 3 cm/s forward
      - {t: 4.4, offset: [0.062, 0.0, 0.0]}     # 1 cm/s forward
  left:
    hand:
      - {t: 0.0, pose: start}
      - {t: 0.8, pose: start}
      - {t: 2.1, offset: [0.0, 0.0, 0.13]}      # 10 cm/s up, then still
events:
  - {id: cut-fast, at: 1.8, action: link_outage, direction: both, duration: 0.3}
  - {id: cut-slow, at: 3.8, action: link_outage, direction: both, duration: 0.3}
criteria:
  - {id: drift-3cm, type: holds_pose, arm: avatar/right, during: cut-fast, max_drift: 0.003,
     description: "3 cm/s: within what the operator moves in 0.1 s"}
  - {id: drift-10cm, type: holds_pose, arm: avatar/left, during: cut-fast, max_drift: 0.010}
  - {id: drift-1cm, type: holds_pose, arm: avatar/right, during: cut-slow, max_drift: 0.001}
  - {id: right-holds-fast, type: signal, signal: avatar/right/arm/controller_mode, max: 0,
     during: [1.83, 2.1], description: "0 = hold, from 30 ms after the cut to its end"}
  - {id: left-holds-fast, type: signal, signal: avatar/left/arm/controller_mode, max: 0,
     during: [1.83, 2.1]}
  - {id: right-holds-slow, type: signal, signal: avatar/right/arm/controller_mode, max: 0,
     during: [3.83, 4.1]}
  - {id: right-back, type: signal, signal: avatar/right/arm/controller_mode, min: 2, max: 2,
     during: [3.0, 3.8], description: "2 = teleop again before the second cut"}
  - {id: left-back, type: signal, signal: avatar/left/arm/controller_mode, min: 2, max: 2,
     during: [3.0, 3.8]}
  - {type: no_reflex, arm: all}
  - {type: within_limits, arm: all}
expect: {fail: [drift-3cm, drift-10cm, drift-1cm, right-holds-fast, left-holds-fast,
               right-holds-slow]}
