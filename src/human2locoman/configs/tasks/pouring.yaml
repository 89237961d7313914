# Pouring (paper Sec. IV-A, Pour-Bi). World frame: origin on the floor below the embodiment at reset,
# x forward, y left, z up. Cups are hollow: `size` is the outer cylinder (MuJoCo radius + half height),
# `wall` the side's and `bottom` the base's thickness (m; defaults 0.003 and 0.004); the simulator builds
# them from a bottom disc and a ring of thin wall boxes. An optional `handle` (half length, half width, half
# height) is a box on the cup's back (-x, towards the embodiment) standing on its base. Balls are spheres
# (radius); an episode's ball is one of the set's that fits both cups (at most half the inner width across).
# Each scene has two areas, the right hand's cup first. Add a cup or a ball: append it to `cups` / `balls` and
# name it in a set.
lift: 0.04            # m above its resting height ...
grasp_distance: 0.08  # ... and at most this far from the hand's grasp point: picked up
upright_tilt: 0.25    # rad: placed when this upright ...
rest_tolerance: 0.01  # ... within this of its resting height (m), and let go

cups:
  - {name: red_cup,    size: [0.033, 0.042], rgba: [0.85, 0.2, 0.2, 1],   mass: 0.05}
  - {name: blue_cup,   size: [0.033, 0.042], rgba: [0.2, 0.35, 0.85, 1],  mass: 0.05}
  - {name: white_cup,  size: [0.035, 0.04],  rgba: [0.93, 0.93, 0.9, 1],  mass: 0.05}
  - {name: yellow_cup, size: [0.032, 0.045], rgba: [0.95, 0.85, 0.15, 1], mass: 0.05}
  - {name: green_cup,  size: [0.034, 0.042], rgba: [0.25, 0.7, 0.3, 1],   mass: 0.05}
  - {name: pink_cup,   size: [0.033, 0.04],  rgba: [0.95, 0.5, 0.7, 1],   mass: 0.05}
  # the robot's: low mugs with a low handle at the back. A mug's body is wider than the kneeling robot's jaws are
  # when their pads close parallel (3 cm apart), its handle just that wide: they close on the handle. Low, so that
  # standing under the resting grippers they clear them; the human holds the body above the handle
  - {name: red_mug,   size: [0.03, 0.019], bottom: 0.006, handle: [0.02, 0.0148, 0.006], mass: 0.04,
     rgba: [0.8, 0.15, 0.15, 1]}
  - {name: blue_mug,  size: [0.03, 0.019], bottom: 0.006, handle: [0.02, 0.0148, 0.006], mass: 0.04,
     rgba: [0.15, 0.3, 0.8, 1]}
  - {name: cream_mug, size: [0.03, 0.019], bottom: 0.006, handle: [0.02, 0.0148, 0.006], mass: 0.04,
     rgba: [0.95, 0.9, 0.75, 1]}
  # out of distribution: other shapes, colours and textures: a tall narrow glass (translucent, gradient),
  # a wide low mug (dark, speckled)
  - {name: tall_glass, size: [0.03, 0.055], rgba: [0.7, 0.9, 0.95, 0.6], mass: 0.06, wall: 0.0025,
     texture: {kind: gradient, rgb1: [0.75, 0.95, 1.0], rgb2: [0.35, 0.6, 0.8]}}
  - {name: wide_mug,   size: [0.04, 0.035], rgba: [0.12, 0.12, 0.14, 1], mass: 0.07, wall: 0.004, bottom: 0.006,
     texture: {kind: noise, rgb1: [0.12, 0.12, 0.14], rgb2: [0.7, 0.65, 0.55]}}

balls:
  - {name: orange_ball, size: [0.014], rgba: [1.0, 0.55, 0.1, 1],  mass: 0.0027, friction: 0.8}
  - {name: white_ball,  size: [0.014], rgba: [0.97, 0.97, 0.97, 1], mass: 0.0027, friction: 0.8}
  - {name: small_ball,  size: [0.013], rgba: [1.0, 0.6, 0.15, 1],  mass: 0.0025, friction: 0.8}  # fits a mug
  - {name: green_ball,  size: [0.012], rgba: [0.3, 0.9, 0.3, 1],  mass: 0.0035, friction: 0.8,
     texture: {kind: checker, rgb1: [0.3, 0.9, 0.3], rgb2: [0.95, 0.95, 0.95]}}

sets:
  robot: {cups: [red_mug, blue_mug, cream_mug], balls: [small_ball]}
  human:
    cups: [red_cup, blue_cup, white_cup, yellow_cup, green_cup, pink_cup, red_mug, blue_mug, cream_mug]
    balls: [orange_ball, white_ball, small_ball]
  ood: {cups: [tall_glass, wide_mug], balls: [green_ball]}

scenes:
  human:  # standing at a table (top at 0.75 m)
    fixtures:
      - {name: table, shape: box, size: [0.3, 0.5, 0.375], pos: [0.6, 0.0, 0.375], rgba: [0.55, 0.4, 0.3, 1]}
    areas: [{center: [0.47, -0.2], half: [0.07, 0.08], z: 0.75}, {center: [0.47, 0.2], half: [0.07, 0.08], z: 0.75}]
  locoman:  # kneeling: a table under the grippers; a mug stands at its back edge, its handle over the edge (the
    fixtures:   # jaws close on the handle from above, their lower part behind the edge)
      - {name: table, shape: box, size: [0.07, 0.32, 0.1255], pos: [0.544, 0.0, 0.1255], rgba: [0.55, 0.4, 0.3, 1]}
    areas:
      - {center: [0.499, -0.17], half: [0.003, 0.02], z: 0.251, centres: true}
      - {center: [0.499, 0.17], half: [0.003, 0.02], z: 0.251, centres: true}
