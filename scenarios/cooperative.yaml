# A cooperative session of the paper's kind (deploy/run-multihost.sh spreads it over hosts):
# two operators, each driving an actor from a host of their own, with the automatic agents on
# others. The cart's way to the dock is barred by a pillar: its attraction and repulsion alone
# would stall in front of it; its operator (op-cart) pushes it past. The crate is carried to
# the bay by its agents while its operator (op-crate) nudges it off the cart's way. Lockstep:
# with the operators' recordings replayed by tick the session is the same on one host or on
# many. The recordings are cooperative/op-cart.rec and cooperative/op-crate.rec.
name: cooperative
mode: lockstep
angle_unit: deg
delta_pos: 0.01
delta_or: 1
stop: {max_ticks: 4000, stall_ticks: 400}
environment:
  - {name: floor, box: {size: [8, 6, 0.05]}, pose: {xyz: [0, 0, -0.025]}}
  - {name: pillar, box: {size: [0.4, 0.4, 1.5]}, pose: {xyz: [0, 0, 0.75]}}
actors:
  - name: cart
    dofs:
      - {name: x, type: translational, lower: -4, upper: 4}
      - {name: y, type: translational, lower: -3, upper: 3}
      - {name: theta, type: rotational, continuous: true}
    start: {x: -2, y: 0.05, theta: 0}
    geometry:
      - {name: cart-body, box: {size: [0.6, 0.4, 0.5]}, pose: {xyz: [0, 0, 0.3]}}
  - name: crate
    dofs:
      - {name: x, type: translational, lower: -4, upper: 4}
      - {name: y, type: translational, lower: -3, upper: 3}
      - {name: theta, type: rotational, continuous: true}
    start: {x: 2, y: -1.2, theta: 0}
    geometry:
      - {name: crate-body, box: {size: [0.5, 0.5, 0.5]}, pose: {xyz: [0, 0, 0.3]}}
targets:
  - {name: dock, position: [2.5, 0]}
  - {name: bay, position: [-2.5, -1.6]}
goal: {actor: cart, target: dock, tolerance: 0.05}
agents:
  - {id: pull-cart, kind: attraction, actor: cart, dofs: [x, y, theta], params: {target: dock}}
  - {id: keep-cart, kind: repulsion, actor: cart, dofs: [x, y, theta]}
  - {id: pull-crate, kind: attraction, actor: crate, dofs: [x, y, theta], params: {target: bay}}
  - {id: keep-crate, kind: repulsion, actor: crate, dofs: [x, y, theta]}
  - {id: op-cart, kind: operator, actor: cart, dofs: [x, y, theta]}
  - {id: op-crate, kind: operator, actor: crate, dofs: [x, y, theta]}
