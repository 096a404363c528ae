# Blender side of test_blender_interop.py: extract a matte from a Cryptomatte EXR with Blender's
# own CryptomatteV2 compositor node (source IMAGE) and write it as a float EXR.
#
#   blender --background --factory-startup --python cryptomatte_matte.py -- \
#       IN.exr LAYER MATTE_ID OUT_DIR WIDTH HEIGHT
#
# The matte goes to OUT_DIR/matte_0001.exr (File Output node, 32-bit float, RGB with the matte in every channel). Prints
# "IDMATTE_BLENDER_OK" at the end so the caller can tell a finished run from a crash.
import os
import sys

import bpy

argv = sys.argv[sys.argv.index("--") + 1:]
exr, layer, matte_id, out_dir, width, height = argv[0], argv[1], argv[2], argv[3], int(argv[4]), int(argv[5])

scene = bpy.context.scene
# Nothing 3D to render: the compositor is the whole job. Cycles on the CPU works headless
# (Eevee and Workbench need a GPU context); one sample of an empty scene costs nothing.
for obj in list(scene.objects):
    if obj.type != "CAMERA":
        bpy.data.objects.remove(obj, do_unlink=True)
scene.render.engine = "CYCLES"
scene.cycles.samples = 1
scene.cycles.device = "CPU"
scene.render.resolution_x = width
scene.render.resolution_y = height
scene.render.resolution_percentage = 100
scene.render.use_compositing = True
scene.frame_current = 1

scene.use_nodes = True
tree = scene.node_tree
for node in list(tree.nodes):
    tree.nodes.remove(node)

image = bpy.data.images.load(exr)
crypto = tree.nodes.new("CompositorNodeCryptomatteV2")
crypto.source = "IMAGE"
crypto.image = image
# The RNA enum's static items are placeholders; the real ones come from the image's metadata
# when assigning. Blender 3.4 lists only layers with an inline `manifest` (it ignores
# `manif_file`), so a sidecar-only layer is refused here.
try:
    crypto.layer_name = layer
except TypeError as e:
    raise SystemExit(f"Blender does not offer layer {layer!r} in {exr}: {e}")
crypto.matte_id = matte_id

source = tree.nodes.new("CompositorNodeImage")
source.image = image
tree.links.new(source.outputs[0], crypto.inputs["Image"])

out = tree.nodes.new("CompositorNodeOutputFile")
out.base_path = out_dir
out.format.file_format = "OPEN_EXR"
out.format.color_depth = "32"
out.format.color_mode = "RGB"
out.format.exr_codec = "ZIP"
out.file_slots[0].path = "matte_"
tree.links.new(crypto.outputs["Matte"], out.inputs[0])

composite = tree.nodes.new("CompositorNodeComposite")
tree.links.new(crypto.outputs["Matte"], composite.inputs[0])

bpy.ops.render.render(write_still=False)
path = os.path.join(out_dir, "matte_0001.exr")
if not os.path.exists(path):
    raise SystemExit(f"Blender wrote no matte at {path}")
print("IDMATTE_BLENDER_OK", path)
