# Hand-held torch with a side switch. Sizes are the oriented bounding box's largest extent [m].
name: flashlight
scale_range: [0.10, 0.25]
scale_range_reason: >-
  Every-day-carry lights are 0.10-0.14 m long, 2-cell tactical lights ~0.15-0.17 m, 2xD-cell aluminium lights
  ~0.25 m. Penlights shorter than 0.10 m leave no room for a hand plus a thumb on the switch.
parts:
  functional: button
  grasp: body
  other: [head, bezel, tail, clip, boot]
functional_faces: "button faces whose outward normal is within 45 deg of the radial direction through the button (its cap)"
functional_finger: thumb
functional_finger_reason: >-
  A side switch is pressed by the thumb: the four fingers and the palm wrap the tube in a power grasp, and the
  thumb lies along the tube, pad on the switch, pushing towards the tube axis. The index finger would have to
  leave the wrap to reach a switch that faces away from the fingers; set functional_finger: index to try it.
axes:
  gf: "area-weighted centroid of GRASP faces -> area-weighted centroid of FUNCTIONAL faces, normalised"
  fa: "area-weighted mean of the inward normals (-n) of FUNCTIONAL faces, normalised: the direction the finger pushes"
ingest:                     # defaults of `adfg-warp assets ingest` (docs/objects.md)
  file_size_mb: null        # off: a mesh of any size is kept (the paper's window: --file-size-mb 1:10)
  face_count: [4, 2000000]  # after cleaning; 4 = a tetrahedron
generate:
  face_count: [2000, 20000]
