# Right Shadow Dexterous Hand (E series) as an adfg-warp hand spec. Schema: docs/hands.md.
#
# Kinematic numbers (joint origins, axes, limits) and collision primitive sizes are read from the public Shadow MJCF
# shipped by the gymnasium-robotics package (envs/assets/hand/robot.xml); the test tests/hands/test_vendor_fk.py
# checks link frames against that model with MuJoCo.
#
# Root: the palm, i.e. the link that the second wrist joint moves; the wrist joints are replaced by the free 6-DoF
# wrist pose of a grasp. Joint names follow Shadow's convention (J1 = distal ... J4 = abduction, LFJ5 metacarpal,
# THJ5 base rotation); the gymnasium model numbers them one lower (robot0:FFJ0 = our FFJ1).
# Coupling: the real hand couples J1 to J2 of FF/MF/RF/LF through a tendon; here all 22 joints are independent grasp
# parameters (dof = 22, as DexGraspNet does); a coupled variant only needs `mimic: {joint: FFJ2, scale: 1}` on FFJ1.
# Primitive sizes: sphere [radius], capsule [radius, half_height] along local z, box [hx, hy, hz] half extents [m].
# Quaternions are (x, y, z, w); rpy follows URDF. The pads face local -y on the fingers and local -x on the thumb.
name: shadow
description: Right Shadow Dexterous Hand (E series), 22 independent finger joints; root = palm (the link WRJ1 moves).
root: palm
surface: {density: 12000, min_per_primitive: 8}
links:
  palm:
    collision:
    - type: box
      size: [0.032, 0.0111, 0.049]
      xyz: [0.011, 0, 0.038]
    - type: box
      size: [0.011, 0.0111, 0.025]
      xyz: [-0.032, 0, 0.014]
  ffknuckle: {}
  ffproximal:
    collision:
    - &id001
      type: capsule
      size: [0.01, 0.0225]
      xyz: [0, 0, 0.0225]
  ffmiddle:
    collision:
    - &id002
      type: capsule
      size: [0.00805, 0.0125]
      xyz: [0, 0, 0.0125]
  ffdistal:
    collision:
    - &id003
      type: capsule
      size: [0.00705, 0.012]
      xyz: [0, 0, 0.012]
  mfknuckle: {}
  mfproximal:
    collision:
    - *id001
  mfmiddle:
    collision:
    - *id002
  mfdistal:
    collision:
    - *id003
  rfknuckle: {}
  rfproximal:
    collision:
    - *id001
  rfmiddle:
    collision:
    - *id002
  rfdistal:
    collision:
    - *id003
  lfmetacarpal:
    collision:
    - type: box
      size: [0.0095, 0.0111, 0.025]
      xyz: [-0.0165, 0, 0.01]
  lfknuckle: {}
  lfproximal:
    collision:
    - *id001
  lfmiddle:
    collision:
    - *id002
  lfdistal:
    collision:
    - *id003
  thbase: {}
  thproximal:
    collision:
    - type: capsule
      size: [0.013, 0.019]
      xyz: [0, 0, 0.019]
  thhub: {}
  thmiddle:
    collision:
    - type: capsule
      size: [0.011, 0.016]
      xyz: [0, 0, 0.016]
  thdistal:
    collision:
    - type: capsule
      size: [0.00918, 0.013]
      xyz: [0, 0, 0.013]
joints:
- name: FFJ4
  type: revolute
  parent: palm
  child: ffknuckle
  xyz: [0.033, 0, 0.095]
  axis: [0, 1, 0]
  limits: [-0.349, 0.349]
- name: FFJ3
  type: revolute
  parent: ffknuckle
  child: ffproximal
  xyz: [0, 0, 0]
  axis: [1, 0, 0]
  limits: [0.0, 1.571]
- name: FFJ2
  type: revolute
  parent: ffproximal
  child: ffmiddle
  xyz: [0, 0, 0.045]
  axis: [1, 0, 0]
  limits: [0.0, 1.571]
- name: FFJ1
  type: revolute
  parent: ffmiddle
  child: ffdistal
  xyz: [0, 0, 0.025]
  axis: [1, 0, 0]
  limits: [0.0, 1.571]
