# The Blender add-on (blender/mamm_blender), headless in Debian's Blender:
#   blender -b --factory-startup --python-exit-code 1 --python test_addon.py -- \
#     --zip mamm_blender.zip --module-dir <build>/python (--bundled DATA_DIR | --shared MOTION_DIR)
# (tests/blender/run.sh adds a fresh user folder). It installs the add-on from the zip as a user
# would (Preferences > Add-ons > Install), points its preference at the module, then
#   --bundled: imports DATA_DIR/cmu_01_01_30fps.bvh with the add-on's import operator; aligns it
#     through the add-on's Align operator to DATA_DIR/wave_chirp.json (again from a BVH file with
#     a keyframes file, and to another armature's action; timeline markers are mapped to
#     keyframes); checks that the original action is kept and the new one added, and that on
#     EVERY frame of each the armature's bone heads (world space, evaluated pose after
#     scene.frame_set) match the module's forward kinematics of the same motion
#     (mamm.Motion.positions) through the object's axis conversion, within 1e-4 of the skeleton
#     height; the action read back (motion_from_action) gives the same FK; the same for an
#     armature mamm did not make (Euler bones, no mamm_* properties).
#   --shared: the same import check for every BVH under MOTION_DIR, on every frame (--stride N:
#     every Nth, first and last always), and for the written align output of one file per
#     skeleton family.
# Any failed check raises, so Blender exits 1 (--python-exit-code 1).
import argparse
import math
import os
import sys
import time

import addon_utils
import bpy
import numpy as np

argv = sys.argv[sys.argv.index("--") + 1 :] if "--" in sys.argv else []
ap = argparse.ArgumentParser()
ap.add_argument("--zip", required=True)
ap.add_argument("--module-dir", required=True)
ap.add_argument("--bundled")
ap.add_argument("--shared")
ap.add_argument("--stride", type=int, default=1)
args = ap.parse_args(argv)

TOLERANCE = 1e-4  # of the skeleton height (mamm.Motion.rest_extent)
started = time.time()


def install_addon():
    assert "mamm" not in sys.modules, "mamm was importable before the add-on's preference was set"
    bpy.ops.preferences.addon_install(filepath=os.path.abspath(args.zip), overwrite=True)
    addon_utils.modules_refresh()
    mod = addon_utils.enable("mamm_blender", default_set=True, handle_error=None)
    assert mod is not None, "the add-on did not enable"
    installed = os.path.dirname(mod.__file__)
    user = bpy.utils.user_resource("SCRIPTS", path="addons")
    assert installed.startswith(user), f"add-on loaded from {installed}, not the install {user}"
    # No module yet: the panel's options wait for it, and looking again says why.
    assert not hasattr(bpy.types.Object, "mamm_options")
    assert hasattr(bpy.types, "VIEW3D_PT_mamm") and hasattr(bpy.types, "VIEW3D_PT_mamm_more")
    print("  (an error report follows on purpose: the module's folder is not set yet)")
    try:
        bpy.ops.mamm.find_module()
        raise AssertionError("mamm.find_module succeeded without the module")
    except RuntimeError as e:
        assert "the mamm Python module was not found" in str(e), e
    prefs = bpy.context.preferences.addons["mamm_blender"].preferences
    prefs.module_dir = os.path.abspath(args.module_dir)  # its update registers the options
    assert hasattr(bpy.types.Object, "mamm_options"), "options not registered from ALIGN_DEFAULTS"
    import mamm

    assert os.path.dirname(mamm.__file__) == os.path.abspath(args.module_dir), mamm.__file__
    return sys.modules["mamm_blender"], mamm


addon, mamm = install_addon()
armature = sys.modules["mamm_blender.armature"]


