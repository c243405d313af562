# A box that starts inside an obstacle's corner, drawn to a target that is itself in collision:
# attraction alone ends colliding; with repulsion (at rate 1, so that it dominates the
# attraction at rate 2, as in the paper) the box ends collision-free near the target. The
# repulsion runs the paper's criterion (mode: line), which this scenario demonstrates.
name: box-in-obstacle
# The box starts inside the obstacle: the test is the repulsion freeing it, so the path
# collides from tick 0 (the verdict's path line says so) without counting against it.
allow_path_collisions: true
mode: lockstep
delta_pos: 0.005
delta_or: 1
stop: {max_ticks: 3000, stall_ticks: 400}
environment:
  - {name: obstacle, box: {size: [1, 1, 1]}}
actors:
  - name: part
    dofs:
      - {name: x, type: translational, lower: -3, upper: 3}
      - {name: y, type: translational, lower: -3, upper: 3}
    start: {x: 0.35, y: 0.38}
    geometry:
      - {box: {size: [0.4, 0.4, 0.4]}}
targets:
  - {name: goal, position: [0.6, 0.6]}
goal: {actor: part, target: goal, tolerance: 0.2}
agents:
  - {id: attraction, kind: attraction, actor: part, dofs: [x, y], rate: 2}
  - {id: repulsion, kind: repulsion, actor: part, dofs: [x, y], params: {mode: line}}