- name: MFJ4
  type: revolute
  parent: palm
  child: mfknuckle
  xyz: [0.011, 0, 0.099]
  axis: [0, 1, 0]
  limits: [-0.349, 0.349]
- name: MFJ3
  type: revolute
  parent: mfknuckle
  child: mfproximal
  xyz: [0, 0, 0]
  axis: [1, 0, 0]
  limits: [0.0, 1.571]
- name: MFJ2
  type: revolute
  parent: mfproximal
  child: mfmiddle
  xyz: [0, 0, 0.045]
  axis: [1, 0, 0]
  limits: [0.0, 1.571]
- name: MFJ1
  type: revolute
  parent: mfmiddle
  child: mfdistal
  xyz: [0, 0, 0.025]
  axis: [1, 0, 0]
  limits: [0.0, 1.571]
- name: RFJ4
  type: revolute
  parent: palm
  child: rfknuckle
  xyz: [-0.011, 0, 0.095]
  axis: [0, 1, 0]
  limits: [-0.349, 0.349]
- name: RFJ3
  type: revolute
  parent: rfknuckle
  child: rfproximal
  xyz: [0, 0, 0]
  axis: [1, 0, 0]
  limits: [0.0, 1.571]
- name: RFJ2
  type: revolute
  parent: rfproximal
  child: rfmiddle
  xyz: [0, 0, 0.045]
  axis: [1, 0, 0]
  limits: [0.0, 1.571]
- name: RFJ1
  type: revolute
  parent: rfmiddle
  child: rfdistal
  xyz: [0, 0, 0.025]
  axis: [1, 0, 0]
  limits: [0.0, 1.571]
- name: LFJ5
  type: revolute
  parent: palm
  child: lfmetacarpal
  xyz: [-0.017, 0, 0.044]
  axis: [0.571, 0, 0.821]
  limits: [0.0, 0.785]
- name: LFJ4
  type: revolute
  parent: lfmetacarpal
  child: lfknuckle
  xyz: [-0.017, 0, 0.044]
  axis: [0, 1, 0]
  limits: [-0.349, 0.349]
- name: LFJ3
  type: revolute
  parent: lfknuckle
  child: lfproximal
  xyz: [0, 0, 0]
  axis: [1, 0, 0]
  limits: [0.0, 1.571]
- name: LFJ2
  type: revolute
  parent: lfproximal
  child: lfmiddle
  xyz: [0, 0, 0.045]
  axis: [1, 0, 0]
  limits: [0.0, 1.571]
- name: LFJ1
  type: revolute
  parent: lfmiddle
  child: lfdistal
  xyz: [0, 0, 0.025]
  axis: [1, 0, 0]
  limits: [0.0, 1.571]
- name: THJ5
  type: revolute
  parent: palm
  child: thbase
  xyz: [0.034, -0.009, 0.029]
  rpy: [0, 0.785, 0]
  axis: [0, 0, -1]
  limits: [-1.047, 1.047]
- name: THJ4
  type: revolute
  parent: thbase
  child: thproximal
  xyz: [0, 0, 0]
  axis: [1, 0, 0]
  limits: [0.0, 1.222]
- name: THJ3
  type: revolute
  parent: thproximal
  child: thhub
  xyz: [0, 0, 0.038]
  axis: [1, 0, 0]
  limits: [-0.209, 0.209]
- name: THJ2
  type: revolute
  parent: thhub
  child: thmiddle
  xyz: [0, 0, 0]
  axis: [0, 1, 0]
  limits: [-0.524, 0.524]
- name: THJ1
  type: revolute
  parent: thmiddle
  child: thdistal
  xyz: [0, 0, 0.032]
  axis: [0, 1, 0]
  limits: [-1.571, 0.0]
