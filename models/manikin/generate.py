#!/usr/bin/env python3
"""Writes manikin.urdf: a 50th-percentile adult male from segment fractions of stature.

Sources (see README.md): stature and breadths from Pheasant, "Bodyspace"; segment lengths and
heights as fractions of stature H after Drillis and Contini, as tabulated by Winter,
"Biomechanics and Motor Control of Human Movement"; head ranges of motion from the
physiological data in ../../docs (reference: ergonomics). Frame: x right, y forward (the
paper's y_m), z up; the model's origin is on the floor between the feet.
"""
import math

H = 1.755                      # stature, m (Pheasant, US 50th percentile men)
hip_h = 0.530 * H              # hip joint height
shoulder_h = 0.818 * H         # shoulder height
chin_h = 0.870 * H
eye_h = 0.936 * H              # eye height (common rule)
upper_arm = 0.186 * H
forearm = 0.146 * H
hand = 0.108 * H
thigh = 0.245 * H
shank = 0.246 * H
ankle_h = 0.039 * H
foot = 0.152 * H
biacromial = 0.400             # m, Pheasant
hip_spacing = 0.17             # m between hip joint centres (approximation, see README)
neck_h = 0.5 * (shoulder_h + chin_h)   # the head joint: between shoulder and chin height
lumbar_h = hip_h + 0.10        # the trunk joint: about L3, 10 cm above the hips
eye_forward = 0.08             # eyes ahead of the neck axis
deg = math.pi / 180

joints = []
links = []


def link(name, geometry=None):
    links.append((name, geometry))


def joint(name, kind, parent, child, xyz, axis=None, lower=None, upper=None):
    joints.append((name, kind, parent, child, xyz, axis, lower, upper))


def cyl(radius, length, xyz):
    return f'<cylinder radius="{radius:.4f}" length="{length:.4f}"/>', xyz


def sph(radius, xyz):
    return f'<sphere radius="{radius:.4f}"/>', xyz


def box(size, xyz):
    return '<box size="{:.4f} {:.4f} {:.4f}"/>'.format(*size), xyz


link("base")  # on the floor between the feet: the actor's root (x_m, y_m, z_m, theta_m)
joint("hips", "fixed", "base", "pelvis", (0, 0, hip_h))
link("pelvis", box((0.34, 0.20, 0.20), (0, 0, 0.02)))
link("thorax", box((0.36, 0.22, shoulder_h - lumbar_h - 0.05), (0, 0, (shoulder_h - lumbar_h) / 2 - 0.02)))
joint("lumbar_flexion", "revolute", "pelvis", "lumbar_1", (0, 0, lumbar_h - hip_h), (-1, 0, 0), -20 * deg, 60 * deg)
link("lumbar_1")
joint("lumbar_lateral", "revolute", "lumbar_1", "lumbar_2", (0, 0, 0), (0, 1, 0), -30 * deg, 30 * deg)
link("lumbar_2")
joint("lumbar_rotation", "revolute", "lumbar_2", "thorax", (0, 0, 0), (0, 0, 1), -40 * deg, 40 * deg)

# The head joint (alpha_b flexion, beta_b lateral tilt, theta_b axial rotation); limits are the
# physiological maxima, the comfort ranges live in comfort.yaml.
joint("head_flexion", "revolute", "thorax", "neck_1", (0, 0, neck_h - lumbar_h), (-1, 0, 0), -45 * deg, 50 * deg)
link("neck_1")
joint("head_lateral", "revolute", "neck_1", "neck_2", (0, 0, 0), (0, 1, 0), -40 * deg, 40 * deg)
link("neck_2")
joint("head_rotation", "revolute", "neck_2", "head", (0, 0, 0), (0, 0, 1), -80 * deg, 80 * deg)
link("head", sph(0.10, (0, 0.02, eye_h - neck_h)))
joint("eyes", "fixed", "head", "eye", (0, eye_forward, eye_h - neck_h))
link("eye")  # y axis = vision axis y_s

