# The built-in scenario of dmu-blackboard (compiled in from this file): a planar mobile
# (x, y, theta) drawn to a target across the floor while a drift agent pushes it sideways every
# third tick — the smallest scene that shows rates, normalisation and arbitration at work.
name: planar-mobile
mode: lockstep
angle_unit: deg
delta_pos: 0.02
delta_or: 2
stop: {max_ticks: 5000, stall_ticks: 200}
actors:
  - name: mobile
    dofs:
      - {name: x, type: translational, lower: -10, upper: 10}
      - {name: y, type: translational, lower: -10, upper: 10}
      - {name: theta, type: rotational, continuous: true}
    start: {x: -4, y: -3, theta: 0}
targets:
  - {name: goal, position: [4, 3, 0]}
goal: {actor: mobile, target: goal, tolerance: 0.02}
agents:
  - {id: attraction, kind: attraction, actor: mobile, dofs: [x, y, theta], rate: 1,
     params: {target: goal}}
  - {id: drift, kind: constant, actor: mobile, dofs: [x, y], rate: 3,
     params: {delta: {x: 0.3, y: -1}}}
