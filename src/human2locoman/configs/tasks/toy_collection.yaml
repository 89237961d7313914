# Toy collection (paper Sec. IV-A, TC-Uni / TC-Bi). World frame: origin on the floor below the embodiment
# at reset, x forward, y left, z up; sizes are MuJoCo half-sizes (box hx hy hz, sphere r, cylinder and
# capsule r + half length, standing upright). The unimanual layout is the right hand's; the left mirrors it.
# Fixtures: `scenes.<body>.fixtures` are in every layout, `scenes.<body>.<layout>.fixtures` in that one only.
# `yaw`: range of the toys' heading (rad), default [-pi/2, pi/2].
# Add a toy: append it to `toys` and name it in a set.
grasp_lift: 0.03      # m above its resting height ...
grasp_distance: 0.06  # ... and at most this far from the hand's grasp point: grasped

toys:
  - {name: red_cube,        shape: box,      size: [0.016, 0.016, 0.016], rgba: [0.85, 0.15, 0.15, 1]}
  - {name: blue_ball,       shape: sphere,   size: [0.018],               rgba: [0.15, 0.35, 0.9, 1]}
  - {name: green_cylinder,  shape: cylinder, size: [0.015, 0.02],         rgba: [0.2, 0.75, 0.25, 1]}
  - {name: yellow_brick,    shape: box,      size: [0.014, 0.024, 0.014], rgba: [0.95, 0.85, 0.1, 1]}
  - {name: orange_capsule,  shape: capsule,  size: [0.013, 0.01],         rgba: [0.95, 0.5, 0.1, 1]}
  - {name: purple_cube,     shape: box,      size: [0.015, 0.015, 0.015], rgba: [0.55, 0.2, 0.75, 1]}
  - {name: white_ball,      shape: sphere,   size: [0.016],               rgba: [0.95, 0.95, 0.95, 1]}
  - {name: teal_cylinder,   shape: cylinder, size: [0.014, 0.016],        rgba: [0.1, 0.65, 0.65, 1]}
  - {name: pink_brick,      shape: box,      size: [0.013, 0.02, 0.016],  rgba: [0.95, 0.45, 0.7, 1]}
  - {name: black_capsule,   shape: capsule,  size: [0.014, 0.008],        rgba: [0.1, 0.1, 0.1, 1]}
  - {name: lime_cube,       shape: box,      size: [0.018, 0.018, 0.018], rgba: [0.6, 0.9, 0.2, 1]}
  - {name: navy_ball,       shape: sphere,   size: [0.02],                rgba: [0.1, 0.15, 0.45, 1]}
  - {name: brown_cylinder,  shape: cylinder, size: [0.017, 0.018],        rgba: [0.5, 0.3, 0.15, 1]}
  - {name: grey_brick,      shape: box,      size: [0.012, 0.026, 0.012], rgba: [0.5, 0.5, 0.5, 1]}
  - {name: gold_capsule,    shape: capsule,  size: [0.012, 0.012],        rgba: [0.85, 0.7, 0.2, 1]}
  - {name: cyan_cube,       shape: box,      size: [0.014, 0.014, 0.014], rgba: [0.2, 0.85, 0.95, 1]}
  - {name: maroon_ball,     shape: sphere,   size: [0.017],               rgba: [0.5, 0.05, 0.1, 1]}
  - {name: olive_cylinder,  shape: cylinder, size: [0.016, 0.014],        rgba: [0.5, 0.5, 0.1, 1]}
  - {name: salmon_brick,    shape: box,      size: [0.015, 0.022, 0.013], rgba: [0.98, 0.55, 0.45, 1]}
  - {name: violet_capsule,  shape: capsule,  size: [0.015, 0.006],        rgba: [0.6, 0.4, 0.95, 1]}
  # out of distribution: other shapes (flat, tall, large), colours and textures
  - {name: flat_tile,       shape: box,      size: [0.022, 0.022, 0.008], rgba: [0.3, 0.9, 0.6, 1],
                     texture: {kind: checker, rgb1: [0.3, 0.9, 0.6], rgb2: [0.1, 0.3, 0.2]}}
  - {name: tall_post,       shape: cylinder, size: [0.011, 0.03],         rgba: [0.95, 0.2, 0.55, 1],
                     texture: {kind: gradient, rgb1: [0.95, 0.2, 0.55], rgb2: [0.3, 0.1, 0.6]}}
  - {name: big_ball,        shape: sphere,   size: [0.022],               rgba: [0.98, 0.98, 0.4, 1],
                     texture: {kind: noise, rgb1: [0.98, 0.98, 0.4], rgb2: [0.6, 0.3, 0.1]}}
  - {name: long_bar,        shape: box,      size: [0.011, 0.032, 0.011], rgba: [0.2, 0.2, 0.7, 0.85],
                     texture: {kind: checker, rgb1: [0.2, 0.2, 0.7], rgb2: [0.9, 0.9, 0.9]}}
  - {name: chunky_capsule,  shape: capsule,  size: [0.017, 0.005],        rgba: [0.4, 0.25, 0.05, 1],
                     texture: {kind: noise, rgb1: [0.4, 0.25, 0.05], rgb2: [0.85, 0.7, 0.4]}}

