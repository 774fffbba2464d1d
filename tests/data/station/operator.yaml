# The operator station of tests/cli/station.sh: the modelled person moves the right handle 5 cm
# in 3 s and holds it. Killing the avatar process must leave this station safe within 100 ms:
# from the moment the newest avatar message is 100 ms old (`silent`), no avatar wrench is
# rendered (tau_h = 0) for the second that follows.
scenario: station-kill
duration: 13.0
seed: 3
world: ../../../fixtures/worlds/bimanual.yaml
link: {latency: 0.001}
operator:
  right:
    hand:
      - {t: 0.0, pose: start}
      - {t: 3.0, offset: [0.05, 0.0, 0.0]}
events:
  - {id: silent, when: {signal: link/down/delay, above: 0.1}, action: mark, duration: 1.0}
criteria:
  - {id: no-feedback-when-silent, type: signal, signal: operator/right/ctrl/tau_h,
     component: norm, max: 0.0, during: silent}
  - {id: left-no-feedback-when-silent, type: signal, signal: operator/left/ctrl/tau_h,
     component: norm, max: 0.0, during: silent}
  - {type: within_limits, arm: operator/right}
  # As the avatar's (tests/data/station/avatar.yaml), while the first avatar runs.
  - {id: latency, type: signal, signal: link/down/latency, min: 0.0005, max: 0.1,
     during: [1.0, 4.0]}
