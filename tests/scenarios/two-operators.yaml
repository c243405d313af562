# Several operators in one session (Operator.SeveralBridgesDriveTheirOwnActorOrTheSameOne):
# op-a drives mobile-a, op-b drives mobile-b, op-c drives mobile-a too; each contribution is
# normalised to delta_pos and the blackboard sums them, as for any agents.
name: two-operators
mode: lockstep
angle_unit: deg
delta_pos: 0.01
delta_or: 1
stop: {max_ticks: 50, stall_ticks: 1000}
actors:
  - name: mobile-a
    dofs:
      - {name: x, type: translational, lower: -10, upper: 10}
      - {name: y, type: translational, lower: -10, upper: 10}
      - {name: theta, type: rotational, continuous: true}
    start: {x: 0, y: 0, theta: 0}
  - name: mobile-b
    dofs:
      - {name: x, type: translational, lower: -10, upper: 10}
      - {name: y, type: translational, lower: -10, upper: 10}
      - {name: theta, type: rotational, continuous: true}
    start: {x: 5, y: 0, theta: 0}
agents:
  - {id: op-a, kind: operator, actor: mobile-a, dofs: [x, y, theta]}
  - {id: op-b, kind: operator, actor: mobile-b, dofs: [x, y, theta]}
  - {id: op-c, kind: operator, actor: mobile-a, dofs: [x, y, theta]}
