# Importer anchor YAML for the MuJoCo Menagerie Allegro right hand (wonik_allegro/right_hand.xml), used by
#   adfg-warp hands import right_hand.xml --anchors allegro_menagerie_anchors.yaml --out allegro_imported.yaml
# Points are in the MJCF body frames (identical to the built-in allegro link frames). Collision geoms are the ones
# with contype/conaffinity set (Menagerie's group-3 boxes and capsules); the visual meshes are not colliders.
name: allegro_menagerie
description: Anchors for importing the MuJoCo Menagerie Allegro right hand MJCF (wonik_allegro right_hand.xml); same sets as the built-in allegro
  spec.
root: palm
surface: {density: 8000, min_per_primitive: 8}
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
