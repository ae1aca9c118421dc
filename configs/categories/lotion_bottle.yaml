# Pump dispenser bottle (lotion, soap). Sizes are the oriented bounding box's largest extent [m].
name: lotion_bottle
scale_range: [0.12, 0.25]
scale_range_reason: >-
  100-200 ml pump bottles stand ~0.12-0.16 m including the pump head, 300-500 ml ~0.18-0.22 m, 1 l bottles ~0.25 m.
parts:
  functional: pump_head
  grasp: body
  other: [shoulder, collar, stem, spout]
functional_faces: "pump-head faces whose outward normal is within 50 deg of up (the actuator top)"
functional_finger: thumb
functional_finger_reason: >-
  One-handed dispensing holds the upper body in a wrap grasp and presses the actuator down with the thumb from
  above (the lighter / syringe grip); the thumb is the only digit that can push along the bottle axis while the
  palm and fingers keep the wrap. GF and FA are nearly anti-parallel for this category, so an initialiser must
  sample the roll about GF instead of deriving it from FA.
axes:
  gf: "area-weighted centroid of GRASP faces -> area-weighted centroid of FUNCTIONAL faces, normalised"
  fa: "area-weighted mean of the inward normals (-n) of FUNCTIONAL faces, normalised: the direction the finger pushes"
ingest:                     # defaults of `adfg-warp assets ingest` (docs/objects.md)
  file_size_mb: null        # off: a mesh of any size is kept (the paper's window: --file-size-mb 1:10)
  face_count: [4, 2000000]  # after cleaning; 4 = a tetrahedron
generate:
  face_count: [2000, 20000]
