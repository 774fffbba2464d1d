# The avatar station of tests/cli/station.sh, started (again) while the operator station runs:
# it fades in from where its arm is to the operator's command over init_duration (3 s: hold or
# init only before 2.8 s, teleoperation from 3.5 s), tracks, and when the operator process
# ends holds where it was (`silent`: the newest command is 100 ms old).
scenario: station-kill
duration: 9.0
seed: 3
world: ../../../fixtures/worlds/bimanual.yaml
link: {latency: 0.001}
events:
  - {id: silent, when: {signal: link/up/delay, above: 0.1}, action: mark, duration: 1.0}
criteria:
  - {id: fades-in, type: signal, signal: avatar/right/ctrl/state, max: 1, during: [0.0, 2.8]}
  - {id: teleop, type: signal, signal: avatar/right/ctrl/state, min: 2, max: 2,
     during: [3.5, 5.5]}
  - {id: tracks, type: tracking, arm: avatar/right, max_error: 0.02, during: [3.5, 5.5]}
  - {id: holds-when-silent, type: signal, signal: avatar/right/ctrl/state, max: 0,
     during: silent}
  - {id: right-holds, type: holds_pose, arm: avatar/right, during: silent, max_drift: 0.005}
  - {type: no_reflex, arm: avatar/right}
