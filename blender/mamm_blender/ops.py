# Operators, settings and the sidebar panel of the mamm add-on.
#
#   mamm.import_bvh  File > Import > BVH (mamm): an armature and action from mamm.read_bvh.
#   mamm.align       runs mamm.align on the active armature (progress bar) and adds a NEW action.
#   mamm.find_module looks for the module again (options_refresh).
#   VIEW3D_PT_mamm   View3D > Sidebar > mamm: original, control, options, keyframes, Align.
#
# The alignment options are made at registration from mamm.ALIGN_DEFAULTS (and the help texts of
# mamm.ALIGN_OPTION_HELP), so they follow the library: Object.mamm_options holds one property
# per option; only the options set away from their default are passed to mamm.align.
import json
import keyword
import math
import os

import bpy
from bpy_extras.io_utils import ImportHelper

from . import armature

# The options the panel shows first; the others go under "More options".
MAIN_OPTIONS = ("fps", "lambda", "alpha", "seconds", "loop", "foot_lock", "up", "control_type")


def _mamm():
    from . import load_mamm  # the package's loader (preference folder, then sys.path)

    return load_mamm()


def prop_id(key):
    """The Blender property of an option: its key, 'lam' for 'lambda' (as mamm.align's keyword),
    a trailing '_' for any other Python keyword."""
    if key == "lambda":
        return "lam"
    return key + "_" if keyword.iskeyword(key) else key


def _short(v):
    """A float property's value as the decimal the user typed (Blender stores float32)."""
    return float(f"{v:.7g}")


def option_values(options_group, defaults):
    """The mamm.align keyword arguments of the options set away from their defaults. Options whose
    default is not a bool, int, float or str are text: empty is the default (None), else JSON
    ('12', '[0, 8]', '"inf"') or plain text."""
    out = {}
    for key, default in defaults.items():
        value = getattr(options_group, prop_id(key))
        if isinstance(default, bool) or isinstance(default, int) or isinstance(default, str):
            if value != default:
                out[key] = value
        elif isinstance(default, float):
            if _short(value) != _short(default):
                out[key] = _short(value)
        else:
            text = value.strip()
            if text == (json.dumps(default) if default is not None else ""):
                continue
            if not text:
                out[key] = None
                continue
            try:
                out[key] = json.loads(text)
            except ValueError:
                out[key] = text
    if "lambda" in out:
        out["lam"] = out.pop("lambda")
    return out


def _option_property(key, default, help_text):
    name = key.replace("_", " ")
    if isinstance(default, bool):
        return bpy.props.BoolProperty(name=name, description=help_text, default=default)
    if isinstance(default, int):
        return bpy.props.IntProperty(name=name, description=help_text, default=default)
    if isinstance(default, float) and math.isfinite(default):
        return bpy.props.FloatProperty(
            name=name, description=help_text, default=default, precision=4
        )
    if isinstance(default, str):
        return bpy.props.StringProperty(name=name, description=help_text, default=default)
    text = "" if default is None else json.dumps(default)
    return bpy.props.StringProperty(
        name=name,
        description=help_text + " (empty: default; else a JSON value)",
        default=text,
    )


_options_class = None


def options_refresh():
    """Registers Object.mamm_options from mamm.ALIGN_DEFAULTS once the module can be imported
    (at registration, or when the preference's folder changes). Returns True when registered."""
    global _options_class
    if _options_class is not None:
        return True
    try:
        mamm = _mamm()
    except ImportError:
        return False
    helps = getattr(mamm, "ALIGN_OPTION_HELP", {})
    annotations = {
        prop_id(k): _option_property(k, v, helps.get(k, k)) for k, v in mamm.ALIGN_DEFAULTS.items()
    }
    cls = type("MAMM_PG_options", (bpy.types.PropertyGroup,), {"__annotations__": annotations})
    bpy.utils.register_class(cls)
    bpy.types.Object.mamm_options = bpy.props.PointerProperty(type=cls)
    _options_class = cls
    return True


def _is_armature(self, obj):
    return obj.type == "ARMATURE"


