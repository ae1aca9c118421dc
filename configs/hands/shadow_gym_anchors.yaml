# Importer anchor YAML for the gymnasium-robotics Shadow hand MJCF (robot0:* names), used by
#   adfg-warp hands import <site-packages>/gymnasium_robotics/envs/assets/hand/reach.xml --anchors shadow_gym_anchors.yaml
# Points are in the MJCF body frames (identical to the built-in shadow link frames); collision geoms are group 4.
name: shadow_gym
description: Anchors for importing the gymnasium-robotics Shadow MJCF (envs/assets/hand/reach.xml); same sets as the built-in shadow spec, joint
  names in the gym numbering (robot0:FFJ0 = distal).
root: palm
importer:
  strip_prefix: 'robot0:'
  geom_groups: [4]
surface: {density: 12000, min_per_primitive: 8}
collision_ignore:
- [palm, lfproximal]
- [lfmetacarpal, rfproximal]
anchors:
  grasp:
  - link: palm
    xyz: &id002 [0.001, -0.0111, 0.018]
  - link: palm
    xyz: &id003 [0.011, -0.0111, 0.018]
  - link: palm
    xyz: &id004 [0.021, -0.0111, 0.018]
  - link: palm
    xyz: &id005 [0.001, -0.0111, 0.038]
  - link: palm
    xyz: &id006 [0.011, -0.0111, 0.038]
  - link: palm
    xyz: &id007 [0.021, -0.0111, 0.038]
  - link: palm
    xyz: &id008 [0.001, -0.0111, 0.058]
  - link: palm
    xyz: &id009 [0.011, -0.0111, 0.058]
  - link: palm
    xyz: &id010 [0.021, -0.0111, 0.058]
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
      from: &id001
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
      from: *id001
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
      from: *id001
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
  xyz: *id002
  normal: [0, -1, 0]
- link: palm
  xyz: *id003
  normal: [0, -1, 0]
- link: palm
  xyz: *id004
  normal: [0, -1, 0]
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
flexion: {FFJ2: 1, FFJ1: 1, FFJ0: 1, MFJ2: 1, MFJ1: 1, MFJ0: 1, RFJ2: 1, RFJ1: 1, RFJ0: 1, LFJ2: 1, LFJ1: 1, LFJ0: 1, THJ3: 1, THJ1: -1, THJ0: -1}
