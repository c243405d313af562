# The operator alone drives a planar mobile (Operator.* tests): realtime at 50 ticks/s, no goal,
# so the session runs until stopped or max_ticks; what moved the mobile is the operator's
# deflection, read from a (test) spacenavd or a recording, normalised to delta_pos per tick.
name: operator-drive
mode: realtime
tick_period: 0.02
angle_unit: deg
delta_pos: 0.01
delta_or: 1
stop: {max_ticks: 100000, stall_ticks: 100000}
actors:
  - name: mobile
    dofs:
      - {name: x, type: translational, lower: -10, upper: 10}
      - {name: y, type: translational, lower: -10, upper: 10}
      - {name: theta, type: rotational, continuous: true}
    start: {x: 0, y: 0, theta: 0}
agents:
  - {id: operator, kind: operator, actor: mobile, dofs: [x, y, theta], rate: 1}
