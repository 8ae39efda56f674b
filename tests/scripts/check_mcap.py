#!/usr/bin/env python3
"""Checks an episode's MCAP file with an independent reader (PyPI `mcap`, CRCs checked, and
`mcap-protobuf-support` decoding with the schemas in the file).

Usage: check_mcap.py FILE.mcap EXPECTED.json

EXPECTED.json holds the run's own counts, as its processes reported them:
  {"ticks": N, "commands": N, "frames": N, "beliefs": N, "goals": N, "results": N,
   "plans": N, "truth": N}

Checks: every topic present with its schema; message counts equal to the run's; log times
monotonic in robot time on every channel and equal to the time stamp inside each message;
the transform tree rooted at the URDF's root (the base); the socket tip's transform, composed
from the tree, against forward kinematics of the URDF on /robot_description at the joint
positions of /joint_states for the same tick (written here, independently of the exporter:
must agree within 1e-9 m) and against the simulator's ground truth on /truth (its rapier
world, single precision: reported, and must agree within 1e-5 m). Prints one JSON line of
numbers; exits 1 with the reasons on failure.
"""
import json
import math
import sys
import xml.etree.ElementTree as ET

from mcap.reader import make_reader
from mcap_protobuf.decoder import DecoderFactory

TOPICS = {
    "/robot_description": "std_msgs/String",
    "/tf": "foxglove.FrameTransforms",
    "/camera/tf": "foxglove.FrameTransforms",
    "/joint_states": "foxglove.JointStates",
    "/joint_commands": "foxglove.JointStates",
    "/camera/wrist/image": "foxglove.RawImage",
    "/camera/wrist/calibration": "foxglove.CameraCalibration",
    "/camera/global/image": "foxglove.RawImage",
    "/camera/global/calibration": "foxglove.CameraCalibration",
    "/scene": "foxglove.SceneUpdate",
    "/perception/obstacles": "foxglove.SceneUpdate",
    "/belief": "disasm.Belief",
    "/robot/spindle": "disasm.Spindle",
    "/robot/wrench": "disasm.FlangeWrench",
    "/robot/safety": "disasm.Safety",
    "/truth": "disasm.GroundTruth",
    "/log": "foxglove.Log",
}
TIP = "tool_tip"
EXACT_M = 1e-9
SINGLE_PRECISION_M = 1e-5

failures = []


def fail(msg):
    failures.append(msg)


# --- small rigid-body algebra (4x4 as nested lists), independent of the exporter ---
def mat(rot, t):
    return [rot[0] + [t[0]], rot[1] + [t[1]], rot[2] + [t[2]], [0.0, 0.0, 0.0, 1.0]]


def mul(a, b):
    return [[sum(a[i][k] * b[k][j] for k in range(4)) for j in range(4)] for i in range(4)]


def quat_rot(x, y, z, w):
    return [
        [1 - 2 * (y * y + z * z), 2 * (x * y - z * w), 2 * (x * z + y * w)],
        [2 * (x * y + z * w), 1 - 2 * (x * x + z * z), 2 * (y * z - x * w)],
        [2 * (x * z - y * w), 2 * (y * z + x * w), 1 - 2 * (x * x + y * y)],
    ]


def rpy_rot(r, p, y):
    cr, sr, cp, sp, cy, sy = math.cos(r), math.sin(r), math.cos(p), math.sin(p), math.cos(y), math.sin(y)
    # URDF: R = Rz(yaw) Ry(pitch) Rx(roll)
    return [
        [cy * cp, cy * sp * sr - sy * cr, cy * sp * cr + sy * sr],
        [sy * cp, sy * sp * sr + cy * cr, sy * sp * cr - cy * sr],
        [-sp, cp * sr, cp * cr],
    ]


def axis_angle(axis, q):
    n = math.sqrt(sum(a * a for a in axis))
    x, y, z = (a / n for a in axis)
    c, s, v = math.cos(q), math.sin(q), 1 - math.cos(q)
    return [
        [c + x * x * v, x * y * v - z * s, x * z * v + y * s],
        [y * x * v + z * s, c + y * y * v, y * z * v - x * s],
        [z * x * v - y * s, z * y * v + x * s, c + z * z * v],
    ]


def numbers(text, default):
    return [float(v) for v in text.split()] if text else default


