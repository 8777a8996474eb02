"""Cycles settings and materials for trustworthy reference renders.

Box filter of width 1, direct light only, no adaptive sampling, no
denoising, no clamping, no light tree, a fixed seed, Standard view
transform, 32-bit float EXR, and a shadow terminator offset of 0 on every
object.
"""
import os

import bpy

FILLET_SLOT_NAME = "edgeflux fillet"


def configure(scene, width, height, spp, seed):
    scene.render.engine = "CYCLES"
    c = scene.cycles
    c.device = "CPU"
    c.samples = spp
    c.use_adaptive_sampling = False
    c.use_denoising = False
    c.seed = seed
    c.use_animated_seed = False
    c.max_bounces = 0
    c.sample_clamp_direct = 0.0
    c.sample_clamp_indirect = 0.0
    c.pixel_filter_type = "BOX"
    c.filter_width = 1.0
    c.light_sampling_threshold = 0.0
    # One light is picked per sample. The light tree picks it by an
    # importance estimate that is poor for sharp glossy lobes, which gave
    # fireflies: measured on the four-light cube at 256 spp, the face
    # layer's per-pixel noise was 1.33 with it and 0.016 without.
    c.use_light_tree = False
    c.caustics_reflective = True
    c.caustics_refractive = True
    scene.render.resolution_x = width
    scene.render.resolution_y = height
    scene.render.resolution_percentage = 100
    scene.render.pixel_aspect_x = 1.0
    scene.render.pixel_aspect_y = 1.0
    scene.render.film_transparent = False
    scene.render.use_compositing = False
    scene.render.use_sequencer = False
    scene.view_settings.view_transform = "Standard"
    scene.view_settings.look = "None"
    scene.view_settings.exposure = 0.0
    scene.view_settings.gamma = 1.0
    settings = scene.render.image_settings
    settings.file_format = "OPEN_EXR"
    settings.color_depth = "32"
    settings.color_mode = "RGB"
    settings.exr_codec = "ZIP"
    # No world light: a black background and no ambient term.
    scene.world = None
    for obj in scene.objects:
        if hasattr(obj, "shadow_terminator_geometry_offset"):
            obj.shadow_terminator_geometry_offset = 0.0
        if obj.type == "LIGHT":
            light = obj.data
            if light.type == "SUN":
                light.angle = 0.0
            elif hasattr(light, "shadow_soft_size"):
                light.shadow_soft_size = 0.0
    # Cameras: the importer sets yfov as the vertical field of view.
    if scene.camera is None:
        cams = [o for o in scene.objects if o.type == "CAMERA"]
        if cams:
            scene.camera = cams[0]


def render_to(scene, path):
    scene.render.filepath = path
    bpy.ops.render.render(write_still=True)


#: Seeds of the per-light renders are seed + LIGHT_SEED_STRIDE·k, so that the
#: renders of one reference, and those of its seed + 1 twin that measures
#: its noise, all have independent noise.
LIGHT_SEED_STRIDE = 7919


def _mute_emission():
    """Set every emitting Principled BSDF's Emission Strength to 0 (its
    link, if any, removed); returns what restores them: (socket, value,
    linked-from socket). A material that emits nothing (black or unlinked
    zero strength) is left as it is."""
    muted = []
    for mat in bpy.data.materials:
        if not mat.use_nodes:
            continue
        for node in mat.node_tree.nodes:
            if node.type != "BSDF_PRINCIPLED":
                continue
            colour, strength = node.inputs["Emission Color"], node.inputs["Emission Strength"]
            emits_colour = colour.is_linked or any(c != 0.0 for c in colour.default_value[:3])
            emits = strength.is_linked or strength.default_value != 0.0
            if not (emits_colour and emits):
                continue
            source = strength.links[0].from_socket if strength.is_linked else None
            for link in list(strength.links):
                mat.node_tree.links.remove(link)
            muted.append((strength, strength.default_value, source))
            strength.default_value = 0.0
    return muted


