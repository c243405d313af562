# A classic potential-field local minimum, the planar case (cheap: ~0.4 s, every agent a process).
# A planar mobile (a 0.4 x 0.3 m box, x/y/theta) starts at (0.15, -2) right in front of the mouth
# of a U-shaped obstacle (a back wall at y = 0.4..0.6 across x = -1.1..1.1, two arms at
# x = +-1 down to y = -0.6); its goal (0, 2) is behind the back wall. Attraction drives it
# straight into the U until its nose touches the back wall (y ~= 0.258); there repulsion (-grad
# of the collision-line length, normalised to delta_pos like every contribution) cancels
# attraction's step: +y against -y in translation, and the heading's error against repulsion's
# turn (2 deg each way), so the box stays pressed against the wall a few mm deep, sliding
# towards x = 0 ever more slowly. The goal distance then stops improving (< 1 mm in 300 ticks)
# and the blackboard ends with exit 2 ("local minimum: operator help needed") at tick ~413,
# final configuration x ~= 0.002 m, y ~= 0.258 m, theta = 4 deg, 1.74 m from the goal.
# repulsion's step_translation (5 cm > delta_pos) makes its central difference see the
# contact as soon as the box touches: with the default step (1e-3 of the body's size, 0.6 mm)
# a box that entered a wall face by a full step sees a constant line length and would tunnel.
# minimum-planar-via.yaml is this scenario with an intermediate target (the operator's help)
# beside the U, at (2.4, 0): from there the straight line to the goal clears the obstacle.
# An operator starting from the stall must first back out of the U: via (0, -1.2) then (2.4, 0)
# succeeds (366 ticks; the stall test watches the goal distance, and a back-out longer than
# stall_ticks would end as a false stall: 200 was too few), while (2.4, 0) alone ends against
# the right arm at (0.75, 0.004, -88 deg), exit 2; once the mobile stands at
# x >= 1.4 beside the U (e.g. (1.5, 0), (2.4, 0), (2, -1)) the agents reach the goal alone.
name: minimum-planar
mode: lockstep
angle_unit: deg
delta_pos: 0.02
delta_or: 2
stop: {max_ticks: 3000, stall_ticks: 300, stall_epsilon: 0.001}  # under 1 mm of progress in 300 ticks
# No guide agent: this scene is the local agents' minimum (minimum-planar-guide.yaml is it with the guide).
guide: {when: off}
environment:
  - {name: u-back, box: {size: [2.2, 0.2, 0.5]}, pose: {xyz: [0, 0.5, 0]}}
  - {name: u-left, box: {size: [0.2, 1.2, 0.5]}, pose: {xyz: [-1.0, 0.0, 0]}}
  - {name: u-right, box: {size: [0.2, 1.2, 0.5]}, pose: {xyz: [1.0, 0.0, 0]}}
actors:
  - name: mobile
    dofs:
      - {name: x, type: translational, lower: -4, upper: 4}
      - {name: y, type: translational, lower: -4, upper: 4}
      - {name: theta, type: rotational, continuous: true}
    start: {x: 0.15, y: -2, theta: 0}
    geometry:
      - {box: {size: [0.4, 0.3, 0.3]}}
targets:
  - {name: goal, position: [0, 2]}
goal: {actor: mobile, target: goal, tolerance: 0.02}
agents:
  - {id: attraction, kind: attraction, actor: mobile, dofs: [x, y, theta], rate: 1,
     params: {target: goal}}
  - {id: repulsion, kind: repulsion, actor: mobile, dofs: [x, y, theta], rate: 1,
     params: {step_translation: 0.05, step_rotation: 5}}
