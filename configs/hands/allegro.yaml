# Right Allegro Hand v3 as an adfg-warp hand spec. Schema: docs/hands.md.
#
# Joint origins, axes, limits and collision box/capsule sizes are read from the public MuJoCo Menagerie Allegro model
# (wonik_allegro right_hand.xml, derived from the SimLab URDF); tests/hands/test_vendor_fk.py checks link frames
# against that model with MuJoCo when it is available. Root: the palm (base_link); the wrist is the free 6-DoF grasp
# pose. 16 independent joints (dof = 16), names as in Menagerie (ffj0 = index abduction ... thj3 = thumb distal);
# fixed *_tip links carry the fingertip capsules. Pads face local +x. Sizes: capsule [radius, half_height] along
# local z, box half extents [m]; quaternions (x, y, z, w).
name: allegro
description: Right Allegro Hand v3, 16 independent joints; root = palm.
root: palm
surface: {density: 8000, min_per_primitive: 8}
links:
  palm:
    collision:
    - type: box
      size: [0.0204, 0.0565, 0.0475]
      xyz: [-0.0093, 0, -0.0475]
  ff_base:
    collision:
    - type: box
      size: [0.0098, 0.01375, 0.0082]
      xyz: [0, 0, 0.0082]
  ff_proximal:
    collision:
    - type: box
      size: [0.0098, 0.01375, 0.027]
      xyz: [0, 0, 0.027]
  ff_medial:
    collision:
    - type: box
      size: [0.0098, 0.01375, 0.0192]
      xyz: [0, 0, 0.0192]
  ff_distal:
    collision:
    - type: box
      size: [0.0098, 0.01375, 0.008]
      xyz: [0, 0, 0.008]
  ff_tip:
    collision:
    - type: capsule
      size: [0.012, 0.01]
      xyz: [0, 0, 0.019]
  mf_base:
    collision:
    - type: box
      size: [0.0098, 0.01375, 0.0082]
      xyz: [0, 0, 0.0082]
  mf_proximal:
    collision:
    - type: box
      size: [0.0098, 0.01375, 0.027]
      xyz: [0, 0, 0.027]
  mf_medial:
    collision:
    - type: box
      size: [0.0098, 0.01375, 0.0192]
      xyz: [0, 0, 0.0192]
  mf_distal:
    collision:
    - type: box
      size: [0.0098, 0.01375, 0.008]
      xyz: [0, 0, 0.008]
  mf_tip:
    collision:
    - type: capsule
      size: [0.012, 0.01]
      xyz: [0, 0, 0.019]
  rf_base:
    collision:
    - type: box
      size: [0.0098, 0.01375, 0.0082]
      xyz: [0, 0, 0.0082]
  rf_proximal:
    collision:
    - type: box
      size: [0.0098, 0.01375, 0.027]
      xyz: [0, 0, 0.027]
  rf_medial:
    collision:
    - type: box
      size: [0.0098, 0.01375, 0.0192]
      xyz: [0, 0, 0.0192]
  rf_distal:
    collision:
    - type: box
      size: [0.0098, 0.01375, 0.008]
      xyz: [0, 0, 0.008]
  rf_tip:
    collision:
    - type: capsule
      size: [0.012, 0.01]
      xyz: [0, 0, 0.019]
  th_base:
    collision:
    - type: box
      size: [0.0179, 0.017, 0.02275]
      xyz: [-0.0179, 0.009, 0.0145]
  th_proximal:
    collision:
    - type: box
      size: [0.0098, 0.01375, 0.00885]
      xyz: [0, 0, 0.00885]
  th_medial:
    collision:
    - type: box
      size: [0.0098, 0.01375, 0.0257]
      xyz: [0, 0, 0.0257]
  th_distal:
    collision:
    - type: box
      size: [0.0098, 0.01375, 0.0157]
      xyz: [0, 0, 0.0157]
  th_tip:
    collision:
    - type: capsule
      size: [0.012, 0.008]
      xyz: [0, 0, 0.035]
joints:
- name: ffj0
  type: revolute
  parent: palm
  child: ff_base
  xyz: [0, 0.0435, -0.001542]
  quat: [-0.0436194, 0, 0, 0.999048]
  axis: [0, 0, 1]
  limits: [-0.47, 0.47]
- name: ffj1
  type: revolute
  parent: ff_base
  child: ff_proximal
  xyz: [0, 0, 0.0164]
  axis: [0, 1, 0]
  limits: [-0.196, 1.61]
