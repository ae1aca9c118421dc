# Cordless drill/driver. Sizes are the oriented bounding box's largest extent [m] (see docs/objects.md).
name: drill
scale_range: [0.15, 0.30]
scale_range_reason: >-
  Compact 12 V drivers are ~0.15 m long (nose to tail) or tall (top of body to battery base); 18 V hammer drills
  with a side-mounted large battery reach ~0.28-0.30 m. Below 0.15 m the handle is shorter than a robot palm.
parts:
  functional: trigger
  grasp: handle
  other: [body, chuck, bit, battery, foot, switch]
functional_faces: "trigger faces whose outward normal is within 60 deg of the handle's forward axis (the pull face)"
functional_finger: index
functional_finger_reason: >-
  The trigger sits on the front of the handle just below the body; a power grasp wraps palm, middle, ring and
  little finger around the handle and the index pad pulls the trigger backwards, as a person does.
axes:
  gf: "area-weighted centroid of GRASP faces -> area-weighted centroid of FUNCTIONAL faces, normalised"
  fa: "area-weighted mean of the inward normals (-n) of FUNCTIONAL faces, normalised: the direction the finger pushes"
ingest:                     # defaults of `adfg-warp assets ingest` (docs/objects.md)
  file_size_mb: null        # off: a mesh of any size is kept (the paper's window: --file-size-mb 1:10)
  face_count: [4, 2000000]  # after cleaning; 4 = a tetrahedron
generate:
  face_count: [2000, 20000]
