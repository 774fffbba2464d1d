scenario: link-latency
description: >
  The link runs 150 ms late both ways, more than the 100 ms the avatar's old age rule allowed
  (which held the arm for good): commands still arrive every 1 ms, so they are not stale and the
  arm teleoperates. At 2.5 s the latency steps up to 350 ms for 0.8 s: for 200 ms nothing
  arrives, a real gap, and the arm holds and fades in again; stepping back down opens no gap.
duration: 4.0
seed: 1
world: fixtures/worlds/bimanual.yaml
link: {latency: 0.15, jitter: 0.0005}
controllers:
  avatar: {init_duration: 0.5}
operator:
  right:
    hand:
      - {t: 0.0, pose: start}
      - {t: 0.8, pose: start}
      - {t: 2.8, offset: [0.05, 0.0, 0.0]}
events:
  - {id: slower, at: 2.5, action: link, direction: both, latency: 0.35, duration: 0.8}
criteria:
  - {id: latency-is-no-outage, type: signal, signal: avatar/right/arm/controller_mode, min: 2,
     max: 2, during: [0.8, 2.64], description: "teleop throughout under 150 ms of latency"}
  - {id: left-teleop, type: signal, signal: avatar/left/arm/controller_mode, min: 2, max: 2,
     during: [0.8, 2.64]}
  - {id: tracks-late, type: tracking, arm: avatar/right, max_error: 0.01, during: [1.0, 2.5]}
  - {id: step-is-a-gap, type: signal, signal: avatar/right/arm/controller_mode, max: 0,
     during: [2.7, 2.84], description: "the 200 ms without arrivals after the step up: hold"}
  - {id: step-down-no-gap, type: signal, signal: avatar/right/arm/controller_mode, min: 2,
     max: 2, during: [3.4, 4.0]}
  - {type: no_reflex, arm: all}
  - {type: within_limits, arm: all}