- name: ffj2
  type: revolute
  parent: ff_proximal
  child: ff_medial
  xyz: [0, 0, 0.054]
  axis: [0, 1, 0]
  limits: [-0.174, 1.709]
- name: ffj3
  type: revolute
  parent: ff_medial
  child: ff_distal
  xyz: [0, 0, 0.0384]
  axis: [0, 1, 0]
  limits: [-0.227, 1.618]
- {name: ff_tip_joint, type: fixed, parent: ff_distal, child: ff_tip}
- name: mfj0
  type: revolute
  parent: palm
  child: mf_base
  xyz: [0, 0, 0.0007]
  quat: [0, 0, 0, 1]
  axis: [0, 0, 1]
  limits: [-0.47, 0.47]
- name: mfj1
  type: revolute
  parent: mf_base
  child: mf_proximal
  xyz: [0, 0, 0.0164]
  axis: [0, 1, 0]
  limits: [-0.196, 1.61]
- name: mfj2
  type: revolute
  parent: mf_proximal
  child: mf_medial
  xyz: [0, 0, 0.054]
  axis: [0, 1, 0]
  limits: [-0.174, 1.709]
- name: mfj3
  type: revolute
  parent: mf_medial
  child: mf_distal
  xyz: [0, 0, 0.0384]
  axis: [0, 1, 0]
  limits: [-0.227, 1.618]
- {name: mf_tip_joint, type: fixed, parent: mf_distal, child: mf_tip}
- name: rfj0
  type: revolute
  parent: palm
  child: rf_base
  xyz: [0, -0.0435, -0.001542]
  quat: [0.0436194, 0, 0, 0.999048]
  axis: [0, 0, 1]
  limits: [-0.47, 0.47]
- name: rfj1
  type: revolute
  parent: rf_base
  child: rf_proximal
  xyz: [0, 0, 0.0164]
  axis: [0, 1, 0]
  limits: [-0.196, 1.61]
- name: rfj2
  type: revolute
  parent: rf_proximal
  child: rf_medial
  xyz: [0, 0, 0.054]
  axis: [0, 1, 0]
  limits: [-0.174, 1.709]
- name: rfj3
  type: revolute
  parent: rf_medial
  child: rf_distal
  xyz: [0, 0, 0.0384]
  axis: [0, 1, 0]
  limits: [-0.227, 1.618]
- {name: rf_tip_joint, type: fixed, parent: rf_distal, child: rf_tip}
- name: thj0
  type: revolute
  parent: palm
  child: th_base
  xyz: [-0.0182, 0.019333, -0.045987]
  quat: [-0.521334, -0.521334, -0.477714, 0.477714]
  axis: [-1, 0, 0]
  limits: [0.263, 1.396]
- name: thj1
  type: revolute
  parent: th_base
  child: th_proximal
  xyz: [-0.027, 0.005, 0.0399]
  axis: [0, 0, 1]
  limits: [-0.105, 1.163]
- name: thj2
  type: revolute
  parent: th_proximal
  child: th_medial
  xyz: [0, 0, 0.0177]
  axis: [0, 1, 0]
  limits: [-0.189, 1.644]
- name: thj3
  type: revolute
  parent: th_medial
  child: th_distal
  xyz: [0, 0, 0.0514]
  axis: [0, 1, 0]
  limits: [-0.162, 1.719]
- {name: th_tip_joint, type: fixed, parent: th_distal, child: th_tip}
collision_ignore:
- [palm, th_proximal]
anchors:
  grasp:
  - link: palm
    xyz: &id002 [0.0111, -0.02, -0.065]
  - link: palm
    xyz: &id003 [0.0111, 0.0, -0.065]
  - link: palm
    xyz: &id004 [0.0111, 0.02, -0.065]
  - link: palm
    xyz: &id005 [0.0111, -0.02, -0.045]
  - link: palm
    xyz: &id006 [0.0111, 0.0, -0.045]
  - link: palm
    xyz: &id007 [0.0111, 0.02, -0.045]
  - link: palm
    xyz: &id008 [0.0111, -0.02, -0.025]
  - link: palm
    xyz: &id009 [0.0111, 0.0, -0.025]
  - link: palm
    xyz: &id010 [0.0111, 0.02, -0.025]
  - link: rf_proximal
    xyz: [0.0098, 0, 0.015]
  - link: rf_proximal
    xyz: [0.0098, 0, 0.04]
  - link: rf_medial
    xyz: [0.0098, 0, 0.019]
  - link: rf_tip
    xyz: [0.012, 0.0, 0.019]
  - link: th_medial
    xyz: [0.0098, 0, 0.015]
  - link: th_medial
    xyz: [0.0098, 0, 0.035]
