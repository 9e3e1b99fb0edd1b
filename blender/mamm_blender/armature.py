# mamm Motion <-> Blender armature and action. No UI here: the operators in ops.py and the tests
# call these functions.
#
# Conventions (mamm::motion::Motion, BVH):
#   joint j has a local translation t_j (file units, in the parent's frame; the root's is its
#   position in the motion's space) and a local rotation q_j (w, x, y, z; the root's is global);
#   global rotation G_j = G_parent q_j, position P_j = P_parent + G_parent t_j. At rest every joint
#   frame is aligned with the motion's axes, so OFFSET_j = rest head_j - rest head_parent.
# Blender:
#   a bone has a rest matrix [B_j | h_j] in armature space (B_j: the bone's rest orientation,
#   Y along the bone) and per frame a basis rotation Q_j and location l_j in its own rest frame;
#   its posed armature-space matrix is
#     M_j = M_parent B_parent^-1 [B_j | h_j - h_parent] [Q_j | l_j].
# So the bone's posed frame is [G_j B_j | P_j] exactly when
#   Q_j = B_j^-1 q_j B_j  and  l_j = B_j^-1 (t_j - (h_j - h_parent))     (root: h_parent = 0),
# which write_action keys and motion_from_action inverts. The armature's space is the motion's
# space; the object's transform converts the axes (BVH files are Y-up, Blender is Z-up): the
# object gets AXIS_CONVERSION[up] times a uniform scale, as Blender's own BVH importer does with
# its global matrix, so a joint's world position is obj.matrix_world @ P_j.
import math

import bpy
import numpy as np
from mathutils import Euler, Matrix, Quaternion, Vector

# Motion axes -> Blender axes, by the file's up axis (the names of mamm's `up` option, as
# mamm.Motion.up_axis guesses it). 'y': the file's +Y up, +Z forward becomes Blender's +Z up, -Y:
# (x, y, z) -> (x, -z, y), a +90 degree turn about X (axis_conversion(from_forward='-Z',
# from_up='Y') in Blender's importer). 'z': already Z-up, no turn. The others: the turn by 90 or
# 180 degrees about one axis that takes that axis to +Z.
AXIS_CONVERSION = {
    "y": Matrix(((1.0, 0.0, 0.0), (0.0, 0.0, -1.0), (0.0, 1.0, 0.0))),  # +90 about X
    "-y": Matrix(((1.0, 0.0, 0.0), (0.0, 0.0, 1.0), (0.0, -1.0, 0.0))),  # -90 about X
    "z": Matrix.Identity(3),
    "-z": Matrix(((1.0, 0.0, 0.0), (0.0, -1.0, 0.0), (0.0, 0.0, -1.0))),  # 180 about X
    "x": Matrix(((0.0, 0.0, -1.0), (0.0, 1.0, 0.0), (1.0, 0.0, 0.0))),  # -90 about Y
    "-x": Matrix(((0.0, 0.0, 1.0), (0.0, 1.0, 0.0), (-1.0, 0.0, 0.0))),  # +90 about Y
}

# Custom properties the importer leaves on bones and actions, read back by motion_from_action.
PROP_JOINT = "mamm_joint"  # the BVH joint name (Blender bone names are unique, <= 63 bytes)
PROP_INDEX = "mamm_index"  # the joint's index in file order
PROP_OFFSET = "mamm_offset"  # the exact OFFSET (bone heads are float32)
PROP_CHANNELS = "mamm_channels"  # the BVH CHANNELS, space-separated
PROP_END_SITE = "mamm_end_site"  # the End Site OFFSET, if any
PROP_FPS = "mamm_fps"  # the action's frame rate (frames per second)
PROP_FRAME_START = "mamm_frame_start"  # the scene frame of the action's frame 0

# Channels for bones of armatures that mamm did not import (CMU order).
DEFAULT_ROOT_CHANNELS = "Xposition Yposition Zposition Zrotation Yrotation Xrotation"
DEFAULT_CHANNELS = "Zrotation Yrotation Xrotation"


