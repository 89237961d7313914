# Scooping (paper Sec. IV-A, Scoop-Uni). World frame: origin on the floor below the embodiment at reset,
# x forward, y left, z up; sizes are MuJoCo half-sizes. A shovel is a compound object (`parts`, poses in
# its body frame, x toward the blade's tip): its FIRST part is the blade (a flat box; the scoop test looks
# at its top face), then low side lips, a back plate and, LAST, the handle, a bar on top of the plate over
# the blade's back half (so the shovel rests on its blade, and the handle passes over a box's wall while the
# blade is on its floor). Its `shape`/`size` is the envelope box used for placement (half length and width
# about the blade's centre, half height = the blade's, so that the body rests with the blade on the
# surface). Litter clumps are small round primitives (a blade slid under them lifts them). The layout is the right hand's; the left mirrors it. Add a shovel or a clump: append it
# to `shovels` / `litter` and name it in a set.
lift: 0.02            # m above its rest height: the shovel (grasp) or the clump (scoop) is lifted
grasp_distance: 0.11  # m: the shovel is held when its centre is at most this far from the grasp point
tilt_angle: 0.6       # rad: tilted to dump, with the blade's centre over the bin
flat_tilt: 0.2        # rad: put back flat ...
rest_tolerance: 0.01  # ... within this of its rest height (m), in its rest area
yaw_range: 0.3        # rad: the shovel rests at the scene's shovel_yaw +- this

shovel_parts:  # shared geometry (YAML anchors), the blade centred on the body: blade, side lips, back plate, handle
  standard: &standard_shovel
    - {shape: box, size: [0.04, 0.03, 0.0008], pos: [0.0, 0.0, 0.0]}
    - {shape: box, size: [0.04, 0.0015, 0.003], pos: [0.0, 0.0285, 0.0022]}
    - {shape: box, size: [0.04, 0.0015, 0.003], pos: [0.0, -0.0285, 0.0022]}
    - {shape: box, size: [0.0015, 0.03, 0.026], pos: [-0.0385, 0.0, 0.0252]}
    - {shape: box, size: [0.04, 0.014, 0.008], pos: [-0.0250, 0.0, 0.05], rgba: [0.25, 0.2, 0.15, 1]}
  long: &long_shovel
    - {shape: box, size: [0.045, 0.03, 0.0008], pos: [0.0, 0.0, 0.0]}
    - {shape: box, size: [0.045, 0.0015, 0.003], pos: [0.0, 0.0285, 0.0022]}
    - {shape: box, size: [0.045, 0.0015, 0.003], pos: [0.0, -0.0285, 0.0022]}
    - {shape: box, size: [0.0015, 0.03, 0.026], pos: [-0.0435, 0.0, 0.0252]}
    - {shape: box, size: [0.04, 0.014, 0.008], pos: [-0.0300, 0.0, 0.05], rgba: [0.25, 0.2, 0.15, 1]}
  wide: &wide_shovel
    - {shape: box, size: [0.035, 0.04, 0.0008], pos: [0.0, 0.0, 0.0]}
    - {shape: box, size: [0.035, 0.0015, 0.003], pos: [0.0, 0.0385, 0.0022]}
    - {shape: box, size: [0.035, 0.0015, 0.003], pos: [0.0, -0.0385, 0.0022]}
    - {shape: box, size: [0.0015, 0.04, 0.026], pos: [-0.0335, 0.0, 0.0252]}
    - {shape: box, size: [0.04, 0.014, 0.008], pos: [-0.0200, 0.0, 0.05], rgba: [0.1, 0.1, 0.1, 1]}
  robot: &robot_shovel  # the standard shovel with its back plate below the handle: the gripper slides in from behind
    - {shape: box, size: [0.04, 0.03, 0.0008], pos: [0.0, 0.0, 0.0]}
    - {shape: box, size: [0.04, 0.0015, 0.003], pos: [0.0, 0.0285, 0.0022]}
    - {shape: box, size: [0.04, 0.0015, 0.003], pos: [0.0, -0.0285, 0.0022]}
    - {shape: box, size: [0.0015, 0.03, 0.0205], pos: [-0.0385, 0.0, 0.0205]}
    - {shape: box, size: [0.04, 0.014, 0.008], pos: [-0.0250, 0.0, 0.05], rgba: [0.1, 0.45, 0.2, 1]}