functional:
  index:
    anchors:
    - link: ff_tip
      xyz: [0.011619, -0.003, 0.017]
    - link: ff_tip
      xyz: [0.012, 0.0, 0.017]
    - link: ff_tip
      xyz: [0.011619, 0.003, 0.017]
    - link: ff_tip
      xyz: [0.011619, -0.003, 0.02]
    - link: ff_tip
      xyz: [0.012, 0.0, 0.02]
    - link: ff_tip
      xyz: [0.011619, 0.003, 0.02]
    - link: ff_tip
      xyz: [0.011619, -0.003, 0.023]
    - link: ff_tip
      xyz: [0.012, 0.0, 0.023]
    - link: ff_tip
      xyz: [0.011619, 0.003, 0.023]
    gf:
    - name: index
      from: &id001
        link: palm
        xyz: [0.045, 0, -0.035]
      to:
        link: ff_tip
        xyz: [0.012, 0, 0.02]
    fa:
      link: ff_tip
      xyz: [0.012, 0, 0.02]
      dir: [1, 0, 0]
  middle:
    anchors:
    - link: mf_tip
      xyz: [0.011619, -0.003, 0.017]
    - link: mf_tip
      xyz: [0.012, 0.0, 0.017]
    - link: mf_tip
      xyz: [0.011619, 0.003, 0.017]
    - link: mf_tip
      xyz: [0.011619, -0.003, 0.02]
    - link: mf_tip
      xyz: [0.012, 0.0, 0.02]
    - link: mf_tip
      xyz: [0.011619, 0.003, 0.02]
    - link: mf_tip
      xyz: [0.011619, -0.003, 0.023]
    - link: mf_tip
      xyz: [0.012, 0.0, 0.023]
    - link: mf_tip
      xyz: [0.011619, 0.003, 0.023]
    gf:
    - name: middle
      from: *id001
      to:
        link: mf_tip
        xyz: [0.012, 0, 0.02]
    fa:
      link: mf_tip
      xyz: [0.012, 0, 0.02]
      dir: [1, 0, 0]
  thumb:
    anchors:
    - link: th_tip
      xyz: [0.011619, -0.003, 0.032]
    - link: th_tip
      xyz: [0.012, 0.0, 0.032]
    - link: th_tip
      xyz: [0.011619, 0.003, 0.032]
    - link: th_tip
      xyz: [0.011619, -0.003, 0.035]
    - link: th_tip
      xyz: [0.012, 0.0, 0.035]
    - link: th_tip
      xyz: [0.011619, 0.003, 0.035]
    - link: th_tip
      xyz: [0.011619, -0.003, 0.038]
    - link: th_tip
      xyz: [0.012, 0.0, 0.038]
    - link: th_tip
      xyz: [0.011619, 0.003, 0.038]
    gf:
    - name: thumb_palm
      from: *id001
      to:
        link: th_tip
        xyz: [0.012, 0, 0.035]
    - name: thumb_index
      from:
        link: ff_tip
        xyz: [0.012, 0, 0.02]
      to:
        link: th_tip
        xyz: [0.012, 0, 0.035]
    - name: thumb_middle
      from:
        link: mf_tip
        xyz: [0.012, 0, 0.02]
      to:
        link: th_tip
        xyz: [0.012, 0, 0.035]
    fa:
      link: th_tip
      xyz: [0.012, 0, 0.035]
      dir: [1, 0, 0]
contacts:
- link: palm
  xyz: *id002
  normal: [1, 0, 0]
- link: palm
  xyz: *id003
  normal: [1, 0, 0]
- link: palm
  xyz: *id004
  normal: [1, 0, 0]
- link: palm
  xyz: *id005
  normal: [1, 0, 0]
- link: palm
  xyz: *id006
  normal: [1, 0, 0]
- link: palm
  xyz: *id007
  normal: [1, 0, 0]
- link: palm
  xyz: *id008
  normal: [1, 0, 0]
- link: palm
  xyz: *id009
  normal: [1, 0, 0]
- link: palm
  xyz: *id010
  normal: [1, 0, 0]
- link: ff_proximal
  xyz: [0.0098, 0, 0.027]
  normal: [1, 0, 0]