class MAMM_PG_settings(bpy.types.PropertyGroup):
    original: bpy.props.EnumProperty(
        name="Original",
        items=(
            ("ACTION", "Action", "The armature's current action"),
            ("FILE", "BVH file", "A BVH file on the armature's skeleton"),
        ),
        default="ACTION",
    )
    original_action: bpy.props.PointerProperty(
        name="Action",
        description="The original action (kept when Align makes the new one active); empty: "
        "the armature's current action",
        type=bpy.types.Action,
    )
    original_path: bpy.props.StringProperty(name="BVH", subtype="FILE_PATH")
    control: bpy.props.EnumProperty(
        name="Control",
        items=(
            ("FILE", "File", "Audio (.wav/.flac/.ogg), sketch (.json/.svg), wave (.json/.csv), "
             "labels (.txt/.labels) or motion (.bvh); the kind from the extension or the "
             "control type option"),
            ("OBJECT", "Armature", "Another armature's current action (a motion control)"),
        ),
        default="FILE",
    )
    control_path: bpy.props.StringProperty(name="File", subtype="FILE_PATH")
    control_object: bpy.props.PointerProperty(
        name="Armature", type=bpy.types.Object, poll=_is_armature
    )
    keyframes_path: bpy.props.StringProperty(
        name="Keyframes",
        description="A keyframes JSON file ({\"soft\": [...], \"hard\": [...], \"negative\": "
        "[...]}, as `mamm align --keyframes`)",
        subtype="FILE_PATH",
    )
    use_markers: bpy.props.BoolProperty(
        name="Markers as keyframes",
        description="Timeline markers named 'hard:N' or 'soft:N[:W]': at the marker's frame the "
        "output shows the original's frame N (the action's scene frame, or the BVH file's "
        "0-based frame), hard or soft with weight W",
        default=False,
    )
    frame_start: bpy.props.IntProperty(
        name="Start frame", description="Scene frame of the new action's first frame", default=1
    )


def _path(p):
    return os.path.abspath(bpy.path.abspath(p)) if p else ""


def _marker_keyframes(scene, settings, original_start, out_fps):
    """(soft, hard) keyframe lists for mamm.align from the scene's 'hard:N'/'soft:N[:W]' markers."""
    scene_fps = scene.render.fps / scene.render.fps_base
    soft, hard = [], []
    for m in scene.timeline_markers:
        parts = m.name.strip().split(":")
        kind = parts[0].strip().lower()
        if kind not in ("hard", "soft"):
            continue
        try:
            frame = int(parts[1]) - original_start
            weight = float(parts[2]) if len(parts) > 2 else None
        except (IndexError, ValueError):
            raise ValueError(
                f"marker '{m.name}' at frame {m.frame}: expected 'hard:N' or 'soft:N[:W]' with "
                "N a whole frame and W a number"
            ) from None
        if len(parts) > 3 or (kind == "hard" and weight is not None):
            raise ValueError(f"marker '{m.name}': expected 'hard:N' or 'soft:N[:W]'")
        out = round((m.frame - settings.frame_start) * out_fps / scene_fps)
        if out < 0 or frame < 0:
            raise ValueError(f"marker '{m.name}' at frame {m.frame} lies before the clip's start")
        if kind == "hard":
            hard.append((out, frame))
        else:
            soft.append((out, frame) if weight is None else (out, frame, weight))
    return soft, hard


def _original_action(obj):
    s = obj.mamm
    if s.original_action is not None:
        return s.original_action
    return obj.animation_data.action if obj.animation_data else None


def align_arguments(context, obj):
    """(original, control, keyword arguments) of mamm.align for the armature `obj` as its panel
    is set."""
    mamm = _mamm()
    s = obj.mamm
    if s.original == "ACTION":
        action = _original_action(obj)
        original = armature.motion_from_action(mamm, obj, action, scene=context.scene)
        original_start = math.floor(action.frame_range[0] + 0.5)
    else:
        if not s.original_path:
            raise ValueError("choose the original's BVH file")
        original = mamm.read_bvh(_path(s.original_path))
        original_start = 0
    if s.control == "FILE":
        if not s.control_path:
            raise ValueError("choose the control file")
        control = _path(s.control_path)
    else:
        if s.control_object is None:
            raise ValueError("choose the control armature")
        control = armature.motion_from_action(mamm, s.control_object, scene=context.scene)
    kwargs = option_values(obj.mamm_options, mamm.ALIGN_DEFAULTS)
    if s.keyframes_path:
        kwargs["keyframes"] = _path(s.keyframes_path)
    if s.use_markers:
        fps = kwargs.get("fps", mamm.ALIGN_DEFAULTS["fps"])
        soft, hard = _marker_keyframes(context.scene, s, original_start, fps)
        kwargs["soft"], kwargs["hard"] = soft, hard
    return original, control, kwargs