shovels:  # envelope half length: from the blade's centre to the handle's back end
  - {name: green_shovel, shape: box, size: [0.065, 0.03, 0.0008], rgba: [0.2, 0.65, 0.3, 1],  mass: 0.06, friction: 0.5, parts: *standard_shovel}
  - {name: blue_shovel,  shape: box, size: [0.07, 0.03, 0.0008], rgba: [0.2, 0.35, 0.85, 1],  mass: 0.065, friction: 0.5, parts: *long_shovel}
  - {name: red_shovel,   shape: box, size: [0.065, 0.03, 0.0008], rgba: [0.85, 0.2, 0.2, 1],  mass: 0.05, friction: 0.5, parts: *standard_shovel}
  - {name: robot_shovel, shape: box, size: [0.065, 0.03, 0.0008], rgba: [0.2, 0.65, 0.3, 1],  mass: 0.06, friction: 0.5, parts: *robot_shovel}
  # out of distribution: a wide, short scoop in black
  - {name: wide_scoop,   shape: box, size: [0.06, 0.04, 0.0008], rgba: [0.1, 0.1, 0.12, 1],  mass: 0.07, friction: 0.5, parts: *wide_shovel}

litter:
  - {name: grey_clump,   shape: sphere, size: [0.011],  rgba: [0.6, 0.6, 0.58, 1], mass: 0.01, friction: 0.5}
  - {name: beige_clump,  shape: sphere, size: [0.012],  rgba: [0.85, 0.78, 0.6, 1], mass: 0.01, friction: 0.5}
  - {name: white_clump,  shape: sphere, size: [0.01],   rgba: [0.95, 0.95, 0.92, 1], mass: 0.008, friction: 0.5}
  - {name: tan_clump,    shape: sphere, size: [0.0115], rgba: [0.75, 0.6, 0.4, 1], mass: 0.01, friction: 0.5}
  # out of distribution: a dark capsule pellet
  - {name: dark_pellet,  shape: capsule, size: [0.009, 0.006], rgba: [0.25, 0.15, 0.1, 1], mass: 0.01}

sets:
  robot: {shovels: [robot_shovel], litter: [grey_clump, beige_clump]}
  human: {shovels: [green_shovel, blue_shovel, red_shovel, robot_shovel], litter: [grey_clump, beige_clump, white_clump, tan_clump]}
  ood: {shovels: [wide_scoop], litter: [dark_pellet]}

scenes:
  human:  # standing at a table (top at 0.75 m): shovel by the right hand, litter box ahead, bin to the right
    fixtures:
      - {name: table, shape: box, size: [0.3, 0.5, 0.375], pos: [0.6, 0.0, 0.375], rgba: [0.55, 0.4, 0.3, 1]}
    litter_box: {center: [0.6, 0.04], half: [0.13, 0.11], z: 0.756, height: 0.05, friction: 0.4}  # smooth plastic
    litter_area: {center: [0.636, 0.04], half: [0.033, 0.075]}  # the clump's centre: room behind it for the blade
    bin: {center: [0.52, -0.38], half: [0.07, 0.07], z: 0.756, height: 0.08}
    shovel_area: {center: [0.43, -0.2], half: [0.12, 0.08], z: 0.75}
    shovel_yaw: 0.0
  locoman:  # litter box ahead of the right gripper on a low stand, the shovel on a stand beside it, the bin on the left
    fixtures:
      - {name: box_stand, shape: box, size: [0.086, 0.062, 0.032], pos: [0.59, -0.11, 0.032], rgba: [0.35, 0.55, 0.75, 1]}
      - {name: shovel_stand, shape: box, size: [0.08, 0.055, 0.0425], pos: [0.52, -0.25, 0.0425], rgba: [0.35, 0.55, 0.75, 1]}
    litter_box: {center: [0.59, -0.11], half: [0.07, 0.05], z: 0.07, height: 0.035, friction: 0.4}
    litter_area: {center: [0.633, -0.11], half: [0.022, 0.028]}  # room behind the clump for the blade, and beside it
    bin: {center: [0.52, 0.0], half: [0.045, 0.045], z: 0.006, height: 0.06}
    shovel_area: {center: [0.52, -0.25], half: [0.08, 0.055], z: 0.085}
    shovel_yaw: 0.0
