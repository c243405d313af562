# A realtime walk for the partition test (tests/faults/test_hosts.cpp): ~900 ticks at 100 a
# second, so an agent's host can be cut off for 3 s and come back before the end. Either
# attraction agent alone reaches the goal.
name: partition-walk
mode: realtime
tick_period: 0.01
angle_unit: deg
delta_pos: 0.01
delta_or: 1
stop: {max_ticks: 5000, stall_ticks: 1000}
actors:
  - name: mobile
    dofs:
      - {name: x, type: translational, lower: -10, upper: 10}
      - {name: y, type: translational, lower: -10, upper: 10}
      - {name: theta, type: rotational, continuous: true}
    start: {x: -4, y: -2, theta: 0}
targets:
  - {name: goal, position: [4, 2]}
goal: {actor: mobile, target: goal, tolerance: 0.01}
agents:
  - {id: pull-a, kind: attraction, actor: mobile, dofs: [x, y, theta]}
  - {id: pull-b, kind: attraction, actor: mobile, dofs: [x, y, theta]}