class MAMM_OT_import_bvh(bpy.types.Operator, ImportHelper):
    """Import a BVH file as an armature and action through the mamm module (mamm.read_bvh)"""

    bl_idname = "mamm.import_bvh"
    bl_label = "Import BVH (mamm)"
    bl_options = {"REGISTER", "UNDO"}

    filename_ext = ".bvh"
    filter_glob: bpy.props.StringProperty(default="*.bvh", options={"HIDDEN"})
    up: bpy.props.EnumProperty(
        name="Up axis",
        description="The file's up axis; the armature object turns it to Blender's Z",
        items=(
            ("auto", "Auto", "Guessed from the motion (mamm.Motion.up_axis, as align's up=auto)"),
            ("y", "Y up", "Most BVH files (CMU)"),
            ("z", "Z up", "No turn (Blender exports)"),
            ("-y", "-Y up", ""),
            ("-z", "-Z up", ""),
            ("x", "X up", ""),
            ("-x", "-X up", ""),
        ),
        # Y as Blender's own importer: the guess is wrong on a real clip (cmu_cc_library/001_14,
        # a climb, reads as -Y up).
        default="y",
    )
    scale: bpy.props.FloatProperty(
        name="Scale", description="Object scale (file units to Blender units)", default=1.0,
        min=1e-6,
    )
    frame_start: bpy.props.IntProperty(name="Start frame", default=1)
    use_scene_rate: bpy.props.BoolProperty(
        name="Set scene rate and range", description="Scene fps and frame range to the clip's",
        default=True,
    )

    def execute(self, context):
        try:
            mamm = _mamm()
            motion = mamm.read_bvh(self.filepath)
            name = os.path.splitext(os.path.basename(self.filepath))[0]
            if context.object is not None and context.object.mode != "OBJECT":
                bpy.ops.object.mode_set(mode="OBJECT")
            obj = armature.build_armature(context, motion, name, self.up, self.scale)
            obj.mamm.original_action = armature.write_action(obj, motion, name, self.frame_start)
            obj.mamm.frame_start = self.frame_start
            if self.use_scene_rate:
                armature.set_scene_rate(context.scene, motion.fps, self.frame_start, motion.frames)
        except (ImportError, ValueError, OSError) as e:  # mamm.IoError is a ValueError
            self.report({"ERROR"}, str(e))
            return {"CANCELLED"}
        self.report({"INFO"}, f"{name}: {motion.joints} joints, {motion.frames} frames at "
                    f"{motion.fps:g} fps")
        return {"FINISHED"}


class MAMM_OT_align(bpy.types.Operator):
    """Align the original to the control with mamm and add the result as a new action"""

    bl_idname = "mamm.align"
    bl_label = "Align"
    bl_options = {"REGISTER", "UNDO"}

    @classmethod
    def poll(cls, context):
        obj = context.object
        return obj is not None and obj.type == "ARMATURE" and _options_class is not None

    def execute(self, context):
        obj = context.object
        wm = context.window_manager
        try:
            mamm = _mamm()
            original, control, kwargs = align_arguments(context, obj)
            wm.progress_begin(0, 1000)
            try:
                out, _plan, report = mamm.align(
                    original,
                    control,
                    progress=lambda p: wm.progress_update(int(1000 * p.fraction)),
                    **kwargs,
                )
            finally:
                wm.progress_end()
            s = obj.mamm
            if s.original == "ACTION":
                if s.original_action is None:
                    s.original_action = _original_action(obj)  # stays the original
                base = s.original_action.name
            else:
                base = os.path.splitext(os.path.basename(s.original_path))[0]
            action = armature.write_action(obj, out, base + ".mamm", s.frame_start)
            report.pop("features", None)
            action["mamm_report"] = json.dumps(report)
        except (ImportError, ValueError, TypeError, RuntimeError, ArithmeticError, OSError) as e:
            self.report({"ERROR"}, str(e))
            return {"CANCELLED"}
        q = report.get("quality", {})
        figures = ", ".join(f"{k} {v:.3g}" for k, v in q.items() if isinstance(v, (int, float)))
        self.report({"INFO"}, f"{action.name}: {out.frames} frames at {out.fps:g} fps; {figures}")
        return {"FINISHED"}