sets:
  robot: [red_cube, blue_ball, green_cylinder, yellow_brick, orange_capsule,
          purple_cube, white_ball, teal_cylinder, pink_brick, black_capsule]
  human: [red_cube, blue_ball, green_cylinder, yellow_brick, orange_capsule,
          purple_cube, white_ball, teal_cylinder, pink_brick, black_capsule,
          lime_cube, navy_ball, brown_cylinder, grey_brick, gold_capsule,
          cyan_cube, maroon_ball, olive_cylinder, salmon_brick, violet_capsule]
  ood: [flat_tile, tall_post, big_ball, long_bar, chunky_capsule]

scenes:
  human:  # standing at a table (top at 0.75 m)
    fixtures:
      - {name: table, shape: box, size: [0.3, 0.5, 0.375], pos: [0.6, 0.0, 0.375], rgba: [0.55, 0.4, 0.3, 1]}
    unimanual:
      areas: [{center: [0.47, -0.19], half: [0.07, 0.07], z: 0.75}]
      basket: {center: [0.47, 0.06], half: [0.07, 0.07], z: 0.75, height: 0.07}
    bimanual:
      areas: [{center: [0.47, -0.24], half: [0.06, 0.07], z: 0.75}, {center: [0.47, 0.24], half: [0.06, 0.07], z: 0.75}]
      basket: {center: [0.47, 0.0], half: [0.07, 0.08], z: 0.75, height: 0.07}
  locoman:
    unimanual:  # on three legs: toys on a low platform ahead of the lifted gripper, basket on the ground beside it
      fixtures:
        - {name: platform, shape: box, size: [0.04, 0.045, 0.06], pos: [0.575, -0.075, 0.06], rgba: [0.35, 0.55, 0.75, 1]}
      areas: [{center: [0.5565, -0.07], half: [0.0115, 0.02], z: 0.12, centres: true}]  # palm clears the back edge
      yaw: [1.32, 1.82]  # long side roughly toward the robot: the jaws (no wrist yaw) close across the narrow one
      basket: {center: [0.53, 0.03], half: [0.045, 0.04], z: 0.006, height: 0.06}
    bimanual:  # kneeling up: a narrow stand inside each gripper (its palm passes behind), the basket between
      fixtures:
        - {name: stand_right, shape: box, size: [0.012, 0.022, 0.1295], pos: [0.45, -0.11, 0.1295], rgba: [0.35, 0.55, 0.75, 1]}
        - {name: stand_left, shape: box, size: [0.012, 0.022, 0.1295], pos: [0.45, 0.11, 0.1295], rgba: [0.35, 0.55, 0.75, 1]}
        - {name: basket_stand, shape: box, size: [0.05, 0.07, 0.1065], pos: [0.47, 0.0, 0.1065], rgba: [0.55, 0.4, 0.3, 1]}
      areas:  # toy centres (they may overhang their stand)
        - {center: [0.45, -0.11], half: [0.003, 0.01], z: 0.259, centres: true}
        - {center: [0.45, 0.11], half: [0.003, 0.01], z: 0.259, centres: true}
      basket: {center: [0.47, 0.0], half: [0.035, 0.06], z: 0.219, height: 0.04}
      yaw: [1.32, 1.82]
