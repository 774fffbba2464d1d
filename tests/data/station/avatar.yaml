# The avatar station of tests/cli/station.sh, started (again) while the operator station runs:
# it fades in from where its arm is to the operator's command over init_duration (1.5 s here:
# hold or init only before 1.4 s, then teleoperation), tracks, and when the operator process ends holds
# where it was (`silent`: the newest command is 100 ms old). The teleoperation is asked to be
# reached, not kept: a loaded machine that starves a loop for 20 ms makes the command stale, and
# the arm then holds and fades in again, as it should.
scenario: station-kill
duration: 9.0
seed: 3
world: ../../../fixtures/worlds/bimanual.yaml
link: {latency: 0.001}
controllers: {avatar: {init_duration: 1.5}}
events:
  - {id: silent, when: {signal: link/up/delay, above: 0.1}, action: mark, duration: 1.0}
criteria:
  - {id: fades-in, type: signal, signal: avatar/right/ctrl/state, max: 1, during: [0.0, 1.4]}
  - {id: teleop, type: signal, signal: avatar/right/ctrl/state, reaches: 2, during: [1.5, 5.5]}
  - {id: tracks, type: tracking, arm: avatar/right, max_error: 0.02, during: [4.0, 5.5]}
  - {id: holds-when-silent, type: signal, signal: avatar/right/ctrl/state, max: 0,
     during: silent}
  - {id: right-holds, type: holds_pose, arm: avatar/right, during: silent, max_drift: 0.005}
  - {type: no_reflex, arm: avatar/right}
  # The one-way latency from the endpoint's clock estimate: at least the 1 ms injected at the
  # sender, less the estimate's error bound (half the smallest round trip: well under 0.5 ms on
  # loopback); at most the latency, a tick of each loop and what a loaded machine adds.
  - {id: latency, type: signal, signal: link/up/latency, min: 0.0005, max: 0.1,
     during: [1.0, 5.0]}