class MAMM_OT_find_module(bpy.types.Operator):
    """Look for the mamm module again (after a pip install or a new preference folder)"""

    bl_idname = "mamm.find_module"
    bl_label = "Find the mamm module"

    def execute(self, context):
        if options_refresh():
            self.report({"INFO"}, f"mamm: {_mamm().__file__}")
            return {"FINISHED"}
        try:
            _mamm()
        except ImportError as e:
            self.report({"ERROR"}, str(e))
        return {"CANCELLED"}


class VIEW3D_PT_mamm(bpy.types.Panel):
    bl_label = "mamm"
    bl_space_type = "VIEW_3D"
    bl_region_type = "UI"
    bl_category = "mamm"

    def draw(self, context):
        layout = self.layout
        layout.operator(MAMM_OT_import_bvh.bl_idname, icon="IMPORT")
        if _options_class is None:  # no class registration while drawing: the button retries
            col = layout.column()
            col.label(text="mamm module not found:", icon="ERROR")
            col.label(text="set its folder in Preferences > Add-ons > mamm")
            col.operator(MAMM_OT_find_module.bl_idname, icon="FILE_REFRESH")
            return
        obj = context.object
        if obj is None or obj.type != "ARMATURE":
            layout.label(text="Select an armature", icon="INFO")
            return
        s = obj.mamm
        box = layout.box()
        box.label(text="Original", icon="ARMATURE_DATA")
        box.prop(s, "original", expand=True)
        if s.original == "ACTION":
            box.prop(s, "original_action")
            if s.original_action is None:
                action = obj.animation_data.action if obj.animation_data else None
                box.label(text=f"current: {action.name if action else '(none)'}", icon="ACTION")
        else:
            box.prop(s, "original_path")
        box = layout.box()
        box.label(text="Control", icon="SOUND")
        box.prop(s, "control", expand=True)
        box.prop(s, "control_path" if s.control == "FILE" else "control_object")
        box = layout.box()
        box.label(text="Options", icon="PREFERENCES")
        for key in MAIN_OPTIONS:
            if hasattr(obj.mamm_options, prop_id(key)):
                box.prop(obj.mamm_options, prop_id(key))
        box = layout.box()
        box.label(text="Keyframes", icon="KEYFRAME")
        box.prop(s, "keyframes_path")
        box.prop(s, "use_markers")
        layout.prop(s, "frame_start")
        layout.operator(MAMM_OT_align.bl_idname, icon="PLAY")


class VIEW3D_PT_mamm_more(bpy.types.Panel):
    bl_label = "More options"
    bl_space_type = "VIEW_3D"
    bl_region_type = "UI"
    bl_category = "mamm"
    bl_parent_id = "VIEW3D_PT_mamm"
    bl_options = {"DEFAULT_CLOSED"}

    @classmethod
    def poll(cls, context):
        obj = context.object
        return _options_class is not None and obj is not None and obj.type == "ARMATURE"

    def draw(self, context):
        opts = context.object.mamm_options
        for key in _options_class.__annotations__:
            if key not in {prop_id(k) for k in MAIN_OPTIONS}:
                self.layout.prop(opts, key)


def _menu_import(self, context):
    self.layout.operator(MAMM_OT_import_bvh.bl_idname, text="BVH (mamm) (.bvh)")


classes = (MAMM_PG_settings, MAMM_OT_import_bvh, MAMM_OT_align, MAMM_OT_find_module,
           VIEW3D_PT_mamm, VIEW3D_PT_mamm_more)


def register():
    for c in classes:
        bpy.utils.register_class(c)
    bpy.types.Object.mamm = bpy.props.PointerProperty(type=MAMM_PG_settings)
    bpy.types.TOPBAR_MT_file_import.append(_menu_import)
    options_refresh()


def unregister():
    global _options_class
    bpy.types.TOPBAR_MT_file_import.remove(_menu_import)
    if _options_class is not None:
        del bpy.types.Object.mamm_options
        bpy.utils.unregister_class(_options_class)
        _options_class = None
    del bpy.types.Object.mamm
    for c in reversed(classes):
        bpy.utils.unregister_class(c)