def compare(obj, motion, frame_start, label, stride=1):
    """Worst |Blender bone head - FK| over the frames (world space), in skeleton heights."""
    P = motion.positions()  # (F, J, 3) file units, the armature's space
    M = np.array(obj.matrix_world)
    A, b = M[:3, :3], M[:3, 3]
    names = armature._bone_map(obj, motion)
    order = [obj.pose.bones.find(n) for n in names]
    height = motion.rest_extent * np.abs(np.linalg.det(A)) ** (1.0 / 3.0)  # world units
    frames = sorted(set(range(0, motion.frames, stride)) | {motion.frames - 1})
    scene = bpy.context.scene
    buf = np.empty(3 * len(obj.pose.bones), dtype=np.float32)
    worst = 0.0
    for f in frames:
        scene.frame_set(frame_start + f)
        ev = obj.evaluated_get(bpy.context.evaluated_depsgraph_get())
        ev.pose.bones.foreach_get("head", buf)
        heads = buf.reshape(-1, 3)[order].astype(float) @ A.T + b
        want = P[f] @ A.T + b
        worst = max(worst, float(np.abs(heads - want).max()))
    rel = worst / height
    print(f"  {label}: {len(frames)} of {motion.frames} frames, {motion.joints} joints, "
          f"worst {rel:.2e} of the height")
    assert rel <= TOLERANCE, f"{label}: bone heads {rel:.3g} of the height from FK (> {TOLERANCE})"
    return len(frames)


def import_bvh(path, **options):
    before = set(bpy.data.objects)
    r = bpy.ops.mamm.import_bvh(filepath=path, **options)
    assert r == {"FINISHED"}, r
    (obj,) = set(bpy.data.objects) - before
    assert obj.type == "ARMATURE" and obj.animation_data.action is not None
    return obj


def check_read_back(obj, motion, label):
    """motion_from_action(obj) has the same skeleton and FK as `motion`."""
    back = armature.motion_from_action(mamm, obj)
    assert back.joint_names == motion.joint_names, label
    assert back.parents == motion.parents, label
    assert back.channels == motion.channels, label
    assert back.frames == motion.frames and math.isclose(back.fps, motion.fps), label
    np.testing.assert_allclose(back.offsets, motion.offsets, rtol=0, atol=1e-12)
    err = np.abs(back.positions() - motion.positions()).max() / motion.rest_extent
    print(f"  {label} read back: FK within {err:.2e} of the height")
    assert err <= TOLERANCE, f"{label}: the action read back is {err:.3g} of the height off"
    return back


class FakeLayout:
    """Stands for a panel's layout: every prop() must name a property of its data."""

    def __init__(self):
        self.props = []

    def prop(self, data, name, **kw):
        assert name in data.bl_rna.properties, f"the panel draws a missing property {name!r}"
        self.props.append(name)

    def operator(self, idname, **kw):
        module, op = idname.split(".")
        assert hasattr(getattr(bpy.ops, module), op), idname

    def label(self, **kw):
        pass

    def box(self):
        return self

    def column(self):
        return self


def draw_panels(obj):
    """The names the mamm panels draw for the armature `obj` (both original/control modes)."""
    import types

    drawn = set()
    for original, control in (("ACTION", "FILE"), ("FILE", "OBJECT")):
        obj.mamm.original, obj.mamm.control = original, control
        for panel in (bpy.types.VIEW3D_PT_mamm, bpy.types.VIEW3D_PT_mamm_more):
            layout = FakeLayout()
            panel.draw(types.SimpleNamespace(layout=layout), types.SimpleNamespace(object=obj))
            drawn |= set(layout.props)
    obj.mamm.original, obj.mamm.control = "ACTION", "FILE"
    return drawn


def remove_object(obj):
    """Removes the armature object, its armature and its action."""
    arm, action = obj.data, obj.animation_data.action
    bpy.data.objects.remove(obj)
    bpy.data.armatures.remove(arm)
    bpy.data.actions.remove(action)


def remove(obj):
    arm = obj.data
    actions = [a for a in bpy.data.actions]
    bpy.data.objects.remove(obj)
    bpy.data.armatures.remove(arm)
    for a in actions:
        bpy.data.actions.remove(a)