for side, sx in (("left", -1), ("right", 1)):
    s = side
    joint(f"{s}_shoulder_flexion", "revolute", "thorax", f"{s}_shoulder_1",
          (sx * biacromial / 2, 0, shoulder_h - lumbar_h - 0.03), (1, 0, 0), -60 * deg, 180 * deg)
    link(f"{s}_shoulder_1")
    joint(f"{s}_shoulder_abduction", "revolute", f"{s}_shoulder_1", f"{s}_shoulder_2", (0, 0, 0),
          (0, -sx, 0), -30 * deg, 180 * deg)
    link(f"{s}_shoulder_2")
    joint(f"{s}_shoulder_rotation", "revolute", f"{s}_shoulder_2", f"{s}_upper_arm", (0, 0, 0),
          (0, 0, 1), -90 * deg, 90 * deg)
    link(f"{s}_upper_arm", cyl(0.045, upper_arm, (0, 0, -upper_arm / 2)))
    joint(f"{s}_elbow", "revolute", f"{s}_upper_arm", f"{s}_forearm", (0, 0, -upper_arm),
          (1, 0, 0), 0, 145 * deg)
    link(f"{s}_forearm", cyl(0.035, forearm, (0, 0, -forearm / 2)))
    joint(f"{s}_wrist_flexion", "revolute", f"{s}_forearm", f"{s}_wrist", (0, 0, -forearm),
          (1, 0, 0), -70 * deg, 80 * deg)
    link(f"{s}_wrist")
    joint(f"{s}_wrist_deviation", "revolute", f"{s}_wrist", f"{s}_hand", (0, 0, 0),
          (0, -sx, 0), -20 * deg, 30 * deg)
    link(f"{s}_hand", box((0.03, 0.08, hand), (0, 0, -hand / 2)))
    joint(f"{s}_grip", "fixed", f"{s}_hand", f"{s}_palm", (0, 0, -hand / 2))
    link(f"{s}_palm")  # where a carried part is held
    joint(f"{s}_hip_flexion", "revolute", "pelvis", f"{s}_thigh", (sx * hip_spacing / 2, 0, 0),
          (1, 0, 0), -30 * deg, 120 * deg)
    link(f"{s}_thigh", cyl(0.07, thigh, (0, 0, -thigh / 2)))
    joint(f"{s}_knee", "revolute", f"{s}_thigh", f"{s}_shank", (0, 0, -thigh), (-1, 0, 0), 0,
          140 * deg)
    link(f"{s}_shank", cyl(0.05, shank, (0, 0, -shank / 2)))
    joint(f"{s}_ankle", "revolute", f"{s}_shank", f"{s}_foot", (0, 0, -shank), (1, 0, 0),
          -20 * deg, 30 * deg)
    link(f"{s}_foot", box((0.09, foot, ankle_h), (0, foot / 2 - 0.05, -ankle_h / 2)))


def fmt(v):
    return " ".join(f"{x:.5f}" for x in v)


out = ['<?xml version="1.0"?>',
       '<!-- Generated by generate.py: a 50th-percentile adult male (stature %.0f mm). Do not edit. -->' % (H * 1000),
       '<robot name="manikin">']
for name, geom in links:
    if geom is None:
        out.append(f'  <link name="{name}"/>')
    else:
        g, xyz = geom
        out.append(f'  <link name="{name}"><collision><origin xyz="{fmt(xyz)}"/><geometry>{g}</geometry></collision></link>')
for name, kind, parent, child, xyz, axis, lower, upper in joints:
    out.append(f'  <joint name="{name}" type="{kind}">')
    out.append(f'    <parent link="{parent}"/><child link="{child}"/><origin xyz="{fmt(xyz)}"/>')
    if axis is not None:
        out.append(f'    <axis xyz="{fmt(axis)}"/>')
        out.append(f'    <limit lower="{lower:.5f}" upper="{upper:.5f}" effort="100" velocity="2"/>')
    out.append('  </joint>')
out.append('</robot>')
open(__file__.replace("generate.py", "manikin.urdf"), "w").write("\n".join(out) + "\n")
print(f"manikin.urdf: {len(links)} links, {sum(1 for j in joints if j[1] != 'fixed')} joints; "
      f"pelvis at {hip_h:.3f} m, eyes at {eye_h:.3f} m")
