#!/usr/bin/env python3
"""Writes tests/data/xmate7_ros.urdf: the arm of assets/xmate7.urdf as a ROS description
package might ship it. Physically the same robot (same joint axes in space, same masses and
inertias, same tip, flange and camera frames), but written the way URDFs from elsewhere are:

- a `world` root link and a fixed `world_joint`; a ROS-Industrial `base` frame (rpy 0 0 pi);
- joints listed before links, a xacro namespace, mesh visuals and collisions (package://);
- joint2/joint3 frames rotated by -/+90 deg about x (axis "0 0 1" in the rotated frame), with
  link2's inertial given in a rotated inertial frame;
- link4 split in two links (housing + tube) joined by a rotated fixed joint in mid-chain, the
  tube's tensor written in the rotated frame (tests mass folding and the parallel-axis theorem);
- a `tool0` frame, the camera body in a ROS `wrist_camera_link` (x forward) and the optical
  frame `wrist_camera` below it;
- <transmission>, <gazebo>, <ros2_control>, <safety_controller>, <calibration> elements.

Run: python3 tests/data/make_xmate7_ros.py > tests/data/xmate7_ros.urdf (needs only math).
"""
import math

PI = math.pi


def rx(a):
    c, s = math.cos(a), math.sin(a)
    return [[1, 0, 0], [0, c, -s], [0, s, c]]


def ry(a):
    c, s = math.cos(a), math.sin(a)
    return [[c, 0, s], [0, 1, 0], [-s, 0, c]]


def rz(a):
    c, s = math.cos(a), math.sin(a)
    return [[c, -s, 0], [s, c, 0], [0, 0, 1]]


def mul(a, b):
    return [[sum(a[i][k] * b[k][j] for k in range(3)) for j in range(3)] for i in range(3)]


def tr(a):
    return [[a[j][i] for j in range(3)] for i in range(3)]


def mv(a, v):
    return [sum(a[i][k] * v[k] for k in range(3)) for i in range(3)]


def rpy(r, p, y):
    return mul(rz(y), mul(ry(p), rx(r)))


def f(v):
    """Shortest float text that round-trips, with tiny rounding noise snapped to 0."""
    return repr(0.0 if abs(v) < 1e-17 else float(v))


def v3(v):
    return " ".join(f(x) for x in v)


def inertia_tag(i):
    return (f'<inertia ixx="{f(i[0][0])}" ixy="{f(i[0][1])}" ixz="{f(i[0][2])}" '
            f'iyy="{f(i[1][1])}" iyz="{f(i[1][2])}" izz="{f(i[2][2])}"/>')


def cyl(m, r, l, axis):
    a = m * (3 * r * r + l * l) / 12
    b = m * r * r / 2
    d = {"x": (b, a, a), "y": (a, b, a), "z": (a, a, b)}[axis]
    return [[d[0], 0, 0], [0, d[1], 0], [0, 0, d[2]]]


def link(name, mesh, inertial=None):
    out = [f'  <link name="{name}">']
    if inertial:
        xyz, rpy_, mass, tensor = inertial
        out += [
            "    <inertial>",
            f'      <origin xyz="{v3(xyz)}" rpy="{v3(rpy_)}"/>',
            f'      <mass value="{f(mass)}"/>',
            f"      {inertia_tag(tensor)}",
            "    </inertial>",
        ]
    if mesh:
        out += [
            '    <visual name="visual">',
            '      <origin xyz="0 0 0" rpy="0 0 0"/>',
            "      <geometry>",
            f'        <mesh filename="package://xmate_description/meshes/visual/{mesh}.dae"/>',
            "      </geometry>",
            '      <material name="xmate_white"/>',
            "    </visual>",
            "    <collision>",
            "      <geometry>",
            f'        <mesh filename="package://xmate_description/meshes/collision/{mesh}.stl" scale="0.001 0.001 0.001"/>',
            "      </geometry>",
            "    </collision>",
        ]
    out.append("  </link>")
    return "\n".join(out)


def joint(name, kind, parent, child, xyz, rpy_=(0, 0, 0), axis=None, limit=None, extra=""):
    out = [f'  <joint name="{name}" type="{kind}">',
           f'    <parent link="{parent}"/>',
           f'    <child link="{child}"/>',
           f'    <origin xyz="{v3(xyz)}" rpy="{v3(rpy_)}"/>']
    if axis:
        out.append(f'    <axis xyz="{v3(axis)}"/>')
    if limit:
        lo, hi, eff, vel, damp, fric = limit
        out.append(f'    <limit lower="{lo}" upper="{hi}" effort="{eff}" velocity="{vel}"/>')
        out.append(f'    <dynamics damping="{damp}" friction="{fric}"/>')
        out.append(f'    <safety_controller soft_lower_limit="{lo + 0.01}" soft_upper_limit="{hi - 0.01}" k_position="100" k_velocity="40"/>')
    if extra:
        out.append(extra)
    out.append("  </joint>")
    return "\n".join(out)