class Urdf:
    def __init__(self, text):
        root = ET.fromstring(text)
        self.joints = {}
        for j in root.findall("joint"):
            origin = j.find("origin")
            xyz = numbers(origin.get("xyz") if origin is not None else None, [0.0, 0.0, 0.0])
            rpy = numbers(origin.get("rpy") if origin is not None else None, [0.0, 0.0, 0.0])
            axis = j.find("axis")
            self.joints[j.find("child").get("link")] = {
                "name": j.get("name"),
                "type": j.get("type"),
                "parent": j.find("parent").get("link"),
                "origin": mat(rpy_rot(*rpy), xyz),
                "axis": numbers(axis.get("xyz") if axis is not None else None, [1.0, 0.0, 0.0]),
            }
        links = {l.get("name") for l in root.findall("link")}
        roots = links - set(self.joints)
        self.root = roots.pop() if len(roots) == 1 else None

    def pose(self, link, q):
        """The link's pose in the root frame at joint positions q (name -> value)."""
        m = [[1.0 if i == j else 0.0 for j in range(4)] for i in range(4)]
        chain = []
        while link != self.root:
            j = self.joints[link]
            chain.append(j)
            link = j["parent"]
        for j in reversed(chain):
            m = mul(m, j["origin"])
            if j["type"] in ("revolute", "continuous"):
                m = mul(m, mat(axis_angle(j["axis"], q[j["name"]]), [0.0, 0.0, 0.0]))
            elif j["type"] == "prismatic":
                d = q[j["name"]]
                m = mul(m, mat([[1.0, 0, 0], [0, 1.0, 0], [0, 0, 1.0]], [a * d for a in j["axis"]]))
        return m


def stamp_ns(ts):
    return ts.seconds * 1_000_000_000 + ts.nanos if hasattr(ts, "seconds") else None


