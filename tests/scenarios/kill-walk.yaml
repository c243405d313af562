# The fault test's walk (Processes.KilledAgentIsNoticedAndTheSessionFinishes): pull-a drives x,
# pull-b drives y, so the goal needs both and the session waits for a killed pull-b to come
# back however fast the ticks run (long-walk, where either agent alone reached the goal, ended
# before the restarted agent had joined when this machine ticked at 5500 ticks/s).
name: kill-walk
mode: lockstep
angle_unit: deg
delta_pos: 0.001
delta_or: 1
agent_timeout: 5
stop: {max_ticks: 200000, stall_ticks: 100000}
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
  - {id: pull-a, kind: attraction, actor: mobile, dofs: [x, theta], rate: 1}
  - {id: pull-b, kind: attraction, actor: mobile, dofs: [y], rate: 2}