- link: ff_medial
  xyz: [0.0098, 0, 0.0192]
  normal: [1, 0, 0]
- link: ff_tip
  xyz: [0.012, 0.0, 0.015]
  normal: [1.0, 0.0, 0]
- link: ff_tip
  xyz: [0.012, 0.0, 0.023]
  normal: [1.0, 0.0, 0]
- link: mf_proximal
  xyz: [0.0098, 0, 0.027]
  normal: [1, 0, 0]
- link: mf_medial
  xyz: [0.0098, 0, 0.0192]
  normal: [1, 0, 0]
- link: mf_tip
  xyz: [0.012, 0.0, 0.015]
  normal: [1.0, 0.0, 0]
- link: mf_tip
  xyz: [0.012, 0.0, 0.023]
  normal: [1.0, 0.0, 0]
- link: rf_proximal
  xyz: [0.0098, 0, 0.027]
  normal: [1, 0, 0]
- link: rf_medial
  xyz: [0.0098, 0, 0.0192]
  normal: [1, 0, 0]
- link: rf_tip
  xyz: [0.012, 0.0, 0.015]
  normal: [1.0, 0.0, 0]
- link: rf_tip
  xyz: [0.012, 0.0, 0.023]
  normal: [1.0, 0.0, 0]
- link: th_medial
  xyz: [0.0098, 0, 0.0257]
  normal: [1, 0, 0]
- link: th_tip
  xyz: [0.012, 0.0, 0.031]
  normal: [1.0, 0.0, 0]
- link: th_tip
  xyz: [0.012, 0.0, 0.039]
  normal: [1.0, 0.0, 0]
flexion: {ffj1: 1, ffj2: 1, ffj3: 1, mfj1: 1, mfj2: 1, mfj3: 1, rfj1: 1, rfj2: 1, rfj3: 1, thj0: 1, thj1: 1, thj2: 1, thj3: 1}
# Conversions to other tools' hand models (docs/dataset.md, "Exports"). root: our root link (palm) in the tool's
# root frame; joints: {the tool's name: ours} in the tool's qpos order; flip: our joints the tool measures with the
# opposite sign; links: {the tool's body: our link} of the bodies both models define.
interop:
  # DexGraspBench hand=allegro: assets/hand/allegro/right_hand.xml, Menagerie wonik_allegro: the palm body has
  # quat="0 1 0 1" (w, x, y, z) in the root frame; same joint names, axes and signs as ours.
  dexgraspbench:
    hand: allegro
    root: {xyz: [0, 0, 0], quat: [1, 0, 1, 0]}
    joints: {ffj0: ffj0, ffj1: ffj1, ffj2: ffj2, ffj3: ffj3, mfj0: mfj0, mfj1: mfj1, mfj2: mfj2, mfj3: mfj3,
        rfj0: rfj0, rfj1: rfj1, rfj2: rfj2, rfj3: rfj3, thj0: thj0, thj1: thj1, thj2: thj2, thj3: thj3}
    links: {palm: palm, ff_base: ff_base, ff_proximal: ff_proximal, ff_medial: ff_medial, ff_distal: ff_distal,
        ff_tip: ff_tip, mf_base: mf_base, mf_proximal: mf_proximal, mf_medial: mf_medial, mf_distal: mf_distal,
        mf_tip: mf_tip, rf_base: rf_base, rf_proximal: rf_proximal, rf_medial: rf_medial, rf_distal: rf_distal,
        rf_tip: rf_tip, th_base: th_base, th_proximal: th_proximal, th_medial: th_medial, th_distal: th_distal,
        th_tip: th_tip}
  # DexGraspNet's Allegro variant (allegro_hand_description_right.urdf): root = base_link, the frame Menagerie's palm
  # (and ours) is derived from; joint_0.0 ... joint_15.0 = index, middle, ring, thumb, base to tip.
  dexgraspnet:
    hand: allegro
    root: {xyz: [0, 0, 0]}
    joints: {'joint_0.0': ffj0, 'joint_1.0': ffj1, 'joint_2.0': ffj2, 'joint_3.0': ffj3, 'joint_4.0': mfj0,
        'joint_5.0': mfj1, 'joint_6.0': mfj2, 'joint_7.0': mfj3, 'joint_8.0': rfj0, 'joint_9.0': rfj1,
        'joint_10.0': rfj2, 'joint_11.0': rfj3, 'joint_12.0': thj0, 'joint_13.0': thj1, 'joint_14.0': thj2,
        'joint_15.0': thj3}
