# Geometry over DDS: a 1,000,000-triangle sphere in the environment must reach an agent
# process that has no file of it. The part is a small box far from the sphere.
name: million-triangles
mode: lockstep
delta_pos: 0.01
delta_or: 1
stop: {max_ticks: 20, stall_ticks: 100}
startup_timeout: 120  # geometry transfer and hierarchy build on a busy machine
environment:
  - {name: dome, sphere: {radius: 1, segments: 1002}}  # 1,002,000 triangles
actors:
  - name: part
    dofs:
      - {name: x, type: translational, lower: -10, upper: 10}
      - {name: y, type: translational, lower: -10, upper: 10}
    start: {x: 5, y: 0}
    geometry:
      - {box: {size: [0.2, 0.2, 0.2]}}
agents:
  - {id: repulsion, kind: repulsion, actor: part, dofs: [x, y]}
