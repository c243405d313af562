# An articulated actor over DDS: the manikin's right forearm starts through a shelf; a
# repulsion agent on the shoulder and elbow joints frees it. The URDF and the link geometry
# reach the agent process through the scene description.
name: manikin-arm
mode: lockstep
delta_pos: 0.005
delta_or: 0.5
stop: {max_ticks: 400, stall_ticks: 1000}
environment:
  - {name: shelf, box: {size: [0.3, 0.6, 0.05]}, pose: {xyz: [0.2, 0.41, 0.95]}}
actors:
  - name: manikin
    urdf: ../../models/manikin/manikin.urdf
    dofs:
      - {name: x, type: translational, lower: -5, upper: 5}
      - {name: y, type: translational, lower: -5, upper: 5}
      - {name: theta, type: rotational, continuous: true}
    start: {right_shoulder_flexion: 10, right_elbow: 20}
agents:
  - {id: repulsion, kind: repulsion, actor: manikin, dofs: [right_shoulder_flexion, right_elbow]}
