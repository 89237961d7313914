# Shoe rack organisation (paper Sec. IV-A, SO-Uni / SO-Bi). World frame: origin on the floor below the
# embodiment at reset, x forward, y left, z up. Shoes are boxes (MuJoCo half-sizes: half length along x,
# half width, half height); each entry is a pair (bodies <name>_left and <name>_right). The rack's levels
# are shelf-top heights (m); each layout has its own rack. Unimanual layouts are the right hand's (y range); the left mirrors them.
# Add a pair: append it to `shoes` and name it in a set.
align_distance: 0.015       # m: in line when the shoe's centre is this close to its line ...
align_yaw: 0.14             # rad: ... and it is this straight
push_distance: 0.03         # m: pushed when at most this far out of line
transfer_height: 0.08       # m: the hand is at the lower level when less than this above it
line_inset: 0.02            # m: a shoe in line has its toe this far behind the rack's front edge
out_range: [0.05, 0.08]     # m: a shoe to push sticks out of line this far
tap_out_range: [0.022, 0.035]  # m: a shoe only to tap sticks out this far
yaw_range: [0.18, 0.35]     # rad: an unaligned shoe is turned this much, either way

shoes:
  - {name: red_sneaker,   size: [0.08, 0.03, 0.028],  rgba: [0.85, 0.2, 0.2, 1], mass: 0.15, friction: 0.6}
  - {name: blue_runner,   size: [0.085, 0.032, 0.026], rgba: [0.2, 0.35, 0.85, 1], mass: 0.15, friction: 0.6}
  - {name: white_loafer,  size: [0.078, 0.029, 0.022], rgba: [0.92, 0.92, 0.9, 1], mass: 0.12, friction: 0.6}
  - {name: green_trainer, size: [0.082, 0.031, 0.03],  rgba: [0.25, 0.7, 0.3, 1], mass: 0.15, friction: 0.6}
  # out of distribution: a high boot (taller, shorter) in another colour, with a grained leather texture
  - {name: brown_boot,    size: [0.07, 0.034, 0.045], rgba: [0.45, 0.28, 0.12, 1], mass: 0.2, friction: 0.8,
                   texture: {kind: noise, rgb1: [0.45, 0.28, 0.12], rgb2: [0.25, 0.14, 0.05]}}

sets:
  robot: [red_sneaker, blue_runner]
  human: [red_sneaker, blue_runner, white_loafer, green_trainer]
  ood: [brown_boot]

scenes:
  human:  # the standing demonstrator's hands rest just in front of the rack, below the working level
    unimanual:
      rack: {front_x: 0.5, half_width: 0.3, depth: 0.28, levels: [0.75, 1.1, 1.4]}
      high: 1
      low: 0
      y: [-0.24, 0.04]  # leaves the hand room beside a shoe, inside the side panels
    bimanual:
      rack: {front_x: 0.5, half_width: 0.3, depth: 0.28, levels: [0.75, 1.1, 1.4]}
      level: 1
      y: [-0.23, 0.23]
  locoman:
    unimanual:  # a low rack in the three-legged robot's reach; it leans in and turns toward it to tap
      rack: {front_x: 0.55, center_y: -0.1, half_width: 0.24, depth: 0.22, levels: [0.1, 0.18, 0.3]}
      high: 1
      low: 0
      y: [-0.22, -0.04]     # the gripper reaches the high level only to the right of the body ...
      y_low: [-0.1, 0.05]   # ... the lower one further in (and its resting place is beside that)
    bimanual:  # kneeling: the shoes' toes just below the resting grippers, in their reach
      rack: {front_x: 0.44, half_width: 0.22, depth: 0.22, levels: [0.119, 0.219]}
      level: 1
      y: [-0.18, 0.18]
