# The embodiments of the paper's Table I. Data, not code: add an embodiment here (or in a YAML file of
# your own passed to `load_embodiments`) and the dataset and models pick it up.
#
# Masks follow the official episode schema (`masks/...`): `images` lists the camera views present;
# `proprio` and `actions` give, per modality, the blocks that are used (all others are zero-padded and
# masked). Block names are defined in `modalities` below.

modalities:
  images:
    main: {height: 480, width: 1280}
    wrist: {height: 480, width: 640}
  proprio:
    body: [{name: body, kind: pose}]
    eef: [{name: right, kind: pose}, {name: left, kind: pose}]
    eef_to_body: [{name: right, kind: pose}, {name: left, kind: pose}]
    gripper: [{name: right, kind: scalar}, {name: left, kind: scalar}]
  actions:
    body: [{name: body, kind: pose}]
    eef: [{name: right, kind: pose}, {name: left, kind: pose}]
    gripper: [{name: right, kind: scalar}, {name: left, kind: scalar}]

embodiments:
  human_unimanual_right:
    body: human
    mode: unimanual-right
    images: [main]
    proprio: {body: [body], eef: [right], eef_to_body: [right], gripper: [right]}
    actions: {body: [body], eef: [right], gripper: [right]}
  human_unimanual_left:
    body: human
    mode: unimanual-left
    images: [main]
    proprio: {body: [body], eef: [left], eef_to_body: [left], gripper: [left]}
    actions: {body: [body], eef: [left], gripper: [left]}
  human_bimanual:
    body: human
    mode: bimanual
    images: [main]
    proprio: {body: [body], eef: [right, left], eef_to_body: [right, left], gripper: [right, left]}
    actions: {body: [body], eef: [right, left], gripper: [right, left]}
  locoman_unimanual_right:
    body: locoman
    mode: unimanual-right
    images: [main, wrist]
    proprio: {body: [body], eef: [right, left], eef_to_body: [right, left], gripper: [right, left]}
    # The torso acts on its orientation only (position follows from the stance): `body.rpy`.
    actions: {body: [body.rpy], eef: [right], gripper: [right]}
  locoman_unimanual_left:
    body: locoman
    mode: unimanual-left
    images: [main, wrist]
    proprio: {body: [body], eef: [right, left], eef_to_body: [right, left], gripper: [right, left]}
    actions: {body: [body.rpy], eef: [left], gripper: [left]}
  locoman_bimanual:
    body: locoman
    mode: bimanual
    images: [main]
    proprio: {body: [body], eef: [right, left], eef_to_body: [right, left], gripper: [right, left]}
    actions: {body: [], eef: [right, left], gripper: [right, left]}
