# Desk / hand stapler. Sizes are the oriented bounding box's largest extent [m].
name: stapler
scale_range: [0.10, 0.20]
scale_range_reason: >-
  Mini staplers are ~0.10 m long, standard full-strip desk staplers 0.15-0.20 m; longer (long-reach) staplers are
  not hand-held.
parts:
  functional: pad
  grasp: base
  other: [arm, hinge, anvil]
functional_faces: "faces of the press pad on the front of the top arm whose outward normal is within 45 deg of up"
functional_finger: thumb
functional_finger_reason: >-
  Held in one hand, palm and fingers cradle the base from the side and below and the thumb presses the pad on the
  top arm down towards the base (the strongest single digit, opposing the fingers). The four fingers cannot reach
  the top of the arm while also holding the base.
axes:
  gf: "area-weighted centroid of GRASP faces -> area-weighted centroid of FUNCTIONAL faces, normalised"
  fa: "area-weighted mean of the inward normals (-n) of FUNCTIONAL faces, normalised: the direction the finger pushes"
ingest:                     # defaults of `adfg-warp assets ingest` (docs/objects.md)
  file_size_mb: null        # off: a mesh of any size is kept (the paper's window: --file-size-mb 1:10)
  face_count: [4, 2000000]  # after cleaning; 4 = a tetrahedron
generate:
  face_count: [2000, 20000]
