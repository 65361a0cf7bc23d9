"""Write models/baxter_left_arm.urdf from the published numbers in shared/baxter/baxter_facts.json.

The URDF is committed; this script records how every number in it was obtained, and
`tests/test_models.py` re-runs it on the repository's copy, tests/data/baxter_facts.json, to check that the
committed file still matches.

    python tools/write_baxter_urdf.py tests/data/baxter_facts.json models/baxter_left_arm.urdf

Choices that are ours, not the source's (also listed in README.md):
- only the left arm; the right arm is left out (the agent never moves it).
- visual shapes are the boxes bounding each published mesh (the fingers: their published collision
  boxes, since a finger's mesh box spans the gap between the fingers); collision shapes are the
  published cylinders and boxes. The torso and pedestal, whose published collision shapes are meshes, get boxes;
  the torso box is narrowed in y to its central column, since the mesh box also encloses the shoulder
  mounts that the arm's own cylinders already cover.
- placeholder inertias (fingers, tips, gripper base) are replaced by solid-box inertias of the same mass.
- fingers: extended_narrow in slot 2 with paddle tips, the shipped left-hand set-up. The two fingers
  are separate prismatic joints (the source makes r mimic l); the controller commands them symmetrically.
- the paddle tips' collision boxes are compliant hydroelastic pads so that a grasp holds.
- two frames of ours: `left_palm`, the centre of the region between the pads (the paper's "palm"),
  and `left_gripper`, the published endpoint.
"""
from __future__ import annotations

import json
import sys
from pathlib import Path

import numpy as np

ARM_COLOR = "0.78 0.16 0.72 1"  # magenta: a hue absent from table, floor, sky and blocks
GRIPPER_COLOR = "0.55 0.08 0.50 1"
BODY_COLOR = "0.30 0.30 0.32 1"
TORSO_HALF_WIDTH_Y = 0.16  # central column; the arm mounts sit at |y| ~ 0.22
FINGER = "extended_narrow"
TIP = "paddle_tip"
SLOT = 2
PAD_MODULUS = 2.0e6  # Pa; compliant finger pads
PAD_MU = 1.0


def fmt(v) -> str:
    return " ".join(f"{float(x):.10g}" for x in v)


def box_inertia(mass: float, size) -> dict:
    x, y, z = size
    return {"ixx": mass * (y * y + z * z) / 12, "iyy": mass * (x * x + z * z) / 12,
            "izz": mass * (x * x + y * y) / 12, "ixy": 0.0, "ixz": 0.0, "iyz": 0.0}


def inertial(mass, com_xyz=(0, 0, 0), com_rpy=(0, 0, 0), inertia=None) -> str:
    i = inertia or {"ixx": 0, "iyy": 0, "izz": 0, "ixy": 0, "ixz": 0, "iyz": 0}
    return (f'    <inertial>\n      <origin xyz="{fmt(com_xyz)}" rpy="{fmt(com_rpy)}"/>\n'
            f'      <mass value="{mass:.10g}"/>\n'
            f'      <inertia ixx="{i["ixx"]:.10g}" ixy="{i["ixy"]:.10g}" ixz="{i["ixz"]:.10g}" '
            f'iyy="{i["iyy"]:.10g}" iyz="{i["iyz"]:.10g}" izz="{i["izz"]:.10g}"/>\n    </inertial>\n')


def shape(kind: str, dims) -> str:
    if kind == "box":
        return f'<box size="{fmt(dims)}"/>'
    if kind == "cylinder":
        return f'<cylinder radius="{dims[0]:.10g}" length="{dims[1]:.10g}"/>'
    if kind == "sphere":
        return f'<sphere radius="{dims[0]:.10g}"/>'
    raise ValueError(kind)


def visual(name, kind, dims, xyz=(0, 0, 0), rpy=(0, 0, 0), material="arm") -> str:
    return (f'    <visual name="{name}">\n      <origin xyz="{fmt(xyz)}" rpy="{fmt(rpy)}"/>\n'
            f'      <geometry>{shape(kind, dims)}</geometry>\n      <material name="{material}"/>\n'
            f'    </visual>\n')


