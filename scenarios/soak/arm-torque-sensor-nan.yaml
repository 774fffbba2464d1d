scenario: arm-torque-sensor-nan
description: >
  The avatar's right arm's joint torque sensors (tau_J) read NaN for 0.5 s, then carry a 5 Nm
  bias for 0.5 s, while the operator moves. The avatar's control law does not use tau_J (FCI's
  own collision detection runs on the robot), so nothing of it reaches a command: the arm keeps
  teleoperating, no limit, no stop.
duration: 3.0
seed: 1
world: fixtures/worlds/bimanual.yaml
link: {latency: 0.002, jitter: 0.0005}
controllers:
  avatar: {init_duration: 0.5}
operator:
  right:
    hand:
      - {t: 0.0, pose: start}
      - {t: 0.8, pose: start}
      - {t: 3.0, offset: [0.05, 0.0, 0.0]}
events:
  - {id: nan, at: 1.0, action: sensor_fault, sensor: avatar/right/arm, kind: nan, duration: 0.5}
  - {id: bias, at: 1.6, action: sensor_fault, sensor: avatar/right/arm, kind: bias, value: 5.0,
     duration: 0.5}
criteria:
  - {id: teleop, type: signal, signal: avatar/right/arm/controller_mode, min: 2, max: 2,
     during: [0.8, 3.0]}
  - {id: tracks, type: tracking, arm: avatar/right, max_error: 0.01, during: [1.0, 3.0]}
  - {id: finite-command, type: signal, signal: avatar/right/arm/tau_c, component: norm, max: 40.0,
     during: [0.8, 3.0]}
  - {type: no_reflex, arm: all}
  - {type: within_limits, arm: all}