def bundled(data):
    clip = os.path.join(data, "cmu_01_01_30fps.bvh")
    control = os.path.join(data, "wave_chirp.json")
    motion = mamm.read_bvh(clip)
    obj = import_bvh(clip)
    start = obj.mamm.frame_start
    original = obj.animation_data.action
    scene = bpy.context.scene
    assert (scene.frame_start, scene.frame_end) == (start, start + motion.frames - 1)
    assert math.isclose(scene.render.fps / scene.render.fps_base, motion.fps)
    # The Y-up file stands on Blender's Z: +90 degrees about X (the default; auto guesses the same).
    assert motion.up_axis == "y"
    np.testing.assert_allclose(np.array(obj.matrix_world)[:3, :3],  # float32 in Blender
                               armature.AXIS_CONVERSION["y"], atol=1e-7)
    heads = np.array([obj.matrix_world @ b.head_local for b in obj.data.bones])
    assert np.ptp(heads[:, 2]) > 0.8 * motion.rest_extent, "not turned to Z-up"
    # Every conversion is a turn taking its axis to Blender's +Z.
    for up, m in armature.AXIS_CONVERSION.items():
        m = np.array(m)
        axis = np.zeros(3)
        axis["xyz".index(up[-1])] = -1.0 if up.startswith("-") else 1.0
        np.testing.assert_allclose(m @ m.T, np.eye(3), atol=0)
        assert np.linalg.det(m) == 1.0 and tuple(m @ axis) == (0.0, 0.0, 1.0), up
    compare(obj, motion, start, "imported original")
    source = check_read_back(obj, motion, "imported original")

    # An armature mamm did not make (no mamm_* bone properties, Euler bones, 1 % scale): the
    # action is keyed as Euler angles in each bone's order and read back by bone names, rest
    # heads and leaf tails.
    foreign = armature.build_armature(bpy.context, motion, "foreign", "y", 0.01)
    for b in foreign.data.bones:
        for k in list(b.keys()):
            del b[k]
    orders = ("XYZ", "ZXY", "YZX", "ZYX")
    for j, pb in enumerate(foreign.pose.bones):
        pb.rotation_mode = orders[j % len(orders)]
    armature.write_action(foreign, motion, "foreign", start)
    paths = {fc.data_path.rsplit(".", 1)[1] for fc in foreign.animation_data.action.fcurves}
    assert paths == {"rotation_euler", "location"}, paths
    compare(foreign, motion, start, "Euler bones")
    back = armature.motion_from_action(mamm, foreign)
    index = [back.joint_names.index(n) for n in motion.joint_names]
    err = np.abs(back.positions()[:, index] - motion.positions()).max() / motion.rest_extent
    print(f"  Euler bones read back: FK within {err:.2e} of the height")
    assert err <= TOLERANCE, err
    for j, e in enumerate(motion.end_sites):
        # Leaf tails are the End Sites but for those shorter than the 2 % least bone length.
        if e is not None and np.linalg.norm(e) >= 0.02 * motion.rest_extent:
            np.testing.assert_allclose(back.end_sites[index[j]], e, atol=1e-5 * motion.rest_extent)
    remove_object(foreign)
    bpy.context.view_layer.objects.active = obj

    # The panels draw every alignment option (made from ALIGN_DEFAULTS) and the settings.
    drawn = draw_panels(obj)
    want = {addon.ops.prop_id(k) for k in mamm.ALIGN_DEFAULTS}
    want |= {"original", "original_action", "original_path", "control", "control_path",
             "control_object", "keyframes_path", "use_markers", "frame_start"}
    assert drawn == want, drawn ^ want

    # Align through the panel's settings and the Align operator.
    obj.mamm.original = "ACTION"
    obj.mamm.control = "FILE"
    obj.mamm.control_path = control
    obj.mamm_options.seconds = "6"
    obj.mamm_options.range = "[0, 8]"
    kwargs = addon.ops.option_values(obj.mamm_options, mamm.ALIGN_DEFAULTS)
    assert kwargs == {"seconds": 6, "range": [0, 8]}, kwargs
    # The operator's progress callback (it drives window_manager.progress_update) sees every
    # solve: count its calls through a stand-in for the module.
    fractions = []

    class Spy:
        def __getattr__(self, name):
            return getattr(mamm, name)

        def align(self, *a, progress=None, **kw):
            def spy(p):
                fractions.append(p.fraction)
                return progress(p)

            return mamm.align(*a, progress=spy, **kw)

    sys.modules["mamm"] = Spy()
    t0 = time.time()
    try:
        assert bpy.ops.mamm.align() == {"FINISHED"}
    finally:
        sys.modules["mamm"] = mamm
    print(f"  align operator: {time.time() - t0:.1f} s, {len(fractions)} progress calls")
    assert len(fractions) > 3 and fractions == sorted(fractions) and fractions[-1] == 1.0
    new = obj.animation_data.action
    assert new is not original and new.name.startswith(original.name + ".mamm"), new.name
    assert original.name in bpy.data.actions and original.use_fake_user
    assert "mamm_report" in new
    out, _, _ = mamm.align(source, control, seconds=6, range=[0, 8])
    assert out.frames == round(new.frame_range[1] - new.frame_range[0]) + 1, new.frame_range
    compare(obj, out, obj.mamm.frame_start, "aligned (new action)")
    check_read_back(obj, out, "aligned (new action)")
    # The original is untouched: switch back and compare again.
    obj.animation_data.action = original
    compare(obj, motion, start, "original after the alignment")

    # The original from a BVH file on the same skeleton (another take of the same subject).
    other = os.path.join(data, "cmu_01_03_30fps_12s.bvh")
    # With a keyframes file: output frame 60 is the file's frame 150.
    keys = os.path.join(bpy.app.tempdir, "keys.json")
    with open(keys, "w") as f:
        f.write('{"hard": [{"output_frame": 60, "original_frame": 150}]}')
    obj.mamm.original = "FILE"
    obj.mamm.original_path = other
    obj.mamm.keyframes_path = keys
    assert bpy.ops.mamm.align() == {"FINISHED"}
    out2, _, report = mamm.align(other, control, seconds=6, range=[0, 8], keyframes=keys)
    assert report["keyframes"]["hard"] == 1, report["keyframes"]
    free, _, _ = mamm.align(other, control, seconds=6, range=[0, 8])
    assert np.abs(free.positions() - out2.positions()).max() > 1e-3 * out2.rest_extent
    assert obj.animation_data.action.name == "cmu_01_03_30fps_12s.mamm", obj.animation_data.action

    compare(obj, out2, obj.mamm.frame_start, "aligned from a BVH file")
    obj.mamm.original = "ACTION"
    obj.mamm.keyframes_path = ""

    # A motion control: another armature's action (imported, then read back). The original is
    # still the imported action (obj.mamm.original_action), not the active aligned one.
    assert obj.mamm.original_action == original and obj.animation_data.action != original
    ctrl = import_bvh(other, up="auto")  # guessed Y-up
    np.testing.assert_allclose(np.array(ctrl.matrix_world)[:3, :3], armature.AXIS_CONVERSION["y"],
                               atol=1e-7)
    bpy.context.view_layer.objects.active = obj
    scene.frame_start, scene.frame_end = start, start + motion.frames - 1
    obj.mamm.control = "OBJECT"
    obj.mamm.control_object = ctrl
    assert bpy.ops.mamm.align() == {"FINISHED"}
    out3, _, report = mamm.align(
        source, armature.motion_from_action(mamm, ctrl), seconds=6, range=[0, 8]
    )
    assert report["inputs"]["control_type"] == "motion", report["inputs"]
    compare(obj, out3, obj.mamm.frame_start, "aligned to an armature's action")
    obj.mamm.control = "FILE"
    obj.animation_data.action = original

    # A bad file: the operator fails with the reader's FILE:LINE message and adds nothing.
    bad = os.path.join(bpy.app.tempdir, "bad.bvh")
    with open(bad, "w") as f:
        f.write("HIERARCHY\nROOT Hips\n{\n  OFFSET 0 0\n")
    objects = len(bpy.data.objects)
    try:
        bpy.ops.mamm.import_bvh(filepath=bad)
        raise AssertionError("a broken BVH was imported")
    except RuntimeError as e:
        assert f"{bad}:4:" in str(e), e
    assert len(bpy.data.objects) == objects

    # Timeline markers as keyframes: 'hard:N' at scene frame s shows the original's scene frame N
    # at output frame s - start (scene and output both at 30 fps here).
    scene.timeline_markers.new("hard:101", frame=start + 30)
    scene.timeline_markers.new("soft:51:2.5", frame=start + 90)
    scene.timeline_markers.new("a note", frame=start + 5)  # not a keyframe: ignored
    obj.mamm.use_markers = True
    _, _, kw = addon.ops.align_arguments(bpy.context, obj)
    assert kw["hard"] == [(30, 100)] and kw["soft"] == [(90, 50, 2.5)], kw
    scene.timeline_markers.new("hard:x", frame=start + 7)
    try:
        addon.ops.align_arguments(bpy.context, obj)
        raise AssertionError("a bad marker name was accepted")
    except ValueError as e:
        assert "marker 'hard:x' at frame 8" in str(e), e
    scene.timeline_markers.clear()
    obj.mamm.use_markers = False


