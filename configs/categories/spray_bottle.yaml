# Trigger spray bottle. Sizes are the oriented bounding box's largest extent [m] (the height, sprayer included).
name: spray_bottle
scale_range: [0.15, 0.30]
scale_range_reason: >-
  100 ml travel sprayers stand ~0.15 m with the trigger head, 500 ml household cleaners ~0.25 m, 750 ml-1 l
  bottles ~0.30 m.
parts:
  functional: trigger
  grasp: neck_and_shroud
  other: [body, nozzle]
functional_faces: "trigger faces whose outward normal is within 60 deg of the nozzle direction (the pull face)"
functional_finger: index
functional_finger_reason: >-
  The hand holds the sprayer by its neck and shroud (palm behind, thumb and little fingers around) and the index
  pad pulls the trigger back towards the neck, as a person does.
axes:
  gf: "area-weighted centroid of GRASP faces -> area-weighted centroid of FUNCTIONAL faces, normalised"
  fa: "area-weighted mean of the inward normals (-n) of FUNCTIONAL faces, normalised: the direction the finger pushes"
ingest:                     # defaults of `adfg-warp assets ingest` (docs/objects.md)
  file_size_mb: null        # off: a mesh of any size is kept (the paper's window: --file-size-mb 1:10)
  face_count: [4, 2000000]  # after cleaning; 4 = a tetrahedron
generate:
  face_count: [2000, 20000]