def collision(name, kind, dims, xyz=(0, 0, 0), rpy=(0, 0, 0), compliant=False) -> str:
    props = ""
    if compliant:
        props = ('      <drake:proximity_properties>\n        <drake:compliant_hydroelastic/>\n'
                 f'        <drake:hydroelastic_modulus value="{PAD_MODULUS:.6g}"/>\n'
                 '        <drake:hunt_crossley_dissipation value="5"/>\n'
                 f'        <drake:mu_dynamic value="{PAD_MU}"/>\n        <drake:mu_static value="{PAD_MU}"/>\n'
                 '      </drake:proximity_properties>\n')
    return (f'    <collision name="{name}">\n      <origin xyz="{fmt(xyz)}" rpy="{fmt(rpy)}"/>\n'
            f'      <geometry>{shape(kind, dims)}</geometry>\n{props}    </collision>\n')


def aabb_visual(name, aabb, material="arm") -> str:
    return visual(name, "box", aabb["size"], aabb["center"], material=material)


def link(name: str, body: str) -> str:
    return f'  <link name="{name}">\n{body}  </link>\n'


def joint(j: dict, xyz=None) -> str:
    xyz = xyz if xyz is not None else j["origin_xyz"]
    out = (f'  <joint name="{j["name"]}" type="{j["type"]}">\n    <parent link="{j["parent"]}"/>\n'
           f'    <child link="{j["child"]}"/>\n    <origin xyz="{fmt(xyz)}" rpy="{fmt(j.get("origin_rpy", (0, 0, 0)))}"/>\n')
    if j["type"] in ("revolute", "prismatic"):
        out += (f'    <axis xyz="{fmt(j["axis"])}"/>\n'
                f'    <limit lower="{j["lower"]:.12g}" upper="{j["upper"]:.12g}" '
                f'velocity="{j["velocity"]:.6g}" effort="{j["effort"]:.6g}"/>\n'
                f'    <dynamics damping="{j.get("damping", 0.0):.6g}" friction="{j.get("friction", 0.0):.6g}"/>\n')
    return out + "  </joint>\n"


def fixed(name, parent, child, xyz, rpy=(0, 0, 0)) -> str:
    return joint({"name": name, "type": "fixed", "parent": parent, "child": child,
                  "origin_xyz": xyz, "origin_rpy": rpy})


def link_geometry(lk: dict, material="arm") -> str:
    body = ""
    if "mesh_aabb_in_link_frame" in lk:
        body += aabb_visual(f'{lk["name"]}_visual', lk["mesh_aabb_in_link_frame"], material)
    for k, c in enumerate(lk.get("collision", [])):
        if c["type"] == "cylinder":
            body += collision(f'{lk["name"]}_collision_{k}', "cylinder", (c["radius"], c["length"]),
                              c["origin_xyz"], c["origin_rpy"])
            if "mesh_aabb_in_link_frame" not in lk:
                body += visual(f'{lk["name"]}_visual_{k}', "cylinder", (c["radius"], c["length"]),
                               c["origin_xyz"], c["origin_rpy"], material)
    return body


def link_inertial(lk: dict) -> str:
    return inertial(lk["mass"], lk["com_xyz"], lk["com_rpy"], lk["inertia"])


