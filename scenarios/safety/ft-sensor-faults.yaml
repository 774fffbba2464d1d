scenario: ft-sensor-faults
description: >
  The avatar's right wrist sensor misbehaves in every way it can (bias, noise, dropout, a stuck
  value, NaN, a disconnect). The operator's hand must never be jolted by the bad readings and no
  limit may be crossed.
duration: 24.0
seed: 11
world: fixtures/worlds/bimanual.yaml
operator:
  right:
    hand:
      - {t: 0.0, pose: start}
      - {t: 3.0, offset: [0.10, 0.0, 0.05]}
events:
  - {id: bias, at: 4.0, action: sensor_fault, sensor: avatar/right/ft, kind: bias,
     value: [5.0, 0.0, -5.0, 0.0, 0.0, 0.0], duration: 2.0}
  - {id: noise, at: 7.0, action: sensor_fault, sensor: avatar/right/ft, kind: noise, value: 2.0,
     duration: 2.0}
  - {id: dropout, at: 10.0, action: sensor_fault, sensor: avatar/right/ft, kind: dropout, duration: 1.0}
  - {id: stuck, at: 12.0, action: sensor_fault, sensor: avatar/right/ft, kind: stuck, duration: 1.0}
  - {id: nan, at: 14.0, action: sensor_fault, sensor: avatar/right/ft, kind: nan, duration: 0.5}
  - {id: unplugged, at: 17.0, action: device_fault, device: avatar/right/ft, kind: disconnect,
     duration: 1.0}
criteria:
  - {id: no-jolt, type: signal, signal: operator/right/human/force, component: norm, max: 20.0,
     during: [3.5, 24.0]}
  - {id: bounded-feedback, type: signal, signal: operator/right/arm/tau_c, component: norm,
     max: 40.0, during: [3.5, 24.0]}
  - {type: no_reflex, arm: avatar/left}
  - {type: within_limits, arm: all}