BIG = (90, 2.4, 0.5, 1.0)
SMALL = (30, 3.0, 0.2, 0.5)
ROLL, PITCH, J7 = 2.9671, 2.0944, 3.0543


def lim(r, drive):
    return (-r, r) + drive


def diag(a, b, c):
    return [[a, 0, 0], [0, b, 0], [0, 0, c]]


joints = []
links = []

joints.append(joint("world_joint", "fixed", "world", "base_link", (0, 0, 0)))
joints.append(joint("base_link-base_fixed_joint", "fixed", "base_link", "base", (0, 0, 0), (0, 0, PI)))
joints.append(joint("joint1", "revolute", "base_link", "link1", (0, 0, 0.2), axis=(0, 0, 1), limit=lim(ROLL, BIG),
                    extra='    <calibration rising="0.0"/>'))
# joint2 frame rotated -90 deg about x: its z axis is the parent's y axis.
joints.append(joint("joint2", "revolute", "link1", "link2", (0, 0, 0.14), (-PI / 2, 0, 0), axis=(0, 0, 1),
                    limit=lim(PITCH, BIG)))
# link2 frame = clean frame * Rx(-90); a clean vector v reads Rx(90) v here.
joints.append(joint("joint3", "revolute", "link2", "link3", mv(rx(PI / 2), (0, 0, 0.2)), (PI / 2, 0, 0),
                    axis=(0, 0, 1), limit=lim(ROLL, BIG)))
joints.append(joint("joint4", "revolute", "link3", "link4", (0, 0, 0.18), axis=(0, 1, 0), limit=lim(PITCH, BIG)))
# link4 split: the tube is its own link on a fixed joint rotated +90 deg about x.
tube_r = rx(PI / 2)
joints.append(joint("link4_tube_joint", "fixed", "link4", "link4_tube", (0, 0, 0.12), (PI / 2, 0, 0)))
joints.append(joint("joint5", "revolute", "link4_tube", "link5", mv(tr(tube_r), (0, 0, 0.06)), (-PI / 2, 0, 0),
                    axis=(0, 0, 1), limit=lim(ROLL, SMALL)))
joints.append(joint("joint6", "revolute", "link5", "link6", (0, 0, 0.17), axis=(0, 1, 0), limit=lim(PITCH, SMALL)))
joints.append(joint("joint7", "revolute", "link6", "link7", (0, 0, 0.06), axis=(0, 0, 1), limit=lim(J7, SMALL)))
joints.append(joint("flange_joint", "fixed", "link7", "flange", (0, 0, 0.06)))
joints.append(joint("flange-tool0", "fixed", "flange", "tool0", (0, 0, 0)))
joints.append(joint("tool0-nutrunner", "fixed", "tool0", "nutrunner", (0, 0, 0)))
joints.append(joint("tool_tip_joint", "fixed", "nutrunner", "tool_tip", (0, 0, 0.25)))
# Camera: the clean file's optical frame is pitched CAM_PITCH about flange y. Here a ROS body
# frame (x forward along the optical axis, y = -optical x, z = -optical y), then the optical
# frame with the standard rpy (-90, 0, -90) deg, which lands back on the clean optical axes.
CAM_XYZ = (0.08, 0, 0.21)
CAM_PITCH = -0.6632251157578453
cam_body = [[0, -1, 0], [0, 0, -1], [1, 0, 0]]  # columns: camera x, y, z in optical axes
cam_mount = mul(ry(CAM_PITCH), cam_body)  # columns: camera x, y, z in flange axes


def rpy_of(m):
    """URDF roll, pitch, yaw of a rotation matrix (R = Rz(yaw) Ry(pitch) Rx(roll))."""
    pitch = math.asin(-m[2][0])
    return (math.atan2(m[2][1], m[2][2]), pitch, math.atan2(m[1][0], m[0][0]))


cam_rpy = rpy_of(cam_mount)
assert all(abs(a - b) < 1e-12 for ra, rb in zip(rpy(*cam_rpy), cam_mount) for a, b in zip(ra, rb))
opt_rpy = (-PI / 2, 0, -PI / 2)
total = mul(rpy(*cam_rpy), rpy(*opt_rpy))
clean = ry(CAM_PITCH)
assert all(abs(total[i][j] - clean[i][j]) < 1e-12 for i in range(3) for j in range(3))
joints.append(joint("wrist_camera_mount", "fixed", "flange", "wrist_camera_link", CAM_XYZ, cam_rpy))
joints.append(joint("wrist_camera_optical_joint", "fixed", "wrist_camera_link", "wrist_camera", (0, 0, 0), opt_rpy))