collision_ignore:
- [palm, lfproximal]
- [lfmetacarpal, rfproximal]
anchors:
  grasp:
  - link: palm
    xyz: &id005 [0.001, -0.0111, 0.018]
  - link: palm
    xyz: &id006 [0.011, -0.0111, 0.018]
  - link: palm
    xyz: &id007 [0.021, -0.0111, 0.018]
  - link: palm
    xyz: &id008 [0.001, -0.0111, 0.038]
  - link: palm
    xyz: &id009 [0.011, -0.0111, 0.038]
  - link: palm
    xyz: &id010 [0.021, -0.0111, 0.038]
  - link: palm
    xyz: &id011 [0.001, -0.0111, 0.058]
  - link: palm
    xyz: &id012 [0.011, -0.0111, 0.058]
  - link: palm
    xyz: &id013 [0.021, -0.0111, 0.058]
  - link: mfproximal
    xyz: [0.0, -0.01, 0.015]
  - link: mfproximal
    xyz: [0.0, -0.01, 0.03]
  - link: mfmiddle
    xyz: [0.0, -0.00805, 0.012]
  - link: mfdistal
    xyz: [0.0, -0.00705, 0.014]
  - link: rfproximal
    xyz: [0.0, -0.01, 0.015]
  - link: rfproximal
    xyz: [0.0, -0.01, 0.03]
  - link: rfmiddle
    xyz: [0.0, -0.00805, 0.012]
  - link: rfdistal
    xyz: [0.0, -0.00705, 0.014]
  - link: lfproximal
    xyz: [0.0, -0.01, 0.015]
  - link: lfproximal
    xyz: [0.0, -0.01, 0.03]
  - link: lfmiddle
    xyz: [0.0, -0.00805, 0.012]
  - link: lfdistal
    xyz: [0.0, -0.00705, 0.014]
  - link: thproximal
    xyz: [-0.013, 0.0, 0.019]
  - link: thmiddle
    xyz: [-0.011, 0.0, 0.016]
functional:
  index:
    anchors:
    - link: ffdistal
      xyz: [-0.002, -0.00676036, 0.013]
    - link: ffdistal
      xyz: [0.0, -0.00705, 0.013]
    - link: ffdistal
      xyz: [0.002, -0.00676036, 0.013]
    - link: ffdistal
      xyz: [-0.002, -0.00676036, 0.016]
    - link: ffdistal
      xyz: [0.0, -0.00705, 0.016]
    - link: ffdistal
      xyz: [0.002, -0.00676036, 0.016]
    - link: ffdistal
      xyz: [-0.002, -0.00676036, 0.019]
    - link: ffdistal
      xyz: [0.0, -0.00705, 0.019]
    - link: ffdistal
      xyz: [0.002, -0.00676036, 0.019]
    gf:
    - name: index
      from: &id004
        link: palm
        xyz: [0.011, -0.04, 0.05]
      to:
        link: ffdistal
        xyz: [0, -0.00705, 0.016]
    fa:
      link: ffdistal
      xyz: [0, -0.00705, 0.016]
      dir: [0, -1, 0]
  middle:
    anchors:
    - link: mfdistal
      xyz: [-0.002, -0.00676036, 0.013]
    - link: mfdistal
      xyz: [0.0, -0.00705, 0.013]
    - link: mfdistal
      xyz: [0.002, -0.00676036, 0.013]
    - link: mfdistal
      xyz: [-0.002, -0.00676036, 0.016]
    - link: mfdistal
      xyz: [0.0, -0.00705, 0.016]
    - link: mfdistal
      xyz: [0.002, -0.00676036, 0.016]
    - link: mfdistal
      xyz: [-0.002, -0.00676036, 0.019]
    - link: mfdistal
      xyz: [0.0, -0.00705, 0.019]
    - link: mfdistal
      xyz: [0.002, -0.00676036, 0.019]
    gf:
    - name: middle
      from: *id004
      to:
        link: mfdistal
        xyz: [0, -0.00705, 0.016]
    fa:
      link: mfdistal
      xyz: [0, -0.00705, 0.016]
      dir: [0, -1, 0]
  thumb:
    anchors:
    - link: thdistal
      xyz: [-0.00895949, -0.002, 0.013]
    - link: thdistal
      xyz: [-0.00918, 0.0, 0.013]
    - link: thdistal
      xyz: [-0.00895949, 0.002, 0.013]
    - link: thdistal
      xyz: [-0.00895949, -0.002, 0.016]
    - link: thdistal
      xyz: [-0.00918, 0.0, 0.016]
    - link: thdistal
      xyz: [-0.00895949, 0.002, 0.016]
    - link: thdistal
      xyz: [-0.00895949, -0.002, 0.019]
    - link: thdistal
      xyz: [-0.00918, 0.0, 0.019]
    - link: thdistal
      xyz: [-0.00895949, 0.002, 0.019]
    gf:
    - name: thumb_palm
      from: *id004
      to:
        link: thdistal
        xyz: [-0.00918, 0, 0.016]
    - name: thumb_index
      from:
        link: ffdistal
        xyz: [0, -0.00705, 0.016]
      to:
        link: thdistal
        xyz: [-0.00918, 0, 0.016]
    - name: thumb_middle
      from:
        link: mfdistal
        xyz: [0, -0.00705, 0.016]
      to:
        link: thdistal
        xyz: [-0.00918, 0, 0.016]
    fa:
      link: thdistal
      xyz: [-0.00918, 0, 0.016]
      dir: [-1, 0, 0]
