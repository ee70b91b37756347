"""The built-in scenes, written in the scene file format (see docs/scenes.md).

One per figure of the paper that shows a rendering, plus ``bench-torus``,
the frame of the speed benchmark (the llvmpipe peer's torus, light set and
sphere-cap map). They go through the same loader as files, so every one of
them is also an example of the format.
"""

BUILTIN_SCENES = {
    # Figure 4: torus with a sphere-cap bump map, white light from the right, purple from the left.
    "torus-spheres": """
[scene]
ambient = [0.1, 0.1, 0.1]

[camera]
position = [0.0, -4.2, 2.6]
fov = 38

[[light]]
type = "distant"
direction = [1.0, -0.4, 0.5]
color = [0.9, 0.9, 0.9]

[[light]]
type = "distant"
direction = [-1.0, -0.4, 0.5]
color = [0.6, 0.2, 0.7]

[[object]]
mesh = "torus"
segments = [96, 48]
[object.material]
diffuse = [0.7, 0.7, 0.7]
specular = [0.6, 0.6, 0.6]
shininess = 32
[object.bump]
pattern = "sphere-caps"
repeat = [8, 4]
radius = 0.45
""",
    # Figure 6: brick bump map; only the white light reacts to it, the red and green
    # spot lights come from the Gouraud colour.
    "sphere-bricks": """
[scene]
ambient = [0.08, 0.08, 0.08]

[camera]
position = [0.0, -4.5, 1.0]
fov = 34

[[light]]
type = "distant"
direction = [0.3, -1.0, 0.8]
color = [0.85, 0.85, 0.85]

[[light]]
type = "spot"
position = [-2.5, -3.0, 2.0]
direction = [2.2, 2.5, -1.7]
color = [1.0, 0.15, 0.1]
cutoff = 18
exponent = 4

[[light]]
type = "spot"
position = [2.5, -3.0, -1.0]
direction = [-2.2, 2.5, 0.7]
color = [0.1, 1.0, 0.15]
cutoff = 18
exponent = 4

[[object]]
mesh = "sphere"
segments = [64, 32]
[object.material]
diffuse = [0.75, 0.6, 0.5]
specular = [0.3, 0.3, 0.3]
shininess = 16
[object.bump]
pattern = "bricks"
repeat = [8, 4]
""",
    # Figure 8 (and 5B): a 12-sided cylinder that looks smooth, its own surface
    # normals baked into a small bump map repeated once per facet.
    "cylinder-smooth": """
[scene]
ambient = [0.1, 0.1, 0.1]

[camera]
position = [0.0, -6.0, 0.0]
fov = 30

[[light]]
type = "distant"
direction = [0.6, -1.0, 0.3]
color = [0.9, 0.9, 0.9]

[[object]]
mesh = "cylinder"
segments = [12, 1]
[object.material]
diffuse = [0.3, 0.5, 0.8]
specular = [0.7, 0.7, 0.7]
shininess = 40
[object.bump]
pattern = "cylinder"
angle_deg = 30
size = [64, 1]
repeat = [12, 1]
""",
    # Figure 9: the teapot with a "mexican hat" bump map on every patch.
    "teapot-mexican-hat": """
[scene]
ambient = [0.1, 0.1, 0.1]

[camera]
position = [3.0, -8.0, 5.0]
target = [0.2, 0.0, 1.4]
fov = 34

[[light]]
type = "distant"
direction = [0.5, -1.0, 1.0]
color = [0.9, 0.9, 0.9]

[[light]]
type = "distant"
direction = [-1.0, -0.3, 0.3]
color = [0.3, 0.3, 0.5]

[[object]]
mesh = "teapot"
density = 8
[object.material]
diffuse = [0.8, 0.5, 0.3]
specular = [0.8, 0.8, 0.8]
shininess = 48
[object.bump]
pattern = "mexican-hat"
repeat = [2, 2]
depth = 0.04
""",
    # Figure 7: constant (unperturbed) bump normals on a curved surface shade each
    # triangle flat; the engine's skip_unperturbed option removes the artifact.
    "flat-artifact": """
[scene]
ambient = [0.1, 0.1, 0.1]

[camera]
position = [0.0, -4.0, 0.0]
fov = 36

[[light]]
type = "distant"
direction = [0.5, -1.0, 0.7]
color = [0.9, 0.9, 0.9]

[[light]]
type = "distant"
direction = [1.0, 0.0, 0.0]
color = [0.5, 0.5, 0.5]
bump = false

[[object]]
mesh = "sphere"
segments = [24, 12]
[object.material]
diffuse = [0.8, 0.3, 0.3]
specular = [0.6, 0.6, 0.6]
shininess = 20
[object.bump]
pattern = "flat"
""",
    # Figures 2 and 3: a black-and-white checker texture with bumps; with the
    # paper's diffuse-texture-specular order highlights survive on black texels,
    # with the classic texture-blend order (configuration) they vanish.
    "checker-highlights": """
[scene]
ambient = [0.1, 0.1, 0.1]

[camera]
position = [0.0, -4.0, 1.5]
fov = 34

[[light]]
type = "distant"
direction = [0.4, -1.0, 0.8]
color = [0.8, 0.8, 0.8]

[[object]]
mesh = "sphere"
segments = [48, 24]
[object.material]
diffuse = [0.9, 0.9, 0.9]
specular = [0.8, 0.8, 0.8]
shininess = 24
texture = "checker"
checks = 4
texture_repeat = [4, 2]
[object.bump]
pattern = "sphere-caps"
repeat = [8, 4]
caps = 2
radius = 0.45
""",
    # The benchmark frame: the llvmpipe peer's 40,000-triangle torus, sphere-cap map,
    # four distant lights of colour 0.4, shininess 32, seen along -z, orthographic.
    "bench-torus": """
[scene]
ambient = [0.05, 0.05, 0.05]

[camera]
projection = "orthographic"
position = [0.0, 0.0, 5.0]
up = [0.0, 1.0, 0.0]
height = 3.3333333333333335
near = 1.0
far = 10.0

[[light]]
type = "distant"
direction = [1.0, 0.0, 1.0]
color = [0.4, 0.4, 0.4]

[[light]]
type = "distant"
direction = [-1.0, 0.2, 1.0]
color = [0.4, 0.4, 0.4]

[[light]]
type = "distant"
direction = [0.0, 1.0, 1.0]
color = [0.4, 0.4, 0.4]

[[light]]
type = "distant"
direction = [0.3, -1.0, 0.8]
color = [0.4, 0.4, 0.4]

[[object]]
mesh = "torus"
major = 1.0
minor = 0.4
segments = [200, 100]
[object.material]
diffuse = [1.0, 1.0, 1.0]
ambient = [1.0, 1.0, 1.0]
specular = [1.0, 1.0, 1.0]
shininess = 32
[object.bump]
pattern = "sphere-caps"
size = [256, 256]
repeat = [8, 4]
caps = 4
radius = 0.5
""",
}
