# Both stations of tests/tools/station_hostile.sh (each process judges its own criteria): the
# operator moves the right hand 5 cm in 3 s while a hostile party on loopback attacks both
# stations from 2 s to 4 s; the avatar still fades in, tracks and nothing stops.
scenario: hostile
duration: 9.0
seed: 5
world: ../../../fixtures/worlds/bimanual.yaml
link: {latency: 0.001}
controllers: {avatar: {init_duration: 1.5}}
operator:
  right:
    hand:
      - {t: 0.0, pose: start}
      - {t: 1.0, pose: start}
      - {t: 4.0, offset: [0.05, 0.0, 0.0]}
criteria:
  - {id: teleop, type: signal, signal: avatar/right/ctrl/state, reaches: 2, during: [1.5, 6.0]}
  - {id: tracks, type: tracking, arm: avatar/right, max_error: 0.02, during: [6.0, 8.5]}
  - {type: no_reflex, arm: all}
  - {type: within_limits, arm: all}
