# minimum-planar.yaml with the operator's help: the same mobile, U-shaped obstacle and goal, and
# attraction passes first through an intermediate target beside the U, at (2.4, 0) (a waypoint).
# The line start -> via runs below the right arm's end, the line via -> goal above the back
# wall's right end, so attraction never pushes into the obstacle and repulsion never has to act:
# the goal (0, 2) is reached collision-free, exit 0, at tick ~304 (~0.3 s, every agent a process).
# Without the via (minimum-planar.yaml) attraction and repulsion balance against the U's back
# wall at (0.002, 0.258) and the run ends with exit 2, a local minimum.
name: minimum-planar-via
mode: lockstep
angle_unit: deg
delta_pos: 0.02
delta_or: 2
stop: {max_ticks: 3000, stall_ticks: 300, stall_epsilon: 0.001}  # under 1 mm of progress in 300 ticks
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
  - {name: via-0, position: [2.4, 0]}   # the operator's intermediate target
goal: {actor: mobile, target: goal, tolerance: 0.02}
# The intermediate target as the database holds it (an agent's own `via` would do the same, but
# a restarted agent would start its list over).
waypoints:
  - {actor: mobile, target: via-0, tolerance: 0.05}
agents:
  - {id: attraction, kind: attraction, actor: mobile, dofs: [x, y, theta], rate: 1,
     params: {target: goal}}
  - {id: repulsion, kind: repulsion, actor: mobile, dofs: [x, y, theta], rate: 1,
     params: {step_translation: 0.05, step_rotation: 5}}
