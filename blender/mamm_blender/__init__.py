# The mamm Blender add-on: Metric-Aligning Motion Matching on an armature, through the `mamm`
# Python module (built from this repository; see blender/README.md). Registration, the add-on
# preferences (where the module lives) and the module loader; the operators and panel are in
# ops.py, the armature <-> Motion conversion in armature.py.
bl_info = {
    "name": "mamm: Metric-Aligning Motion Matching",
    "author": "the mamm authors",
    "version": (0, 1, 0),
    "blender": (3, 4, 0),
    "location": "View3D > Sidebar > mamm; File > Import > BVH (mamm)",
    "description": "Re-time an armature's animation to follow a control (audio, sketch, wave, "
    "labels or another motion); import BVH without Blender's importer",
    "category": "Animation",
}

import importlib
import os
import sys

import bpy

from . import ops


def _module_dir_changed(self, context):
    ops.options_refresh()


class MAMM_AP_preferences(bpy.types.AddonPreferences):
    bl_idname = __package__

    module_dir: bpy.props.StringProperty(
        name="mamm module folder",
        description="Folder holding the mamm Python module (mamm.cpython-311-*.so), e.g. "
        "<build>/python; empty: wherever `import mamm` finds it (pip install, PYTHONPATH)",
        subtype="DIR_PATH",
        default="",
        update=_module_dir_changed,
    )

    def draw(self, context):
        layout = self.layout
        layout.prop(self, "module_dir")
        try:
            mamm = load_mamm()
            layout.label(text=f"mamm found: {mamm.__file__}", icon="CHECKMARK")
        except ImportError as e:
            layout.label(text=str(e), icon="ERROR")


def module_dir():
    """The preference's folder (absolute), or '' when unset or the add-on is not registered."""
    addon = bpy.context.preferences.addons.get(__package__)
    d = addon.preferences.module_dir if addon else ""
    return os.path.abspath(bpy.path.abspath(d)) if d else ""


def load_mamm():
    """The `mamm` module: from the preference's folder when set (put first on sys.path), else
    wherever `import mamm` finds it. Raises ImportError saying what to set."""
    d = module_dir()
    if d and d not in sys.path:
        sys.path.insert(0, d)
    try:
        mamm = importlib.import_module("mamm")
    except ImportError as e:
        where = f"in '{d}' or " if d else ""
        raise ImportError(
            f"the mamm Python module was not found {where}on sys.path ({e}); set its folder "
            "(<build>/python) in Edit > Preferences > Add-ons > mamm, or start Blender with "
            "PYTHONPATH=<build>/python"
        ) from e
    if d and os.path.dirname(os.path.abspath(mamm.__file__)) != d:
        # An extension module loads once per process: a module found earlier stays.
        print(f"mamm: using {mamm.__file__} (loaded before the preference pointed to {d}; "
              "restart Blender to switch)")
    return mamm


classes = (MAMM_AP_preferences,)


def register():
    for c in classes:
        bpy.utils.register_class(c)
    ops.register()


def unregister():
    ops.unregister()
    for c in reversed(classes):
        bpy.utils.unregister_class(c)