contacts:
- link: palm
  xyz: *id005
  normal: [0, -1, 0]
- link: palm
  xyz: *id006
  normal: [0, -1, 0]
- link: palm
  xyz: *id007
  normal: [0, -1, 0]
- link: palm
  xyz: *id008
  normal: [0, -1, 0]
- link: palm
  xyz: *id009
  normal: [0, -1, 0]
- link: palm
  xyz: *id010
  normal: [0, -1, 0]
- link: palm
  xyz: *id011
  normal: [0, -1, 0]
- link: palm
  xyz: *id012
  normal: [0, -1, 0]
- link: palm
  xyz: *id013
  normal: [0, -1, 0]
- link: ffproximal
  xyz: [0.0, -0.01, 0.0225]
  normal: [0.0, -1.0, 0]
- link: ffmiddle
  xyz: [0.0, -0.00805, 0.0125]
  normal: [0.0, -1.0, 0]
- link: ffdistal
  xyz: [0.0, -0.00705, 0.01]
  normal: [0.0, -1.0, 0]
- link: ffdistal
  xyz: [0.0, -0.00705, 0.018]
  normal: [0.0, -1.0, 0]
- link: mfproximal
  xyz: [0.0, -0.01, 0.0225]
  normal: [0.0, -1.0, 0]
- link: mfmiddle
  xyz: [0.0, -0.00805, 0.0125]
  normal: [0.0, -1.0, 0]
- link: mfdistal
  xyz: [0.0, -0.00705, 0.01]
  normal: [0.0, -1.0, 0]
- link: mfdistal
  xyz: [0.0, -0.00705, 0.018]
  normal: [0.0, -1.0, 0]
- link: rfproximal
  xyz: [0.0, -0.01, 0.0225]
  normal: [0.0, -1.0, 0]
- link: rfmiddle
  xyz: [0.0, -0.00805, 0.0125]
  normal: [0.0, -1.0, 0]
- link: rfdistal
  xyz: [0.0, -0.00705, 0.01]
  normal: [0.0, -1.0, 0]
- link: rfdistal
  xyz: [0.0, -0.00705, 0.018]
  normal: [0.0, -1.0, 0]
- link: lfproximal
  xyz: [0.0, -0.01, 0.0225]
  normal: [0.0, -1.0, 0]
- link: lfmiddle
  xyz: [0.0, -0.00805, 0.0125]
  normal: [0.0, -1.0, 0]
- link: lfdistal
  xyz: [0.0, -0.00705, 0.01]
  normal: [0.0, -1.0, 0]
- link: lfdistal
  xyz: [0.0, -0.00705, 0.018]
  normal: [0.0, -1.0, 0]
- link: thproximal
  xyz: [-0.013, 0.0, 0.019]
  normal: [-1.0, 0.0, 0]
- link: thmiddle
  xyz: [-0.011, 0.0, 0.016]
  normal: [-1.0, 0.0, 0]
- link: thdistal
  xyz: [-0.00918, 0.0, 0.01]
  normal: [-1.0, 0.0, 0]
- link: thdistal
  xyz: [-0.00918, 0.0, 0.018]
  normal: [-1.0, 0.0, 0]
flexion: {FFJ3: 1, FFJ2: 1, FFJ1: 1, MFJ3: 1, MFJ2: 1, MFJ1: 1, RFJ3: 1, RFJ2: 1, RFJ1: 1, LFJ3: 1, LFJ2: 1, LFJ1: 1, THJ4: 1, THJ2: -1, THJ1: -1}