links.append('  <link name="world"/>')
links.append(link("base_link", "base", ((0, 0, 0.1), (0, 0, 0), 4.0, diag(0.0214333, 0.0214333, 0.0162))))
links.append('  <link name="base"/>')
links.append(link("link1", "link1", ((0, 0, 0.07), (0, 0, 0), 3.5, diag(0.0100042, 0.0100042, 0.008575))))
# link2: the clean tensor in an inertial frame rotated Rx(90) (= the clean axes).
links.append(link("link2", "link2", (mv(rx(PI / 2), (0, 0, 0.0597633)), (PI / 2, 0, 0), 3.5,
                                     diag(0.0242004, 0.0230917, 0.0080092))))
links.append(link("link3", "link3", ((0, 0, 0.09), (0, 0, 0), 3.0, diag(0.0108, 0.0108, 0.0054))))
# link4 = housing (cylinder along y, r 0.06, 0.13) + tube (r 0.055, 0.12, centre z 0.12), one
# density; the clean file has their union (2.7 kg, com z 0.0524188).
v_house = PI * 0.06 ** 2 * 0.13
v_tube = PI * 0.055 ** 2 * 0.12
rho = 2.7 / (v_house + v_tube)
m_house, m_tube = rho * v_house, rho * v_tube
links.append(link("link4", "link4", ((0, 0, 0), (0, 0, 0), m_house, cyl(m_house, 0.06, 0.13, "y"))))
tube_local = mul(tr(tube_r), mul(cyl(m_tube, 0.055, 0.12, "z"), tube_r))
links.append(link("link4_tube", None, ((0, 0, 0), (0, 0, 0), m_tube, tube_local)))
links.append(link("link5", "link5", ((0, 0, 0.085), (0, 0, 0), 2.0, diag(0.00606667, 0.00606667, 0.0025))))
links.append(link("link6", "link6", ((0, 0, 0), (0, 0, 0), 1.2, diag(0.00175, 0.0015, 0.00175))))
links.append(link("link7", "link7", ((0, 0, 0.03), (0, 0, 0), 0.6, diag(0.00048375, 0.00048375, 0.0006075))))
links.append(link("flange", None, ((0, 0, 0.005), (0, 0, 0), 0.15, diag(6.125e-05, 6.125e-05, 0.00012))))
links.append('  <link name="tool0"/>')
links.append(link("nutrunner", "nutrunner", ((0, 0, 0.0942271), (0, 0, 0), 1.5, diag(0.00528106, 0.00528106, 0.00116307))))
links.append('  <link name="tool_tip"/>')
cam_i = mul(tr(cam_body), mul(diag(5.235e-05, 7.5e-06, 5.235e-05), cam_body))
links.append(link("wrist_camera_link", "d435", (mv(tr(cam_body), (0, 0, -0.0125)), (0, 0, 0), 0.072, cam_i)))
links.append('  <link name="wrist_camera"/>')

arm = [f"joint{i}" for i in range(1, 8)]
transmissions = "\n".join(f"""  <transmission name="{j}_trans">
    <type>transmission_interface/SimpleTransmission</type>
    <joint name="{j}">
      <hardwareInterface>hardware_interface/EffortJointInterface</hardwareInterface>
    </joint>
    <actuator name="{j}_motor">
      <hardwareInterface>hardware_interface/EffortJointInterface</hardwareInterface>
      <mechanicalReduction>101</mechanicalReduction>
    </actuator>
  </transmission>""" for j in arm)
ros2_joints = "\n".join(f"""    <joint name="{j}">
      <command_interface name="effort">
        <param name="min">-90</param>
        <param name="max">90</param>
      </command_interface>
      <state_interface name="position">
        <param name="initial_value">0.0</param>
      </state_interface>
      <state_interface name="velocity"/>
    </joint>""" for j in arm)
gazebo_refs = "\n".join(f"""  <gazebo reference="link{i}">
    <material>Gazebo/White</material>
    <selfCollide>false</selfCollide>
  </gazebo>""" for i in range(1, 8))

print(f"""<?xml version="1.0" encoding="utf-8"?>
<!-- Generated by tests/data/make_xmate7_ros.py: assets/xmate7.urdf as a ROS package would ship it
     (meshes, transmissions, gazebo and ros2_control tags, extra frames, rotated joint frames,
     a split link). Do not edit by hand. -->
<robot name="xmate7" xmlns:xacro="http://www.ros.org/wiki/xacro">
  <xacro:property name="unused" value="1"/>
{chr(10).join(joints)}

  <material name="xmate_white">
    <color rgba="0.92 0.92 0.92 1.0"/>
  </material>
{chr(10).join(links)}

{transmissions}

  <ros2_control name="xmate7_system" type="system">
    <hardware>
      <plugin>mock_components/GenericSystem</plugin>
      <param name="calculate_dynamics">true</param>
    </hardware>
{ros2_joints}
  </ros2_control>

{gazebo_refs}
  <gazebo>
    <plugin filename="libgazebo_ros2_control.so" name="gazebo_ros2_control">
      <parameters>$(find xmate_description)/config/controllers.yaml</parameters>
    </plugin>
  </gazebo>
</robot>""")