def _qmul(a, b):
    """Hamilton product of (..., 4) arrays of (w, x, y, z) quaternions."""
    aw, ax, ay, az = np.moveaxis(a, -1, 0)
    bw, bx, by, bz = np.moveaxis(b, -1, 0)
    return np.stack(
        (
            aw * bw - ax * bx - ay * by - az * bz,
            aw * bx + ax * bw + ay * bz - az * by,
            aw * by - ax * bz + ay * bw + az * bx,
            aw * bz + ax * by - ay * bx + az * bw,
        ),
        axis=-1,
    )


def _conj(q):
    return q * np.array([1.0, -1.0, -1.0, -1.0])


def _continuous(q):
    """(F, 4) quaternions with signs flipped so consecutive ones lie in the same hemisphere (the
    same rotations; keeps Blender's interpolation between keys short)."""
    # q[f] flips when its dot with the (possibly flipped) q[f-1] is negative: the product of the
    # signs of the unflipped consecutive dots up to f.
    sign = np.cumprod(np.where(np.einsum("fi,fi->f", q[1:], q[:-1]) < 0.0, -1.0, 1.0))
    out = q.copy()
    out[1:] *= sign[:, None]
    return out


def rest_heads(motion):
    """(J, 3) rest positions of the joints (file units): OFFSETs summed down the hierarchy."""
    offsets = np.asarray(motion.offsets, dtype=float)
    heads = np.zeros_like(offsets)
    for j, p in enumerate(motion.parents):
        heads[j] = offsets[j] + (heads[p] if p >= 0 else 0.0)
    return heads


def _tails(motion, heads):
    """A tail per joint for the edit bones: towards its children's mean head, else its End Site,
    else along its parent's bone; never shorter than 2 % of the skeleton's extent (Blender deletes
    zero-length bones). Only the look of the bones depends on this, not any pose."""
    extent = motion.rest_extent
    parents = motion.parents
    children = [[] for _ in parents]
    for j, p in enumerate(parents):
        if p >= 0:
            children[p].append(j)
    tails = np.zeros_like(heads)
    minimum = 0.02 * extent
    for j in range(len(parents)):
        d = None
        if children[j]:
            d = np.mean(heads[children[j]], axis=0) - heads[j]
        elif motion.end_sites[j] is not None:
            d = np.asarray(motion.end_sites[j], dtype=float)
        if d is None or np.linalg.norm(d) < minimum:
            p = parents[j]
            d = (tails[p] - heads[p]) if p >= 0 else np.array([0.0, 1.0, 0.0])
            n = np.linalg.norm(d)
            d = d / n * max(minimum, 0.5 * n) if n > 0 else np.array([0.0, minimum, 0.0])
        tails[j] = heads[j] + d
    return tails


