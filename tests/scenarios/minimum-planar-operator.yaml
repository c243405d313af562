# minimum-planar.yaml (the U-shaped local minimum) with an operator agent (Operator.* tests).
# Without operator input it stalls like minimum-planar (exit 2, tick ~413, pressed against the
# U's back wall). operator-minimum.rec is what an operator does about it: at tick 150, with the
# mobile stuck, two presses of button 1 give the agents the two intermediate targets of the
# operator's list, out of the U (back-out) and beside it (beside); from there attraction and
# repulsion reach the goal alone. Replayed by tick, the run is the same every time.
name: minimum-planar-operator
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
  - {name: back-out, position: [0, -1.2]}
  - {name: beside, position: [2.4, 0]}
goal: {actor: mobile, target: goal, tolerance: 0.02}
agents:
  - {id: attraction, kind: attraction, actor: mobile, dofs: [x, y, theta], rate: 1,
     params: {target: goal}}
  - {id: repulsion, kind: repulsion, actor: mobile, dofs: [x, y, theta], rate: 1,
     params: {step_translation: 0.05, step_rotation: 5}}
  - {id: operator, kind: operator, actor: mobile, dofs: [x, y, theta], rate: 1,
     params: {targets: [back-out, beside], tolerance: 0.05}}