def shared(folder, stride):
    paths = sorted(
        os.path.join(d, f) for d, _, fs in os.walk(folder) for f in fs if f.endswith(".bvh")
    )
    assert paths, f"no .bvh under {folder}"
    checked = total = 0
    seconds = [0.0, 0.0]  # importing, comparing
    for p in paths:
        t0 = time.time()
        motion = mamm.read_bvh(p)
        obj = import_bvh(p)
        t1 = time.time()
        checked += compare(obj, motion, obj.mamm.frame_start, os.path.relpath(p, folder), stride)
        seconds[0] += t1 - t0
        seconds[1] += time.time() - t1
        total += motion.frames
        remove(obj)
    print(f"{len(paths)} files, {checked} of {total} frames compared; {seconds[0]:.1f} s "
          f"importing, {seconds[1]:.1f} s comparing")

    # Align outputs of each skeleton family (the first file of each top folder but derived_30fps,
    # which repeats them at 30 fps): written by mamm.write_bvh, imported through the add-on, the
    # bones match the FK of the file read back and of the aligned motion itself.
    t0 = time.time()
    families = {}
    for p in paths:
        top = os.path.relpath(p, folder).split(os.sep)[0]
        if top != "derived_30fps":
            families.setdefault(top, p)
    wave = os.path.join(os.path.dirname(os.path.abspath(__file__)), "..", "..", "data",
                        "wave_chirp.json")
    for top, p in sorted(families.items()):
        out, _, _ = mamm.align(p, wave, seconds=4, range=[0, 6])
        written = os.path.join(bpy.app.tempdir, f"{top}.bvh")
        mamm.write_bvh(written, out)
        obj = import_bvh(written)
        label = f"{os.path.relpath(p, folder)} aligned"
        compare(obj, mamm.read_bvh(written), obj.mamm.frame_start, label + ", file read back")
        compare(obj, out, obj.mamm.frame_start, label)
        remove(obj)
    print(f"{len(families)} families aligned and compared in {time.time() - t0:.1f} s")


if args.bundled:
    bundled(args.bundled)
if args.shared:
    shared(args.shared, args.stride)
print(f"test_addon.py: passed in {time.time() - started:.1f} s")