def render_per_light(scene, path, seed):
    """Render each light alone at the scene's sample count and write their
    sum to `path` (float32 R, G, B, ZIP). Direct light is linear in the
    lights, so the sum is the same image as one render with them all, but
    without the noise of Cycles picking one light per sample: at a glossy
    highlight that one light makes, that pick alone leaves a relative noise
    of √((L − 1)/N) with L lights and N samples (5.4% for four lights at 1024
    spp). Emission is in the first render only. Returns the number of
    lights rendered."""
    import OpenEXR
    import numpy as np

    from .metrics import read_exr_rgb

    lights = [o for o in scene.objects if o.type == "LIGHT" and not o.hide_render]
    if len(lights) <= 1:
        render_to(scene, path)
        return len(lights)
    total = None
    part = path + ".light.exr"
    muted = []
    try:
        for k, light in enumerate(lights):
            for other in lights:
                other.hide_render = other is not light
            scene.cycles.seed = seed + LIGHT_SEED_STRIDE * k
            if k == 1:
                # Emission belongs in the sum once: the first render has it.
                muted = _mute_emission()
            render_to(scene, part)
            image = read_exr_rgb(part).astype(np.float64)
            total = image if total is None else total + image
    finally:
        for light in lights:
            light.hide_render = False
        scene.cycles.seed = seed
        for socket, value, source in muted:
            socket.default_value = value
            if source is not None:
                socket.id_data.links.new(source, socket)
        if os.path.exists(part):
            os.remove(part)
    header = {"compression": OpenEXR.ZIP_COMPRESSION, "type": OpenEXR.scanlineimage}
    channels = {c: np.ascontiguousarray(total[:, :, i].astype(np.float32)) for i, c in enumerate("RGB")}
    tmp = path + ".partial.exr"
    with OpenEXR.File(header, channels) as f:
        f.write(tmp)
    os.replace(tmp, path)
    return len(lights)


def _one_node_material(name, node_type, inputs, output):
    """The material `name` (made if missing) as one shader node of
    `node_type`, its `inputs` set, whose `output` is the surface."""
    mat = bpy.data.materials.get(name) or bpy.data.materials.new(name)
    mat.use_nodes = True
    nodes = mat.node_tree.nodes
    nodes.clear()
    shader = nodes.new(node_type)
    for key, value in inputs.items():
        shader.inputs[key].default_value = value
    out = nodes.new("ShaderNodeOutputMaterial")
    mat.node_tree.links.new(shader.outputs[output], out.inputs["Surface"])
    return mat


def black_material():
    """Opaque and black: it occludes and casts shadows but sends no light."""
    return _one_node_material("edgeflux black", "ShaderNodeEmission",
                              {"Color": (0.0, 0.0, 0.0, 1.0), "Strength": 0.0}, "Emission")


DEFAULT_SURFACE_NAME = "edgeflux default surface"


def default_surface_material():
    """Cycles' default surface as a material: a Diffuse BSDF of grey 0.8,
    roughness 0. Cycles shades a face in an empty material slot (or of a
    mesh with none) with it, which is how Blender's glTF importer leaves a
    primitive without a material."""
    mat = bpy.data.materials.get(DEFAULT_SURFACE_NAME)
    if mat is not None:
        return mat
    return _one_node_material(DEFAULT_SURFACE_NAME, "ShaderNodeBsdfDiffuse",
                              {"Color": (0.8, 0.8, 0.8, 1.0), "Roughness": 0.0}, "BSDF")


def fill_empty_slots(obj):
    """Put Cycles' default surface where the mesh has no material (no slot,
    or an empty one): the same shading, but a material the fillets can copy
    and the edge layer can make specular-only. Returns how many were filled."""
    mesh = obj.data
    if len(mesh.materials) == 0:
        mesh.materials.append(default_surface_material())
        return 1
    filled = 0
    for i, m in enumerate(mesh.materials):
        if m is None:
            mesh.materials[i] = default_surface_material()
            filled += 1
    return filled


def principled(mat):
    if mat is None or not mat.use_nodes:
        return None
    for node in mat.node_tree.nodes:
        if node.type == "BSDF_PRINCIPLED":
            return node
    return None


