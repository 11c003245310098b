# SPDX-License-Identifier: GPL-3.0-or-later
"""Scenes for the tests: seeded random ones, many objects of every kind the depsgraph draws; and
the small fixed one the arcball's tests drag in (a camera and a monkey), with a snapshot of an
object's transform to compare before and after."""

import math

import bpy
import numpy as np

PRIMITIVES = [
    ("cube", lambda: bpy.ops.mesh.primitive_cube_add(size=1.5)),
    ("uv_sphere", lambda: bpy.ops.mesh.primitive_uv_sphere_add(segments=16, ring_count=8, radius=0.8)),
    ("ico_sphere", lambda: bpy.ops.mesh.primitive_ico_sphere_add(subdivisions=2, radius=0.9)),
    ("cylinder_ngon", lambda: bpy.ops.mesh.primitive_cylinder_add(vertices=12, radius=0.6, depth=1.5,
                                                                  end_fill_type="NGON")),
    ("cone", lambda: bpy.ops.mesh.primitive_cone_add(vertices=9, radius1=0.8, depth=1.4)),
    ("torus", lambda: bpy.ops.mesh.primitive_torus_add(major_segments=16, minor_segments=6,
                                                       major_radius=0.8, minor_radius=0.25)),
    ("monkey", lambda: bpy.ops.mesh.primitive_monkey_add(size=1.2)),
    ("grid", lambda: bpy.ops.mesh.primitive_grid_add(x_subdivisions=4, y_subdivisions=3, size=1.6)),
]

SCENE_SIZE = 16.0  # objects lie within about ±7 of the origin; rays start within ±20


def random_transform(obj, rng):
    obj.location = rng.uniform(-6, 6, 3)
    obj.rotation_euler = rng.uniform(-math.pi, math.pi, 3)
    scale = rng.uniform(0.5, 1.6, 3)
    if rng.random() < 0.3:
        scale[rng.integers(3)] *= -1  # mirrored
    obj.scale = scale


def add_primitive(kind, rng, name):
    dict(PRIMITIVES)[kind]()
    obj = bpy.context.object
    obj.name = name
    random_transform(obj, rng)
    return obj


