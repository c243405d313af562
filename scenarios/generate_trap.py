#!/usr/bin/env python3
"""Writes trap-visibility.yaml: an aircraft fuselage belly with an access trap in the floor
panel and equipment under it, the paper's §IV visibility check (Fig. 12).

Usage: generate_trap.py [--trap-width W] [--trap-length L] [--trap-x X] [--trap-y Y]
                        [--target X Y Z] [--clutter N] [--start X Y] [--via X Y]...
                        [--closed] [--occluder SIZE OFFSET] [--name NAME] [--out FILE]
Lengths in metres; the floor the manikin stands on is z = 0, x across the fuselage, y along it.
The default is the built-in scenario: re-running the script without options rewrites it.
"""
import argparse
import os
import random

p = argparse.ArgumentParser(description=__doc__.split("\n")[0])
p.add_argument("--trap-width", type=float, default=0.50, help="opening across the fuselage (m)")
p.add_argument("--trap-length", type=float, default=0.60, help="opening along the fuselage (m)")
p.add_argument("--trap-x", type=float, default=0.30, help="centre of the opening, x (m)")
p.add_argument("--trap-y", type=float, default=0.80, help="centre of the opening, y (m)")
p.add_argument("--target", type=float, nargs=3, default=[0.45, 0.95, -0.45],
               help="the element to inspect, under the floor (m)")
p.add_argument("--clutter", type=int, default=3, help="boxes of equipment under the floor")
p.add_argument("--start", type=float, nargs=2, default=[-1.2, -0.9], help="the manikin's start x y (m)")
p.add_argument("--via", type=float, nargs=2, action="append", default=[], metavar=("X", "Y"),
               help="an intermediate target for the attraction agent (the paper's operator help), "
                    "passed in the order given")
p.add_argument("--closed", action="store_true", help="close the trap with a lid: the target cannot be seen")
p.add_argument("--occluder", type=float, nargs=2, metavar=("SIZE", "OFFSET"),
               help="a cube of edge SIZE (m) over the target, its underside OFFSET (m) above it "
                    "(a bracket over the connector): the target cannot be seen")
p.add_argument("--wall", type=float, nargs=4, action="append", default=[], metavar=("X0", "Y0", "X1", "Y1"),
               help="a wall on the floor, 1.9 m tall, over X0..X1, Y0..Y1 (m); may be repeated")
p.add_argument("--visual-range", type=float,
               help="the visibility agent pushes only within this of the target across the floor (m)")
p.add_argument("--guide", choices=["at_start", "on_stall", "off"],
               help="the guide agent's `when` (default: none said, on_stall)")
p.add_argument("--max-distance", type=float, default=0.8,
               help="working distance: the eye at most this far from the target across the floor (m)")
p.add_argument("--name", default="trap-visibility", help="the scenario's name")
p.add_argument("--seed", type=int, default=7, help="seed of the clutter's placement")
p.add_argument("--out", default=__file__.replace("generate_trap.py", "trap-visibility.yaml"))
a = p.parse_args()

half_x, y0, y1 = 1.8, -1.5, 2.5          # floor: x in [-1.8, 1.8], y in [y0, y1]
t = 0.03                                  # floor panel thickness
tx0, tx1 = a.trap_x - a.trap_width / 2, a.trap_x + a.trap_width / 2
ty0, ty1 = a.trap_y - a.trap_length / 2, a.trap_y + a.trap_length / 2
if not (-half_x < tx0 < tx1 < half_x and y0 < ty0 < ty1 < y1):
    p.error("the trap must lie inside the floor panel")
bodies = []


def box(name, lo, hi):
    size = [h - l for l, h in zip(lo, hi)]
    centre = [(h + l) / 2 for l, h in zip(lo, hi)]
    bodies.append("  - {name: %s, box: {size: [%.4f, %.4f, %.4f]}, pose: {xyz: [%.4f, %.4f, %.4f]}}"
                  % (name, *size, *centre))


# The floor panel around the opening, in four pieces.
box("floor-left", (-half_x, y0, -t), (tx0, y1, 0))
box("floor-right", (tx1, y0, -t), (half_x, y1, 0))
box("floor-aft", (tx0, y0, -t), (tx1, ty0, 0))
box("floor-fwd", (tx0, ty1, -t), (tx1, y1, 0))
if a.closed:
    box("lid", (tx0, ty0, -t), (tx1, ty1, 0))
# The belly under the floor and the fuselage sides above it.
box("belly", (-half_x, y0, -0.9), (half_x, y1, -0.85))
box("side-left", (-half_x - 0.05, y0, -0.85), (-half_x, y1, 2.0))
box("side-right", (half_x, y0, -0.85), (half_x + 0.05, y1, 2.0))
# The equipment the target lies on (its top face), and clutter around it.
tx, ty, tz = a.target
box("equipment", (tx - 0.15, ty - 0.15, -0.85), (tx + 0.15, ty + 0.15, tz))
if a.occluder:
    size, offset = a.occluder
    if not (size > 0 and offset > 0):
        p.error("--occluder needs a positive size and offset")
    box("occluder", (tx - size / 2, ty - size / 2, tz + offset), (tx + size / 2, ty + size / 2, tz + offset + size))
