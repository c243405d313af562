# minimum-planar.yaml with the guide agent: the one a scenario gets (on_stall), one planner
# named, for the goal's actor in the DOFs its attraction drives (x, y, theta: an SE(2)
# plan). The local agents drive the mobile into the U as there; when its goal distance stalls,
# the session asks the guide, which plans with OMPL around the U and places the way as
# intermediate targets; the attraction agent follows them, repulsion keeps clear, and the
# mobile reaches its goal with no operator.
name: minimum-planar-guide
mode: lockstep
angle_unit: deg
delta_pos: 0.02
delta_or: 2
stop: {max_ticks: 3000, stall_ticks: 300, stall_epsilon: 0.001}  # under 1 mm of progress in 300 ticks
# One planner, seeded: the same plan every run (the default portfolio's first path wins).
guide: {planners: [RRTConnect]}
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
