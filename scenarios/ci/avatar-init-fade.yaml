scenario: avatar-init-fade
description: >
  The operator starts moving both hands at 1 s, while the avatar is still fading in (init,
  3 s). The avatar fades from its held pose to the operator's command without a jolt (bounded
  commanded torque), is teleoperating after the fade and then tracks.
duration: 10.0
seed: 5
world: fixtures/worlds/bimanual.yaml
controllers:
  avatar: {init_duration: 3.0}
operator:
  right:
    hand:
      - {t: 0.0, pose: start}
      - {t: 1.0, pose: start}
      - {t: 2.5, offset: [0.08, 0.05, 0.08]}
  left:
    hand:
      - {t: 0.0, pose: start}
      - {t: 1.0, pose: start}
      - {t: 2.5, offset: [0.06, -0.05, 0.10]}
criteria:
  - {id: teleop-after-fade, type: signal, signal: avatar/right/arm/controller_mode, min: 2, max: 2,
     during: [3.5, 10.0], description: "2 = teleop"}
  - {id: smooth-torque, type: signal, signal: avatar/right/arm/tau_c, component: norm, max: 30.0,
     during: [0.0, 3.5]}
  - {type: tracking, arm: avatar/right, max_error: 0.02, during: [4.0, 10.0]}
  - {type: tracking, arm: avatar/left, max_error: 0.02, during: [4.0, 10.0]}
  - {type: no_reflex, arm: all}
  - {type: within_limits, arm: all}
