"""edgeflux for Blender (4.2+ extension) and the Cycles reference harness.

As an extension it adds, in the 3D View's sidebar (N) under "edgeflux":
- Apply edgeflux fillets: round the annotated edges of a glTF imported with
  Blender's importer, with a Bevel modifier and per-edge bevel weights;
- Load edgeflux layers: an edgeflux EXR's face, edge and composite layers in
  the compositor, with an edge-gain control.

The harness (plugins/blender/reference.py) imports the same modules
(annotation, fillets, render); registration imports the UI only when
Blender asks for it.
"""


def register():
    from . import operators

    operators.register()


def unregister():
    from . import operators

    operators.unregister()
