# bottle-trap.yaml without the operator's help, and with a coaming round the trap: a 30 cm lip
# on the floor along its four edges (aft x -0.35..0.35 at y 0.55..0.6). Attraction alone pulls
# the bottle straight for its cradle: down and forward along the floor into the foot of the aft
# lip, where lip and floor both face the pull (a local minimum; on the way repulsion tips the
# bottle against its limits). The guide plans before the others move (`when: at_start`), for the
# goal's actor, the bottle, in the DOFs its attraction drives (x, y, z): the lift over the lip and
# the way down into the cradle, upright as it starts. The bottle's attraction follows its
# intermediate targets, repulsion keeps it clear, and the manikin walks with the bottle and keeps
# its hands on it as in bottle-trap.yaml.
name: bottle-trap-blocked
mode: lockstep
angle_unit: deg
delta_pos: 0.01
delta_or: 1
stop: {max_ticks: 4000, stall_ticks: 300, stall_epsilon: 0.0005}
# One planner, seeded: the same plan, so the same run, every time (lockstep).
guide: {when: at_start, planners: [RRTConnect]}
environment:
  # The cockpit floor around the trap (x -0.3..0.3, y 0.6..1.1), 3 cm thick.
  - {name: floor-left, box: {size: [1.2, 3.0, 0.03]}, pose: {xyz: [-0.9, 0.5, -0.015]}}
  - {name: floor-right, box: {size: [1.2, 3.0, 0.03]}, pose: {xyz: [0.9, 0.5, -0.015]}}
  - {name: floor-aft, box: {size: [0.6, 1.6, 0.03]}, pose: {xyz: [0, -0.2, -0.015]}}
  - {name: floor-fwd, box: {size: [0.6, 0.9, 0.03]}, pose: {xyz: [0, 1.55, -0.015]}}
  # The bay below: its floor, and the bottle's cradle.
  - {name: bay-floor, box: {size: [3.0, 3.0, 0.05]}, pose: {xyz: [0, 0.5, -0.925]}}
  - {name: cradle, box: {size: [0.30, 0.30, 0.50]}, pose: {xyz: [0, 0.85, -0.65]}}
  # The coaming: a lip 5 cm thick, 30 cm tall, round the opening.
  - {name: lip-aft, box: {size: [0.70, 0.05, 0.30]}, pose: {xyz: [0, 0.575, 0.15]}}
  - {name: lip-fwd, box: {size: [0.70, 0.05, 0.30]}, pose: {xyz: [0, 1.125, 0.15]}}
  - {name: lip-left, box: {size: [0.05, 0.50, 0.30]}, pose: {xyz: [-0.325, 0.85, 0.15]}}
  - {name: lip-right, box: {size: [0.05, 0.50, 0.30]}, pose: {xyz: [0.325, 0.85, 0.15]}}
actors:
  - name: manikin
    urdf: ../models/manikin/manikin.urdf
    dofs:
      - {name: x, type: translational, lower: -1.5, upper: 1.5}
      - {name: y, type: translational, lower: -1.5, upper: 2.0}
      - {name: theta, type: rotational, continuous: true}
    # Holding the bottle in front of the chest.
    start: {x: 0, y: -0.4, theta: 0, left_shoulder_flexion: 40, right_shoulder_flexion: 40,
            left_elbow: 60, right_elbow: 60}
    support: {links: [left_foot, right_foot], tolerance: 0.01}  # on the floor at every tick
  - name: bottle
    dofs:
      - {name: x, type: translational, lower: -1.5, upper: 1.5}
      - {name: y, type: translational, lower: -1.5, upper: 2.0}
      - {name: z, type: translational, lower: -0.8, upper: 1.5}
      - {name: roll, type: rotational, lower: -30, upper: 30}
      - {name: pitch, type: rotational, lower: -30, upper: 30}
      - {name: yaw, type: rotational, lower: -30, upper: 30}
    start: {x: 0, y: 0.0, z: 0.80}
    geometry:
      # Held: the hands may touch it (a grasp is a contact, not a collision).
      - {name: bottle-body, cylinder: {radius: 0.09, length: 1.0, segments: 24},
         may_touch: [manikin.left_hand, manikin.right_hand]}
targets:
  - {name: seat, position: [0, 0.85, 0.10]}
goal: {actor: bottle, target: seat, tolerance: 0.03}
agents:
  - {id: carry, kind: attraction, actor: bottle, dofs: [x, y, z], rate: 3,
     params: {target: seat}}
  # Clearance mode, 2 cm: the forearms hold the bottle 6-7.5 cm off, and in its seat it stands
  # on the cradle (within the goal's 3 cm). With the default 5 Δpos (5 cm) the two repulsions
  # pushed bottle and manikin apart and the bottle fled forward.
  - {id: bottle-repulsion, kind: repulsion, actor: bottle, dofs: [x, y, z, roll, pitch, yaw],
     params: {safety_distance: 0.02}}
  - {id: walk, kind: attraction, actor: manikin, dofs: [x, y, theta],
     params: {follow: bottle, standoff: 0.40}}
  # The hands on the bottle's neck, just outside its surface.
  - {id: left-hand, kind: ik, actor: manikin,
     dofs: [lumbar_flexion, left_shoulder_flexion, left_shoulder_abduction, left_shoulder_rotation,
            left_elbow],
     params: {on: bottle, on_point: [-0.115, 0, 0.45], link: left_palm, tolerance: 0.01}}
  - {id: right-hand, kind: ik, actor: manikin,
     dofs: [lumbar_flexion, right_shoulder_flexion, right_shoulder_abduction,
            right_shoulder_rotation, right_elbow],
     params: {on: bottle, on_point: [0.115, 0, 0.45], link: right_palm, tolerance: 0.01}}
  - {id: manikin-repulsion, kind: repulsion, actor: manikin, dofs: [x, y, theta, lumbar_flexion],
     params: {safety_distance: 0.02}}