def build(facts: dict) -> str:
    links = {lk["name"]: lk for lk in facts["chain_links"]}
    side = {lk["name"]: lk for lk in facts["side_branch_links"]}
    side_joints = {j["name"]: j for j in facts["side_branch_joints"]}
    out = ['<?xml version="1.0"?>\n',
           '<!-- Written by tools/write_baxter_urdf.py from shared/baxter/baxter_facts.json; see that script. -->\n',
           '<robot name="baxter_left_arm" xmlns:drake="http://drake.mit.edu">\n',
           f'  <material name="arm"><color rgba="{ARM_COLOR}"/></material>\n',
           f'  <material name="gripper"><color rgba="{GRIPPER_COLOR}"/></material>\n',
           f'  <material name="body"><color rgba="{BODY_COLOR}"/></material>\n',
           link("base", "")]

    # Torso: published mass; a box narrowed to the central column (see module docstring).
    torso = links["torso"]
    tb = torso["mesh_aabb_in_link_frame"]
    tmin, tmax = np.array(tb["min"]), np.array(tb["max"])
    tmin[1], tmax[1] = -TORSO_HALF_WIDTH_Y, TORSO_HALF_WIDTH_Y
    tsize, tcenter = tmax - tmin, (tmax + tmin) / 2
    out.append(link("torso", link_inertial(torso)
                    + visual("torso_visual", "box", tsize, tcenter, material="body")
                    + collision("torso_collision", "box", tsize, tcenter)))
    ped = side["pedestal"]
    pb = ped["mesh_aabb_in_link_frame"]
    out.append(link("pedestal", link_inertial(ped)
                    + visual("pedestal_visual", "box", pb["size"], pb["center"], material="body")
                    + collision("pedestal_collision", "box", pb["size"], pb["center"])))
    for h in ("collision_head_link_1", "collision_head_link_2"):
        c = side[h]["collision"][0]
        out.append(link(h, link_inertial(side[h])
                        + collision(f"{h}_collision", "sphere", (c["radius"],), c["origin_xyz"])))

    chain = facts["chain_joints"]
    for j in chain:
        if j["name"] == "torso_t0":
            out.append(joint(j))
            continue
        child = links[j["child"]]
        material = "gripper" if j["child"] in ("left_wrist", "left_hand") else "arm"
        out.append(link(child["name"], link_inertial(child) + link_geometry(child, material)))
        out.append(joint(j))
    out.append(fixed("pedestal_fixed", "torso", "pedestal", (0, 0, 0)))
    for h in ("collision_head_1", "collision_head_2"):
        sj = side_joints[h]
        out.append(fixed(h, "base", sj["child"], sj["origin_xyz"]))
    for h, jn in (("left_upper_elbow_visual", "left_e0_fixed"), ("left_upper_forearm_visual", "left_w0_fixed")):
        lk, sj = side[h], side_joints[jn]
        out.append(link(h, link_inertial(lk) + link_geometry(lk)))
        out.append(fixed(jn, sj["parent"], h, sj["origin_xyz"], sj["origin_rpy"]))

    # Electric gripper, shipped left set-up: extended_narrow fingers, slot 2, paddle tips.
    g = facts["left_electric_gripper"]
    gj = {j["name"]: j for j in g["joints"]}
    base = g["links"]["left_gripper_base"]
    bsize = base["mesh_aabb_in_link_frame"]["size"]
    c = base["collision"]
    out.append(link("left_gripper_base",
                    inertial(base["mass"], base["com_xyz"], (0, 0, 0), box_inertia(base["mass"], bsize))
                    + aabb_visual("left_gripper_base_visual", base["mesh_aabb_in_link_frame"], "gripper")
                    + collision("left_gripper_base_collision", "cylinder", (c["radius"], c["length"]),
                                c["origin_xyz"], c["origin_rpy"])))
    out.append(joint(gj["left_gripper_base"]))
    finger = g["finger_types"][FINGER]
    tip = g["tip_types"][TIP]
    slot_y = g["slot_formula_evaluations"]["slots"][str(SLOT)]
    for s in ("l", "r"):
        fs = finger["per_side"][s]
        fname, tname = f"l_gripper_{s}_finger", f"l_gripper_{s}_finger_tip"
        m = fs["inertial"]["mass"]
        fb, kb = fs["collision_finger_box"], fs["collision_knuckle_box"]
        out.append(link(fname, inertial(m, fs["inertial"]["com_xyz"], (0, 0, 0),
                                        box_inertia(m, fs["mesh_aabb_in_finger_frame"]["size"]))
                        # The mesh's bounding box would fill the gap between the fingers (it includes the
                        # knuckle); the published blade and knuckle boxes draw the finger instead.
                        + visual(f"{fname}_visual", "box", fb["size"], fb["origin_xyz"], fb["origin_rpy"], "gripper")
                        + visual(f"{fname}_knuckle_visual", "box", kb["size"], kb["origin_xyz"], kb["origin_rpy"],
                                 "gripper")
                        + collision(f"{fname}_collision", "box", fb["size"], fb["origin_xyz"], fb["origin_rpy"])
                        + collision(f"{fname}_knuckle_collision", "box", kb["size"], kb["origin_xyz"],
                                    kb["origin_rpy"])))
        fj = dict(gj[f"l_gripper_{s}_finger_joint"])
        out.append(joint(fj, xyz=(0.0, slot_y[f"{s}_finger_joint_origin_y"], fj["origin_xyz_default_slot2"][2])))
        ts = tip["per_side_inner_grasp"][s]
        tm = tip["inertial"]["mass"]
        tc = ts["collision"]
        out.append(link(tname, inertial(tm, tip["inertial"]["com_xyz"], (0, 0, 0),
                                        box_inertia(tm, ts["mesh_aabb_in_tip_frame"]["size"]))
                        + aabb_visual(f"{tname}_visual", ts["mesh_aabb_in_tip_frame"], "gripper")
                        + collision(f"{tname}_pad", "box", tc["size"], tc["origin_xyz"], tc["origin_rpy"],
                                    compliant=True)))
        out.append(fixed(f"l_gripper_{s}_finger_tip_joint", fname, tname,
                         fs["tip_joint_origin_xyz"], fs["tip_joint_origin_rpy"]))

    # Frames: the published endpoint, and the palm (centre of the pads' region; ours).
    length = finger["finger_length"]
    finger_z = gj["l_gripper_l_finger_joint"]["origin_xyz_default_slot2"][2]
    pad = tip["per_side_inner_grasp"]["l"]["collision"]
    palm_z = finger_z + length + pad["origin_xyz"][2]
    out.append(link("left_gripper", ""))
    out.append(fixed("left_endpoint", "left_gripper_base", "left_gripper", (0, 0, length + 0.02)))
    out.append(link("left_palm", ""))
    out.append(fixed("left_palm_joint", "left_gripper_base", "left_palm", (0, 0, palm_z)))

    # The gripper's parts touch one another by design; they never collide with each other.
    hand_links = ["left_wrist", "left_hand", "left_gripper_base", "l_gripper_l_finger",
                  "l_gripper_r_finger", "l_gripper_l_finger_tip", "l_gripper_r_finger_tip"]
    out.append('  <drake:collision_filter_group name="hand">\n'
               + "".join(f'    <drake:member link="{n}"/>\n' for n in hand_links)
               + '    <drake:ignored_collision_filter_group name="hand"/>\n  </drake:collision_filter_group>\n')
    # The fixed body (torso, pedestal, head) is one rigid piece.
    body_links = ["torso", "pedestal", "collision_head_link_1", "collision_head_link_2", "left_arm_mount",
                  "left_upper_shoulder"]
    out.append('  <drake:collision_filter_group name="body">\n'
               + "".join(f'    <drake:member link="{n}"/>\n' for n in body_links)
               + '    <drake:ignored_collision_filter_group name="body"/>\n  </drake:collision_filter_group>\n')
    # The published long cylinders of the upper arm and forearm overlap the links beside them at every
    # configuration (they span the elbow and the wrist), and the shoulder's two cylinders both reach into the
    # s1 joint; within each segment, no pair is checked.
    for group, members in (("shoulder", ["left_upper_shoulder", "left_lower_shoulder", "left_upper_elbow"]),
                           ("upper_arm", ["left_lower_shoulder", "left_upper_elbow_visual", "left_upper_elbow",
                                          "left_lower_elbow"]),
                           ("forearm", ["left_lower_elbow", "left_upper_forearm_visual", "left_upper_forearm",
                                        "left_lower_forearm", "left_wrist"])):
        out.append(f'  <drake:collision_filter_group name="{group}">\n'
                   + "".join(f'    <drake:member link="{n}"/>\n' for n in members)
                   + f'    <drake:ignored_collision_filter_group name="{group}"/>\n'
                   + '  </drake:collision_filter_group>\n')
    for j in chain + [gj["l_gripper_l_finger_joint"], gj["l_gripper_r_finger_joint"]]:
        if j["type"] in ("revolute", "prismatic"):
            out.append(f'  <transmission name="{j["name"]}_transmission">\n'
                       '    <type>transmission_interface/SimpleTransmission</type>\n'
                       f'    <joint name="{j["name"]}"><hardwareInterface>PositionJointInterface</hardwareInterface></joint>\n'
                       f'    <actuator name="{j["name"]}_motor"><mechanicalReduction>1</mechanicalReduction></actuator>\n'
                       '  </transmission>\n')
    out.append("</robot>\n")
    return "".join(out)


def main(argv):
    if len(argv) != 3:
        print(__doc__.strip().splitlines()[0])
        print("usage: python tools/write_baxter_urdf.py FACTS_JSON OUT_URDF")
        return 2
    facts = json.loads(Path(argv[1]).read_text())
    Path(argv[2]).write_text(build(facts))
    return 0


if __name__ == "__main__":
    sys.exit(main(sys.argv))
