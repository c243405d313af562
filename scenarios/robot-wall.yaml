# The paper's robot-to-wall task (§II.E, Fig. 8): a mobile arm (models/robot, UR5 dimensions)
# drives its base toward a wall; its wrist camera must see, and its probe touch square to the
# wall, a target above a cabinet that stands against the wall, while the joints keep clear of
# the cabinet and the inverse kinematics keeps the arm in its aspect.
name: robot-wall
mode: lockstep
angle_unit: deg
delta_pos: 0.01
delta_or: 0.5
stop: {max_ticks: 4000, stall_ticks: 300, stall_epsilon: 0.0005}
environment:
  - {name: floor, box: {size: [6.0, 6.0, 0.05]}, pose: {xyz: [0, 0.5, -0.025]}}
  - {name: wall, box: {size: [4.0, 0.10, 2.5]}, pose: {xyz: [0, 2.05, 1.25]}}
  - {name: cabinet, box: {size: [1.0, 0.50, 0.80]}, pose: {xyz: [0, 1.75, 0.40]}}
actors:
  - name: robot
    urdf: ../models/robot/mobile-ur5.urdf
    dofs:
      - {name: x, type: translational, lower: -2, upper: 2}
      - {name: y, type: translational, lower: -2, upper: 2}
      - {name: theta, type: rotational, continuous: true}
    # The database keeps the arm in its aspect, whatever the agents' sum (Wenger, Chedmail).
    keep_aspect: {link: tool, axis: [0, 0, 1],
                  dofs: [shoulder_pan, shoulder_lift, elbow, wrist_1, wrist_2, wrist_3]}
    # The arm folded over the cart, in the aspect (elbow, wrist) it works in at the wall.
    start: {x: 0.4, y: -0.6, theta: 20, shoulder_pan: 90, shoulder_lift: -90, elbow: -100,
            wrist_1: -30, wrist_2: 60, wrist_3: 0}
targets:
  - {name: spot, position: [0.0, 2.0, 1.05], body: wall}
# Success: the probe's tip on the spot, square to the wall; the camera sees it (segment and a
# 4 mm cone free, within 30 deg of its axis); nothing collides. Not a 1 cm cone: the probe
# (1 cm radius) ends 1 cm short of its tip, so its end lies inside any 1 cm cone around the spot
# it touches, from wherever the camera looks.
task: {kind: visibility, actor: robot, target: spot, eye: camera, cone_min: 0.004,
       field_of_view: 30,
       reach: {link: tool, axis: [0, 0, 1], direction: [0, 1, 0], tolerance: 0.01,
               orientation_tolerance: 3}}
agents:
  # 0.82 m: at 0.8 the cart, turned 8.5 deg toward the spot, touches the cabinet by 0.3 mm.
  - {id: base, kind: attraction, actor: robot, dofs: [x, y, theta], rate: 2,
     params: {target: spot, standoff: 0.82}}
  - {id: arm, kind: ik, actor: robot,
     dofs: [shoulder_pan, shoulder_lift, elbow, wrist_1, wrist_2, wrist_3],
     params: {target: spot, link: tool, axis: [0, 0, 1], direction: [0, 1, 0],
              tolerance: 0.006, orientation_tolerance: 2, reach: 0.95}}
  # Clearance mode, 2 cm: at the goal the probe's body ends 1 cm before the wall (its tip on the
  # spot) and the base stands 1.6 cm from the cabinet; the default 5 Δpos (5 cm) held the base
  # back out of the arm's reach.
  - {id: repulsion, kind: repulsion, actor: robot,
     dofs: [x, y, theta, shoulder_pan, shoulder_lift, elbow, wrist_1, wrist_2, wrist_3],
     params: {safety_distance: 0.02}}
  - {id: visual, kind: visibility, actor: robot, dofs: [x, y, theta], rate: 2,
     params: {target: spot, eye: camera, cone_min: 0.004, cone_max: 0.03}}
  # The manikin's head agent, unchanged, turns the camera with the wrist (at a lower priority
  # than the inverse kinematics).
  - {id: cone, kind: head, actor: robot, dofs: [wrist_1, wrist_2], rate: 3,
     params: {target: spot, eye: camera}}
