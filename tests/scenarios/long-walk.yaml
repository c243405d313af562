# A long lockstep walk for the fault tests: ~9000 ticks, so there is time to kill an agent
# mid-run. Two attraction agents share the work; either one alone still reaches the goal.
name: long-walk
mode: lockstep
angle_unit: deg
delta_pos: 0.001
delta_or: 1
agent_timeout: 5
stop: {max_ticks: 40000, stall_ticks: 500}
actors:
  - name: mobile
    dofs:
      - {name: x, type: translational, lower: -10, upper: 10}
      - {name: y, type: translational, lower: -10, upper: 10}
      - {name: theta, type: rotational, continuous: true}
    start: {x: -4, y: -2, theta: 0}
targets:
  - {name: goal, position: [4, 2]}
goal: {actor: mobile, target: goal, tolerance: 0.001}
agents:
  - {id: pull-a, kind: attraction, actor: mobile, dofs: [x, y, theta], rate: 1}
  - {id: pull-b, kind: attraction, actor: mobile, dofs: [x, y], rate: 2}
