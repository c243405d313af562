# The walk-through's scenario (docs/adding-an-agent-kind.md): the planar mobile of
# scenarios/planar-mobile.yaml drawn to its target while a hold agent turns its heading from
# 40 deg back to 0. It runs in a build whose registry has hold (the document's steps 2 and 3).
name: hold
mode: lockstep
delta_pos: 0.02
delta_or: 2
stop: {max_ticks: 5000, stall_ticks: 200}
actors:
  - name: mobile
    dofs:
      - {name: x, type: translational, lower: -10, upper: 10}
      - {name: y, type: translational, lower: -10, upper: 10}
      - {name: theta, type: rotational, continuous: true}
    geometry:
      - {name: chassis, box: {size: [0.6, 0.4, 0.3]}, pose: {xyz: [0, 0, 0.15]}}
    start: {x: -4, y: -3, theta: 40}
targets:
  - {name: goal, position: [4, 3, 0]}
goal: {actor: mobile, target: goal, tolerance: 0.02}
agents:
  - {id: attraction, kind: attraction, actor: mobile, dofs: [x, y], params: {target: goal}}
  - {id: hold, kind: hold, actor: mobile, dofs: [theta], params: {home: 0, dedband: 0.05}}