def main():
    path, expected_path = sys.argv[1], sys.argv[2]
    with open(expected_path) as f:
        want = json.load(f)
    decoders = DecoderFactory()
    messages = {}  # topic -> [(log_time, decoded)]
    with open(path, "rb") as f:
        reader = make_reader(f, validate_crcs=True)
        summary = reader.get_summary()
        schemas = {c.topic: summary.schemas[c.schema_id].name for c in summary.channels.values()}
        decoder_cache = {}
        # log_time_order=False: the file's own order, so monotony is checked as written.
        for schema, channel, message in reader.iter_messages(log_time_order=False):
            if channel.message_encoding == "json":
                value = json.loads(message.data)
            else:
                key = channel.id
                if key not in decoder_cache:
                    decoder_cache[key] = decoders.decoder_for(channel.message_encoding, schema)
                value = decoder_cache[key](message.data)
            messages.setdefault(channel.topic, []).append((message.log_time, value))
    for topic, schema in TOPICS.items():
        if topic not in schemas:
            fail(f"topic {topic} is missing")
        elif schemas[topic] != schema:
            fail(f"topic {topic} has schema {schemas[topic]}, expected {schema}")
    count = {t: len(messages.get(t, [])) for t in TOPICS}
    for topic in ("/tf", "/joint_states", "/robot/spindle", "/robot/wrench", "/robot/safety"):
        if count[topic] != want["ticks"]:
            fail(f"{topic}: {count[topic]} messages, the run had {want['ticks']} ticks")
    if count["/joint_commands"] != want["commands"]:
        fail(f"/joint_commands: {count['/joint_commands']} messages, the run applied {want['commands']} commands")
    for topic in ("/camera/wrist/image", "/camera/wrist/calibration", "/camera/global/image", "/camera/global/calibration"):
        if count[topic] != want["frames"]:
            fail(f"{topic}: {count[topic]} messages, the run had {want['frames']} frames")
    if count["/camera/tf"] != 2 * want["frames"]:
        fail(f"/camera/tf: {count['/camera/tf']} messages, expected two per camera tick")
    for topic in ("/belief", "/perception/obstacles"):
        if count[topic] != want["beliefs"]:
            fail(f"{topic}: {count[topic]} messages, perception sent {want['beliefs']} beliefs")
    if count["/truth"] != want["truth"]:
        fail(f"/truth: {count['/truth']} messages, the simulator sent {want['truth']} samples")
    lines = [m.message for _, m in messages.get("/log", [])]
    for prefix, key in (("goal ", "goals"), ("result ", "results"), ("plan: ", "plans")):
        n = sum(1 for l in lines if l.startswith(prefix))
        if n != want[key]:
            fail(f"/log: {n} '{prefix.strip()}' lines, the run had {want[key]} {key}")
    if count["/robot_description"] != 1:
        fail("/robot_description: not exactly one URDF")

    # Time: monotonic per channel, and the stamp inside equals the log time.
    for topic, items in messages.items():
        times = [t for t, _ in items]
        if any(b < a for a, b in zip(times, times[1:])):
            fail(f"{topic}: log times go backwards")
        for t, m in items:
            inner = getattr(m, "timestamp", None)
            if inner is not None and m.HasField("timestamp") and stamp_ns(inner) != t:
                fail(f"{topic}: a message stamped {stamp_ns(inner)} ns logged at {t} ns")
                break
            if topic in ("/tf", "/camera/tf"):
                if any(stamp_ns(tf.timestamp) != t for tf in m.transforms):
                    fail(f"{topic}: a transform stamped apart from its message at {t} ns")
                    break
    if messages.get("/joint_states") and messages["/joint_states"][0][0] != 0:
        fail("/joint_states does not start at robot time 0")

    # The tree.
    urdf = Urdf(messages["/robot_description"][0][1]["data"])
    if urdf.root is None:
        fail("the URDF has no single root link")
    tf_at = {t: m for t, m in messages.get("/tf", [])}
    first = messages["/tf"][0][1]
    parent = {tf.child_frame_id: tf.parent_frame_id for tf in first.transforms}
    for child in parent:
        seen, link = set(), child
        while link in parent:
            if link in seen:
                fail(f"the transform tree has a cycle through {link}")
                break
            seen.add(link)
            link = parent[link]
        if link != urdf.root:
            fail(f"frame {child} hangs from {link}, not from the base {urdf.root}")
    if TIP not in parent:
        fail(f"no transform of {TIP}")
    cameras = {tf.child_frame_id: tf.parent_frame_id for _, m in messages.get("/camera/tf", []) for tf in m.transforms}
    for cam in ("wrist_camera_optical", "global_camera_optical"):
        if cameras.get(cam) != urdf.root:
            fail(f"camera frame {cam} is not a child of the base")

    # The socket tip at the ground truth's ticks.
    joints_at = {t: {j.name: j.position for j in m.joints} for t, m in messages.get("/joint_states", [])}
    worst_fk, worst_truth, compared = 0.0, 0.0, 0
    for t, truth in messages.get("/truth", []):
        if t not in tf_at or t not in joints_at:
            fail(f"no /tf or /joint_states at the ground truth's time {t} ns")
            continue
        edges = {tf.child_frame_id: tf for tf in tf_at[t].transforms}
        m = [[1.0 if i == j else 0.0 for j in range(4)] for i in range(4)]
        link = TIP
        while link != urdf.root and link in edges:
            e = edges[link]
            r, v = e.rotation, e.translation
            m = mul(mat(quat_rot(r.x, r.y, r.z, r.w), [v.x, v.y, v.z]), m)
            link = e.parent_frame_id
        tip = [m[0][3], m[1][3], m[2][3]]
        fk = urdf.pose(TIP, joints_at[t])
        fk_tip = [fk[0][3], fk[1][3], fk[2][3]]
        worst_fk = max(worst_fk, math.dist(tip, fk_tip))
        worst_truth = max(worst_truth, math.dist(tip, [truth["tip_x"], truth["tip_y"], truth["tip_z"]]))
        compared += 1
    if compared == 0:
        fail("no ground-truth tick to compare the socket tip at")
    if worst_fk > EXACT_M:
        fail(f"socket tip off forward kinematics of the recorded joints by {worst_fk:.3e} m (> {EXACT_M} m)")
    if worst_truth > SINGLE_PRECISION_M:
        fail(f"socket tip off the simulator's ground truth by {worst_truth:.3e} m (> {SINGLE_PRECISION_M} m)")

    print(json.dumps({
        "counts": count,
        "tip_ticks_compared": compared,
        "tip_vs_fk_max_m": worst_fk,
        "tip_vs_sim_truth_max_m": worst_truth,
        "root": urdf.root,
    }))
    if failures:
        for f in failures:
            print("FAIL:", f, file=sys.stderr)
        sys.exit(1)


if __name__ == "__main__":
    main()