def build_armature(context, motion, name, up="y", scale=1.0):
    """A new armature object (linked to the active collection, made active) with one bone per
    joint of `motion`: heads at the rest pose, roll 0, unconnected (so every OFFSET is kept), the
    bone's joint name, index, exact OFFSET, CHANNELS and End Site as custom properties. The object's
    matrix is AXIS_CONVERSION[up] times `scale` ('auto': motion.up_axis). Returns the object."""
    if up == "auto":
        up = motion.up_axis
    if up not in AXIS_CONVERSION:
        raise ValueError(f"up must be one of {sorted(AXIS_CONVERSION)} (got {up!r})")
    if not (scale > 0.0 and math.isfinite(scale)):
        raise ValueError(f"scale must be > 0 (got {scale})")
    arm = bpy.data.armatures.new(name)
    obj = bpy.data.objects.new(name, arm)
    context.collection.objects.link(obj)
    obj.matrix_world = (AXIS_CONVERSION[up] @ Matrix.Scale(scale, 3)).to_4x4()
    heads = rest_heads(motion)
    tails = _tails(motion, heads)
    # Edit bones need edit mode on the active object.
    for o in context.view_layer.objects:
        o.select_set(False)
    context.view_layer.objects.active = obj
    obj.select_set(True)
    bpy.ops.object.mode_set(mode="EDIT")
    bone_names = []
    for j, joint in enumerate(motion.joint_names):
        eb = arm.edit_bones.new(joint)
        eb.head = Vector(heads[j])
        eb.tail = Vector(tails[j])
        eb.roll = 0.0
        p = motion.parents[j]
        if p >= 0:
            eb.parent = arm.edit_bones[bone_names[p]]
            eb.use_connect = False
        bone_names.append(eb.name)  # Blender's name: unique, maybe truncated
    bpy.ops.object.mode_set(mode="OBJECT")
    for b in bone_names:
        obj.pose.bones[b].rotation_mode = "QUATERNION"  # keys as the module's rotations
    offsets = np.asarray(motion.offsets, dtype=float)
    for j, b in enumerate(bone_names):
        bone = arm.bones[b]
        bone[PROP_JOINT] = motion.joint_names[j]
        bone[PROP_INDEX] = j
        bone[PROP_OFFSET] = [float(v) for v in offsets[j]]
        bone[PROP_CHANNELS] = " ".join(motion.channels[j])
        if motion.end_sites[j] is not None:
            bone[PROP_END_SITE] = [float(v) for v in motion.end_sites[j]]
    return obj


def joint_bones(obj):
    """The armature's bones in joint order: those with mamm_index by it, then the rest depth
    first (a parent before its children), as mamm needs. Raises ValueError unless there is exactly
    one root bone."""
    bones = list(obj.data.bones)
    roots = [b for b in bones if b.parent is None]
    if len(roots) != 1:
        raise ValueError(
            f"armature '{obj.name}' has {len(roots)} root bones; mamm needs exactly one "
            "(a BVH skeleton has one ROOT)"
        )
    if all(PROP_INDEX in b for b in bones):
        ordered = sorted(bones, key=lambda b: b[PROP_INDEX])
        seen = set()
        for b in ordered:
            if b.parent is not None and b.parent.name not in seen:
                break
            seen.add(b.name)
        else:
            return ordered
    ordered = []
    stack = [roots[0]]
    while stack:
        b = stack.pop()
        ordered.append(b)
        stack.extend(reversed(b.children))
    return ordered


def _bone_map(obj, motion):
    """Bone name per joint of `motion`, matched by the mamm_joint property, else by name."""
    by_joint = {}
    for b in obj.data.bones:
        by_joint.setdefault(b.get(PROP_JOINT, b.name), b.name)
    missing = [n for n in motion.joint_names if n not in by_joint]
    if missing:
        shown = ", ".join(repr(n) for n in missing[:5]) + (" ..." if len(missing) > 5 else "")
        raise ValueError(
            f"armature '{obj.name}' has no bone for the joints {shown}; the motion's skeleton must "
            "be the armature's (import the BVH with Import BVH (mamm))"
        )
    names = [by_joint[n] for n in motion.joint_names]
    parents = motion.parents
    for j, b in enumerate(names):
        parent = obj.data.bones[b].parent
        want = names[parents[j]] if parents[j] >= 0 else None
        if (parent.name if parent else None) != want:
            raise ValueError(
                f"bone '{b}' of armature '{obj.name}' has parent "
                f"{parent.name if parent else None!r}, the motion's joint has {want!r}"
            )
    return names


def _rest(obj, names):
    """(J, 4) rest orientations B_j as quaternions and (J, 3) h_j - h_parent, in armature space."""
    bones = obj.data.bones
    qb = np.zeros((len(names), 4))
    rel = np.zeros((len(names), 3))
    for j, n in enumerate(names):
        b = bones[n]
        qb[j] = tuple(b.matrix_local.to_quaternion().normalized())
        rel[j] = b.head_local - (b.parent.head_local if b.parent else Vector())
    return qb, rel