def build_random_scene(rng, count=24):
    """An empty scene filled with ``count`` seeded random objects, plus:
    subdivision and array modifiers, parents, n-gons, a curve, a text, a surface, two collection
    instances of a collection the view layer excludes, and hidden, disabled and unselectable
    objects.  Returns a dict of the special objects by role."""
    bpy.ops.wm.read_homefile(use_empty=True)  # keeps the add-on enabled
    scene = bpy.context.scene
    kinds = [k for k, _ in PRIMITIVES]
    objs = []
    for i in range(count):
        objs.append(add_primitive(kinds[i % len(kinds)], rng, f"obj{i:02d}_{kinds[i % len(kinds)]}"))
    roles = {}
    # modifiers
    for obj in objs[1:count:5]:
        mod = obj.modifiers.new("Subdivision", "SUBSURF")
        mod.levels = 1
    for obj in objs[2:count:7]:
        mod = obj.modifiers.new("Array", "ARRAY")
        mod.count = 3
        mod.relative_offset_displace = (1.3, 0.2, 0.0)
    # parents: a chain of three, keeping their world transforms
    for child, parent in ((objs[3], objs[4]), (objs[4], objs[5])):
        child.parent = parent
        child.matrix_parent_inverse = parent.matrix_world.inverted()
    objs[5].location.z += 0.5  # moves its children too
    roles["parented"] = objs[3]
    # a constraint: the world matrix is not the object's own transform
    con = objs[6].constraints.new("COPY_ROTATION")
    con.target = objs[7]
    con.mix_mode = "ADD"
    roles["constrained"] = objs[6]
    # a zero scale: a non-invertible world matrix, never hit, never a crash
    roles["zero_scale"] = add_primitive("cube", rng, "zero_scale_cube")
    roles["zero_scale"].scale = (1.0, 0.0, 1.0)
    # curve, text and surface objects that evaluate to meshes
    curve = bpy.data.curves.new("curve", "CURVE")
    curve.dimensions = "3D"
    curve.bevel_depth = 0.2
    spline = curve.splines.new("BEZIER")
    spline.bezier_points.add(2)
    for p, co in zip(spline.bezier_points, [(-1, 0, 0), (0, 1, 0.5), (1, 0, 0)], strict=True):
        p.co = co
        p.handle_left_type = p.handle_right_type = "AUTO"
    roles["curve"] = bpy.data.objects.new("curve", curve)
    text = bpy.data.curves.new("text", "FONT")
    text.body = "Pick"
    text.extrude = 0.1
    roles["text"] = bpy.data.objects.new("text", text)
    bpy.ops.surface.primitive_nurbs_surface_sphere_add(radius=0.7)
    roles["surface"] = bpy.context.object
    roles["surface"].name = "surface"
    for key in ("curve", "text"):
        scene.collection.objects.link(roles[key])
    for key in ("curve", "text", "surface"):
        random_transform(roles[key], rng)
    # a collection of two objects the view layer excludes, instanced twice
    src = bpy.data.collections.new("InstanceSource")
    scene.collection.children.link(src)
    for i, kind in enumerate(("monkey", "cube")):
        obj = add_primitive(kind, rng, f"inst_src_{kind}")
        obj.location = (i * 1.2, 0, 0)
        for c in obj.users_collection:
            c.objects.unlink(obj)
        src.objects.link(obj)
    bpy.context.view_layer.layer_collection.children[src.name].exclude = True
    for i in range(2):
        empty = bpy.data.objects.new(f"instancer{i}", None)
        empty.instance_type = "COLLECTION"
        empty.instance_collection = src
        scene.collection.objects.link(empty)
        random_transform(empty, rng)
        roles[f"instancer{i}"] = empty
    # vertex instancing: a child instanced on each vertex of its parent
    verts = bpy.data.meshes.new("vert_instancer")
    verts.from_pydata([(0, 0, 0), (1.5, 0, 0), (0, 1.5, 0.5)], [], [])
    roles["vert_instancer"] = parent = bpy.data.objects.new("vert_instancer", verts)
    scene.collection.objects.link(parent)
    random_transform(parent, rng)
    parent.instance_type = "VERTS"
    child = add_primitive("cone", rng, "vert_instanced_cone")
    child.location, child.rotation_euler, child.scale = (0, 0, 0), (0.2, 0.1, 0), (0.5, 0.5, 0.5)
    child.parent = parent
    roles["vert_instanced"] = child
    # geometry nodes instancing: a cube on each point of a grid
    roles["gn_instancer"] = add_geometry_nodes_instancer(rng)
    # not pickable
    roles["hidden"] = add_primitive("cube", rng, "hidden_cube")
    roles["hidden"].hide_set(True)
    roles["disabled"] = add_primitive("uv_sphere", rng, "disabled_sphere")
    roles["disabled"].hide_viewport = True
    roles["unselectable"] = add_primitive("ico_sphere", rng, "unselectable_ico")
    roles["unselectable"].hide_select = True
    bpy.context.view_layer.update()
    return roles


def add_geometry_nodes_instancer(rng):
    """A grid whose Geometry Nodes modifier puts a small cube on each of its points."""
    bpy.ops.mesh.primitive_grid_add(x_subdivisions=3, y_subdivisions=3, size=2.5)
    obj = bpy.context.object
    obj.name = "gn_instancer"
    random_transform(obj, rng)
    tree = bpy.data.node_groups.new("InstanceCubes", "GeometryNodeTree")
    tree.interface.new_socket("Geometry", in_out="INPUT", socket_type="NodeSocketGeometry")
    tree.interface.new_socket("Geometry", in_out="OUTPUT", socket_type="NodeSocketGeometry")
    group_in, group_out = tree.nodes.new("NodeGroupInput"), tree.nodes.new("NodeGroupOutput")
    on_points = tree.nodes.new("GeometryNodeInstanceOnPoints")
    cube = tree.nodes.new("GeometryNodeMeshCube")
    cube.inputs["Size"].default_value = (0.5, 0.5, 0.5)
    tree.links.new(group_in.outputs[0], on_points.inputs["Points"])
    tree.links.new(cube.outputs["Mesh"], on_points.inputs["Instance"])
    tree.links.new(on_points.outputs["Instances"], group_out.inputs[0])
    obj.modifiers.new("Instances", "NODES").node_group = tree
    return obj