def specular_only(mat):
    """The material's specular lobe alone: for a dielectric the same
    material with a black base colour (its diffuse goes, its F0 = 0.04 lobe
    stays); a metal is kept as it is, since its base colour is its F0.
    Cycles' default surface, a Diffuse BSDF, has no specular lobe: black."""
    if mat.name.startswith(DEFAULT_SURFACE_NAME):
        return black_material()
    copy = mat.copy()
    copy.name = f"{mat.name} (specular only)"
    node = principled(copy)
    if node is None:
        return copy
    metallic = node.inputs["Metallic"]
    if metallic.is_linked or 0.0 < metallic.default_value < 1.0:
        _split_metallic(copy.node_tree, node)
    elif metallic.default_value < 1.0:
        _black_base(copy.node_tree, node)
    return copy


def _black_base(tree, node):
    base = node.inputs["Base Color"]
    for link in list(base.links):
        tree.links.remove(link)
    base.default_value = (0.0, 0.0, 0.0, 1.0)


def _split_metallic(tree, node):
    """A metallic weight m that is textured or between 0 and 1: Cycles'
    Principled BSDF is m times the metal lobe (its F0 the base colour) plus
    1 − m times the dielectric layer (the F0 = 0.04 lobe over the diffuse),
    so the specular part alone is a Mix Shader by m of the metal node and a
    dielectric copy with a black base colour. Blackening the one node's base
    colour would blacken the metal's F0 too."""
    dielectric = tree.nodes.new("ShaderNodeBsdfPrincipled")
    for prop in ("distribution", "subsurface_method"):
        setattr(dielectric, prop, getattr(node, prop))
    for i, socket in enumerate(node.inputs):
        target = dielectric.inputs[i]
        if socket.is_linked:
            tree.links.new(socket.links[0].from_socket, target)
        elif hasattr(socket, "default_value"):
            target.default_value = socket.default_value
    metallic = node.inputs["Metallic"]
    mix = tree.nodes.new("ShaderNodeMixShader")
    if metallic.is_linked:
        tree.links.new(metallic.links[0].from_socket, mix.inputs["Fac"])
        tree.links.remove(metallic.links[0])
    else:
        mix.inputs["Fac"].default_value = metallic.default_value
    metallic.default_value = 1.0
    dielectric.inputs["Metallic"].default_value = 0.0
    for link in list(dielectric.inputs["Metallic"].links):
        tree.links.remove(link)
    _black_base(tree, dielectric)
    outgoing = [link.to_socket for link in node.outputs["BSDF"].links]
    for link in list(node.outputs["BSDF"].links):
        tree.links.remove(link)
    tree.links.new(dielectric.outputs["BSDF"], mix.inputs[1])
    tree.links.new(node.outputs["BSDF"], mix.inputs[2])
    for to_socket in outgoing:
        tree.links.new(mix.outputs["Shader"], to_socket)


def add_fillet_slot(obj):
    """Append a material slot for the fillet faces; returns its index."""
    mesh = obj.data
    for i, m in enumerate(mesh.materials):
        if m is not None and m.name.startswith(FILLET_SLOT_NAME):
            return i
    first = mesh.materials[0] if len(mesh.materials) else None
    mat = first.copy() if first is not None else bpy.data.materials.new(FILLET_SLOT_NAME)
    mat.name = FILLET_SLOT_NAME
    mesh.materials.append(mat)
    return len(mesh.materials) - 1


def set_layer_materials(obj, originals, fillet_index, layer):
    """Materials for one reference layer: 'full' keeps every face in its
    material (fillets in the first one's); 'edge' makes the original faces
    black and gives the fillets the specular lobe only."""
    mesh = obj.data
    base = originals[0] if originals else None
    for i in range(len(mesh.materials)):
        if i == fillet_index:
            if base is None:
                continue
            mesh.materials[i] = base if layer == "full" else specular_only(base)
        else:
            mesh.materials[i] = originals[i] if layer == "full" else black_material()