def _set_fcurve(action, path, index, group, frames, values):
    fc = action.fcurves.new(path, index=index, action_group=group)
    fc.keyframe_points.add(len(frames))
    co = np.empty(2 * len(frames))
    co[0::2] = frames
    co[1::2] = values
    fc.keyframe_points.foreach_set("co", co)
    # Keys on every frame: LINEAR between them (frames themselves are exact in any mode).
    fc.keyframe_points.foreach_set("interpolation", [1] * len(frames))  # 1 = 'LINEAR'
    fc.update()


def write_action(obj, motion, name, frame_start=1):
    """A NEW action `name` (Blender may add a .001 suffix) holding `motion` on the armature
    `obj`, made the object's active action: frame f of the motion is scene frame frame_start + f.
    Keys every frame's bone rotation (in the bone's rotation mode: quaternion, as the importer
    sets, or its Euler order; the mode is left as it is, so other actions still play) and, for
    joints whose translation ever differs
    from their OFFSET (the root, position channels), location. Existing actions are kept (their
    fake user set, so a replaced one is not lost). Returns the action."""
    names = _bone_map(obj, motion)
    qb, rel = _rest(obj, names)
    F, J = motion.frames, motion.joints
    frames = frame_start + np.arange(F, dtype=float)
    q = np.asarray(motion.rotations, dtype=float)  # (F, J, 4)
    t = np.asarray(motion.translations, dtype=float).reshape(F, J, 3)
    offsets = np.asarray(motion.offsets, dtype=float)
    tol = 1e-9 * motion.rest_extent
    if obj.animation_data is None:
        obj.animation_data_create()
    old = obj.animation_data.action
    if old is not None:
        old.use_fake_user = True
    action = bpy.data.actions.new(name)
    action[PROP_FPS] = float(motion.fps)
    action[PROP_FRAME_START] = int(frame_start)
    for j, b in enumerate(names):
        pb = obj.pose.bones[b]
        path = f'pose.bones["{bpy.utils.escape_identifier(b)}"]'
        basis = _continuous(_qmul(_qmul(_conj(qb[j]), q[:, j]), qb[j]))
        mode = pb.rotation_mode
        if mode == "QUATERNION":
            for i in range(4):
                _set_fcurve(action, path + ".rotation_quaternion", i, b, frames, basis[:, i])
        elif mode == "AXIS_ANGLE":
            raise ValueError(
                f"bone '{b}' uses axis-angle rotation; set it to quaternion or an Euler order"
            )
        else:
            # The bone's Euler order, each frame's angles nearest the previous frame's (no
            # 360-degree jumps between keys).
            euler = np.empty((F, 3))
            prev = Euler((0.0, 0.0, 0.0), mode)
            for f in range(F):
                prev = Quaternion(basis[f]).to_euler(mode, prev)
                euler[f] = tuple(prev)
            for i in range(3):
                _set_fcurve(action, path + ".rotation_euler", i, b, frames, euler[:, i])
        if j == 0 or np.abs(t[:, j] - offsets[j]).max() > tol:
            # l = B^-1 (t - (h - h_parent)), B^-1 applied as a rotation matrix.
            inv = np.array(Quaternion(qb[j]).conjugated().to_matrix())
            loc = (t[:, j] - rel[j]) @ inv.T
            for i in range(3):
                _set_fcurve(action, path + ".location", i, b, frames, loc[:, i])
    obj.animation_data.action = action
    return action


def set_scene_rate(scene, fps, frame_start, frames):
    """Scene rate to `fps` (fps / fps_base, so 29.97 stays exact) and its range to the clip."""
    whole = max(1, round(fps))
    scene.render.fps = whole
    scene.render.fps_base = whole / fps
    scene.frame_start = frame_start
    scene.frame_end = frame_start + frames - 1