def random_rays(rng, n):
    """n seeded rays: from a shell around the scene toward a point inside it, and a quarter
    from inside the scene in any direction."""
    origins = rng.normal(size=(n, 3))
    origins *= (rng.uniform(12, 20, n) / np.linalg.norm(origins, axis=1))[:, None]
    inside = rng.random(n) < 0.25
    origins[inside] = rng.uniform(-6, 6, (inside.sum(), 3))
    targets = rng.uniform(-6.5, 6.5, (n, 3))
    dirs = targets - origins
    dirs[inside] = rng.normal(size=(inside.sum(), 3))
    return origins, dirs / np.linalg.norm(dirs, axis=1)[:, None]


def camera_view(pb, scene, width, height, render_size=False):
    """A camera at (2, −9, 4) turned (1.15, 0, 0.25), made the scene's camera: its View of a
    width × height image.  With ``render_size`` the scene renders at that size too."""
    cam = bpy.data.objects.new("Camera", bpy.data.cameras.new("Camera"))
    scene.collection.objects.link(cam)
    cam.location, cam.rotation_euler = (2.0, -9.0, 4.0), (1.15, 0.0, 0.25)
    scene.camera = cam
    if render_size:
        scene.render.resolution_x, scene.render.resolution_y = width, height
        scene.render.resolution_percentage = 100
    bpy.context.view_layer.update()
    return pb.addon.blender.views.view_from_camera(scene, cam, width, height)


def make_object(name="Obj", mode="XYZ", scale=(1, 1, 1), rotation=(0.3, -0.5, 1.1)):
    """A monkey at (0.4, 0.2, −0.3) turned by the Euler angles ``rotation``, then switched to the
    rotation mode ``mode`` (the same turn in that mode's channels), scaled by ``scale``."""
    bpy.ops.mesh.primitive_monkey_add(location=(0.4, 0.2, -0.3))
    obj = bpy.context.object
    obj.name = name
    obj.scale = scale
    obj.rotation_mode = "XYZ"
    obj.rotation_euler = rotation
    obj.rotation_mode = mode
    bpy.context.view_layer.update()
    return obj


def snapshot(obj):
    """An object's transform as plain tuples, to compare exactly: its rotation mode and every
    rotation channel, its world matrix, location and scale."""
    bpy.context.view_layer.update()
    return (obj.rotation_mode, tuple(obj.rotation_euler), tuple(obj.rotation_quaternion),
            tuple(obj.rotation_axis_angle), tuple(tuple(r) for r in obj.matrix_world),
            tuple(obj.location), tuple(obj.scale))


def map_pixels_are_single_rays(pb, items, view, pick_map, pixels, mode="exact"):
    """Each (row, column) of ``pixels``: the pick map's object, polygon and depth (``pick_map``,
    as ``batch.pick_map`` returns them) are what ``picking.pick`` answers that pixel centre's ray
    in ``mode``, exactly (asserted).  Returns how many of them hit."""
    obj, poly, depth, picked = pick_map
    hits = 0
    for row, col in pixels:
        o, d = pb.addon.rays.screen_ray(col + 0.5, row + 0.5, view)
        hit, _ = pb.addon.picking.pick(items, o, d, mode)
        if hit is None:
            assert obj[row, col] == -1 and poly[row, col] == -1 and depth[row, col] == np.inf, (row, col)
            continue
        hits += 1
        assert picked[obj[row, col]] is hit.item, (row, col)
        polygon = -1 if hit.polygon is None else hit.polygon  # (the volume modes have none)
        assert poly[row, col] == polygon and depth[row, col] == hit.distance, (row, col)
    return hits


def awkward_numbers(rng, shape):
    """Numbers of every size and kind a step may meet: ordinary, huge, tiny, subnormal, zero of
    both signs, infinite, NaN, and whole numbers (rays starting on a plane, parallel to one)."""
    kinds = [rng.normal(size=shape), rng.normal(size=shape) * 1e300, rng.normal(size=shape) * 1e-300,
             rng.normal(size=shape) * 5e-324, np.zeros(shape), -np.zeros(shape), np.full(shape, np.inf),
             np.full(shape, -np.inf), np.full(shape, np.nan), rng.integers(-2, 3, shape).astype(float),
             rng.normal(size=shape) * 1e150]
    pick = rng.choice(len(kinds), size=shape, p=[0.4] + [0.06] * 10)
    return np.choose(pick, kinds)
