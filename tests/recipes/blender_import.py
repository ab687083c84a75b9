# Imports a .glb in Blender headless and prints how many mesh objects it made
# (EXT_mesh_gpu_instancing becomes objects sharing a mesh in Blender 4; 3.x
# imports one copy per instanced node). Run by test_canyon.sh when a blender
# binary is on PATH:  blender -b --python tests/recipes/blender_import.py -- FILE.glb MIN_OBJECTS
import sys
import numpy
if not hasattr(numpy, "bool"):
    numpy.bool = bool  # Debian's numpy dropped the alias Blender 3.4's glTF importer uses
import bpy

path, want = sys.argv[sys.argv.index("--") + 1], int(sys.argv[sys.argv.index("--") + 2])
bpy.ops.wm.read_factory_settings(use_empty=True)
bpy.ops.import_scene.gltf(filepath=path)
meshes = [o for o in bpy.context.scene.objects if o.type == "MESH"]
print("strata: blender imported %d mesh objects from %s" % (len(meshes), path))
sys.exit(0 if len(meshes) >= want else 1)