def _eval(fcurves, path, n, frames, default):
    out = np.tile(np.asarray(default, dtype=float), (len(frames), 1))
    for i in range(n):
        fc = fcurves.find(path, index=i)
        if fc is not None:
            out[:, i] = [fc.evaluate(f) for f in frames]
    return out


def motion_from_action(mamm, obj, action=None, fps=None, scene=None):
    """The armature's action (default: its active one) as a mamm.Motion on the armature's
    skeleton, the inverse of write_action. Frames: every whole frame of the action's frame range.
    fps: the action's mamm_fps, else the scene's rate. Joint names, OFFSETs, CHANNELS and End Sites
    come from the importer's bone properties; for other armatures from the bone names, the rest
    heads, DEFAULT_(ROOT_)CHANNELS and leaf bones' tails. Pose scale is ignored. Rotation modes:
    quaternion and every Euler order (axis-angle is refused)."""
    if obj is None or obj.type != "ARMATURE":
        raise ValueError("the original must be an armature object")
    if action is None:
        action = obj.animation_data.action if obj.animation_data else None
    if action is None:
        raise ValueError(f"armature '{obj.name}' has no action to use as the original")
    scene = scene or bpy.context.scene
    if fps is None:
        fps = action.get(PROP_FPS) or scene.render.fps / scene.render.fps_base
    bones = joint_bones(obj)
    names = [b.name for b in bones]
    index = {n: j for j, n in enumerate(names)}
    parents = [index[b.parent.name] if b.parent else -1 for b in bones]
    qb, rel = _rest(obj, names)
    offsets = np.array([b.get(PROP_OFFSET, rel[j]) for j, b in enumerate(bones)], dtype=float)
    channels = []
    end_sites = []
    for j, b in enumerate(bones):
        default = DEFAULT_ROOT_CHANNELS if j == 0 else DEFAULT_CHANNELS
        channels.append(str(b.get(PROP_CHANNELS, default)).split())
        if PROP_END_SITE in b:
            end_sites.append(tuple(b[PROP_END_SITE]))
        elif PROP_INDEX not in b and not b.children:
            end_sites.append(tuple(b.tail_local - b.head_local))
        else:
            end_sites.append(None)
    start, end = action.frame_range
    frames = np.arange(math.floor(start + 0.5), math.floor(end + 0.5) + 1, dtype=float)
    F, J = len(frames), len(bones)
    q = np.zeros((F, J, 4))
    t = np.zeros((F, J, 3))
    fcurves = action.fcurves
    for j, n in enumerate(names):
        pb = obj.pose.bones[n]
        path = f'pose.bones["{bpy.utils.escape_identifier(n)}"]'
        mode = pb.rotation_mode
        if mode == "QUATERNION":
            basis = _eval(fcurves, path + ".rotation_quaternion", 4, frames, pb.rotation_quaternion)
            basis /= np.linalg.norm(basis, axis=1, keepdims=True)
        elif mode == "AXIS_ANGLE":
            raise ValueError(
                f"bone '{n}' uses axis-angle rotation; set it to quaternion or an Euler order"
            )
        else:
            e = _eval(fcurves, path + ".rotation_euler", 3, frames, pb.rotation_euler)
            basis = np.array([tuple(Euler(v, mode).to_quaternion()) for v in e])
        loc = _eval(fcurves, path + ".location", 3, frames, pb.location)
        q[:, j] = _qmul(_qmul(qb[j], basis), _conj(qb[j]))
        moved = fcurves.find(path + ".location", index=0) is not None or any(pb.location)
        if moved or j == 0:
            rot = np.array(Quaternion(qb[j]).to_matrix())
            t[:, j] = rel[j] + loc @ rot.T
        else:
            t[:, j] = offsets[j]
    return mamm.Motion(
        joint_names=[b.get(PROP_JOINT, b.name) for b in bones],
        parents=parents,
        offsets=offsets,
        channels=channels,
        translations=t.reshape(F, 3 * J),
        rotations=q,
        fps=float(fps),
        end_sites=end_sites,
    )
