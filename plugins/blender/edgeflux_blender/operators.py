"""The Blender extension's operators and panel.

- Apply edgeflux fillets: read the edgeflux annotation of the glTF file a
  mesh was imported from and round its edges with a Bevel modifier, one
  bevel weight per annotated edge (the same code the Cycles reference
  harness uses).
- Load edgeflux layers: put an edgeflux EXR's face, edge and composite
  layers into the compositor, with an edge-gain control.
"""
import os

import bpy
from bpy.props import BoolProperty, FloatProperty, StringProperty

from . import annotation, fillets

GAIN_NODE = "edgeflux edge gain"


class EDGEFLUX_OT_apply_fillets(bpy.types.Operator):
    """Round the annotated edges of the meshes imported from an edgeflux-annotated glTF"""

    bl_idname = "edgeflux.apply_fillets"
    bl_label = "Apply edgeflux fillets"
    bl_options = {"REGISTER", "UNDO"}

    filepath: StringProperty(name="glTF file", subtype="FILE_PATH",
                             description="The annotated .gltf/.glb the scene was imported from")
    filter_glob: StringProperty(default="*.gltf;*.glb", options={"HIDDEN"})

    def invoke(self, context, event):
        context.window_manager.fileselect_add(self)
        return {"RUNNING_MODAL"}

    def execute(self, context):
        path = bpy.path.abspath(self.filepath)
        try:
            meshes = annotation.read_annotation(path)
        except (annotation.AnnotationError, OSError, ValueError, KeyError) as e:
            self.report({"ERROR"}, str(e))
            return {"CANCELLED"}
        objects = fillets.find_mesh_objects(meshes)
        done, edges, approximate = set(), 0, 0
        for m in meshes:
            for obj in objects.get(m.mesh_index, []):
                if obj.data.name in done:
                    continue
                done.add(obj.data.name)
                try:
                    info = fillets.apply_fillets(obj, m)
                except fillets.FilletError as e:
                    self.report({"ERROR"}, str(e))
                    return {"CANCELLED"}
                edges += info["matched"]
                approximate += len(info["approximate"])
        if not done:
            self.report({"WARNING"}, f"{os.path.basename(path)}: no mesh in this scene uses its annotated meshes")
            return {"CANCELLED"}
        note = f", {approximate} not at 90° (the Bevel profile is then only approximately circular)" if approximate else ""
        self.report({"INFO"}, f"edgeflux: filleted {edges} edges on {len(done)} mesh(es){note}")
        return {"FINISHED"}


def build_compositor(scene, image, gain=1.0, use_composite_layer=False):
    """Compositor nodes for an edgeflux EXR: face + gain × edge into the
    Composite and Viewer outputs (or the composite layer itself). Returns
    the gain node."""
    scene.use_nodes = True
    tree = scene.node_tree
    nodes, links = tree.nodes, tree.links
    for n in [n for n in nodes if n.name.startswith("edgeflux")]:
        nodes.remove(n)
    src = nodes.new("CompositorNodeImage")
    src.name = "edgeflux layers"
    src.image = image
    src.location = (-600, 0)
    names = [o.name for o in src.outputs]
    for wanted in ("face", "edge", "composite"):
        if wanted not in names:
            raise ValueError(f"{image.filepath}: no '{wanted}' layer (found: {', '.join(names)})")
    g = nodes.new("CompositorNodeValue")
    g.name = GAIN_NODE
    g.label = "Edge gain"
    g.outputs[0].default_value = gain
    g.location = (-600, -300)
    scaled = nodes.new("CompositorNodeMixRGB")
    scaled.name = "edgeflux scaled edge"
    scaled.blend_type = "MULTIPLY"
    scaled.location = (-300, -150)
    links.new(src.outputs["edge"], scaled.inputs[1])
    links.new(g.outputs[0], scaled.inputs[2])
    add = nodes.new("CompositorNodeMixRGB")
    add.name = "edgeflux face plus edge"
    add.blend_type = "ADD"
    add.location = (-100, 0)
    links.new(src.outputs["face"], add.inputs[1])
    links.new(scaled.outputs[0], add.inputs[2])
    switch = nodes.new("CompositorNodeSwitch")
    switch.name = "edgeflux use composite layer"
    switch.check = use_composite_layer
    switch.location = (100, 0)
    links.new(add.outputs[0], switch.inputs[0])
    links.new(src.outputs["composite"], switch.inputs[1])
    out = next((n for n in nodes if n.type == "COMPOSITE"), None) or nodes.new("CompositorNodeComposite")
    view = next((n for n in nodes if n.type == "VIEWER"), None) or nodes.new("CompositorNodeViewer")
    out.location, view.location = (350, 0), (350, -200)
    links.new(switch.outputs[0], out.inputs[0])
    links.new(switch.outputs[0], view.inputs[0])
    return g


class EDGEFLUX_OT_load_layers(bpy.types.Operator):
    """Load an edgeflux EXR's face, edge and composite layers into the compositor"""

    bl_idname = "edgeflux.load_layers"
    bl_label = "Load edgeflux layers"
    bl_options = {"REGISTER", "UNDO"}

    filepath: StringProperty(name="EXR file", subtype="FILE_PATH")
    filter_glob: StringProperty(default="*.exr", options={"HIDDEN"})
    gain: FloatProperty(name="Edge gain", default=1.0, min=0.0, soft_max=10.0,
                        description="Multiplier on the edge-flux layer")
    use_composite_layer: BoolProperty(name="Use composite layer", default=False,
                                      description="Show the renderer's own composite instead of face + gain × edge")

    def invoke(self, context, event):
        context.window_manager.fileselect_add(self)
        return {"RUNNING_MODAL"}

    def execute(self, context):
        path = bpy.path.abspath(self.filepath)
        if not os.path.exists(path):
            self.report({"ERROR"}, f"{path}: not found")
            return {"CANCELLED"}
        image = bpy.data.images.load(path, check_existing=True)
        try:
            build_compositor(context.scene, image, self.gain, self.use_composite_layer)
        except ValueError as e:
            self.report({"ERROR"}, str(e))
            return {"CANCELLED"}
        self.report({"INFO"}, f"edgeflux: layers of {os.path.basename(path)} in the compositor")
        return {"FINISHED"}


class EDGEFLUX_PT_panel(bpy.types.Panel):
    bl_label = "edgeflux"
    bl_space_type = "VIEW_3D"
    bl_region_type = "UI"
    bl_category = "edgeflux"

    def draw(self, context):
        col = self.layout.column(align=True)
        col.operator(EDGEFLUX_OT_apply_fillets.bl_idname, icon="MOD_BEVEL")
        col.operator(EDGEFLUX_OT_load_layers.bl_idname, icon="NODE_COMPOSITING")
        tree = context.scene.node_tree if context.scene.use_nodes else None
        gain = tree.nodes.get(GAIN_NODE) if tree else None
        if gain is not None:
            col.prop(gain.outputs[0], "default_value", text="Edge gain")


CLASSES = (EDGEFLUX_OT_apply_fillets, EDGEFLUX_OT_load_layers, EDGEFLUX_PT_panel)


def register():
    for cls in CLASSES:
        bpy.utils.register_class(cls)


def unregister():
    for cls in reversed(CLASSES):
        bpy.utils.unregister_class(cls)