for k, (x0, wy0, x1, wy1) in enumerate(a.wall):
    if not (x0 < x1 and wy0 < wy1):
        p.error("--wall needs X0 < X1 and Y0 < Y1")
    box("wall-%d" % k, (x0, wy0, 0), (x1, wy1, 1.9))
rng = random.Random(a.seed)
for k in range(a.clutter):
    cx = rng.uniform(-half_x + 0.3, half_x - 0.3)
    cy = rng.uniform(y0 + 0.3, y1 - 0.3)
    if abs(cx - tx) < 0.5 and abs(cy - ty) < 0.5:
        cx = tx - 0.6  # keep the target's own box clear
    h = rng.uniform(0.2, 0.5)
    box("clutter-%d" % k, (cx - 0.15, cy - 0.15, -0.85), (cx + 0.15, cy + 0.15, -0.85 + h))

# The manikin's URDF, relative to the scenario file as the loader wants it.
urdf = os.path.relpath(os.path.join(os.path.dirname(os.path.abspath(__file__)), "..", "models",
                                    "manikin", "manikin.urdf"),
                       os.path.dirname(os.path.abspath(a.out)))
targets = ["  - {name: element, position: [%.4f, %.4f, %.4f], body: equipment}" % (tx, ty, tz)]
targets += ["  - {name: via-%d, position: [%.4f, %.4f, 0]}" % (k, x, y) for k, (x, y) in enumerate(a.via)]
via = ", via: [%s]" % ", ".join("via-%d" % k for k in range(len(a.via))) if a.via else ""

text = """# Generated by scenarios/generate_trap.py (trap %.2f x %.2f m at (%.2f, %.2f)%s, target at
# (%.2f, %.2f, %.2f) on the equipment%s, %d clutter boxes).
# Re-run the script to change them.
# The paper's visibility check under an aircraft trap (§IV, Fig. 12): the manikin must get to a
# place from where the element under the floor is visible through the opening.
name: %s
mode: lockstep
angle_unit: deg
delta_pos: 0.01
delta_or: 1
stop: {max_ticks: 3000, stall_ticks: 300, stall_epsilon: 0.001}  # a local minimum: under 1 mm of progress in 300 ticks
%senvironment:
%s
actors:
  - name: manikin
    urdf: %s
    dofs:
      - {name: x, type: translational, lower: -1.5, upper: 1.5}
      - {name: y, type: translational, lower: -1.2, upper: 2.2}
      - {name: theta, type: rotational, continuous: true}
    start: {x: %.2f, y: %.2f, theta: 0}
    support: {links: [left_foot, right_foot], tolerance: 0.01}  # no standing over the trap
targets:
%s
# Success: the segment eye-target and the cone of 2 cm meet nothing up to the equipment's face
# (0.5 mm short), the target within 35 deg of the vision axis (the eyes' vertical reach, DELMIA
# Human Builder), the eye within the working
# distance of it, the manikin collision-free. The head's comfort ranges are models/manikin/comfort.yaml's;
# the trunk's (lumbar flexion 0-20 deg) is ISO 11226's acceptable trunk inclination.
task: {kind: visibility, actor: manikin, target: element, cone_min: 0.02, field_of_view: 35,
       max_distance: %.2f,
       comfort: {lumbar_flexion: [0, 20], head_flexion: [0, 25], head_lateral: [-10, 10],
                 head_rotation: [-45, 45]}}
agents:
  - {id: attraction, kind: attraction, actor: manikin, dofs: [x, y, theta], rate: 1,
     params: {target: element, standoff: 0.3%s}}
  - {id: repulsion, kind: repulsion, actor: manikin, dofs: [x, y, theta]}
  - {id: cone, kind: head, actor: manikin, dofs: [lumbar_flexion, head_flexion, head_rotation],
     params: {target: element, comfort: {lumbar_flexion: [0, 20], head_flexion: [0, 25], head_rotation: [-45, 45]}}}
  - {id: visual, kind: visibility, actor: manikin, dofs: [x, y, theta],
     params: {target: element, cone_min: 0.02, cone_max: 0.08%s}}
""" % (a.trap_width, a.trap_length, a.trap_x, a.trap_y, ", closed by a lid" if a.closed else "",
       tx, ty, tz,
       ", a %.1f mm cube %.1f mm over it" % (a.occluder[0] * 1000, a.occluder[1] * 1000) if a.occluder else "",
       a.clutter, a.name,
       "guide: {when: %s}\n" % a.guide if a.guide else "", "\n".join(bodies), urdf, a.start[0], a.start[1], "\n".join(targets),
       a.max_distance, via, ", range: %.2f" % a.visual_range if a.visual_range else "")
open(a.out, "w").write(text)
print("wrote", a.out)
