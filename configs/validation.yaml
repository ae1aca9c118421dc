# Defaults of the validation stage (six-axis force test in Newton). docs/validation.md explains every value.
six_axis:
  dt: 0.002                 # physics step [s]
  settle_time: 0.3          # fingers close and press (squeeze below), no external force [s]
  phase_time: 0.15          # each of the six 10 N phases (+x, -x, +y, -y, +z, -z) [s]
  force: 10.0               # push on the object's centre of mass [N]
  force_frame: object       # object: axes of the object's canonical frame at the settled pose; world: wrist frame
  max_displacement: 0.02    # success: COM displacement from the settled pose below this at every phase end [m]
  max_rotation_deg: 15.0    # success: rotation from the settled pose below this at every phase end [deg]
  max_settle_displacement: 0.01 # success also needs the settle phase (closing, squeeze) to move the COM less [m]
  max_settle_rotation_deg: 10.0 # ... and to turn the object less than this from its grasp pose [deg]
  squeeze: contact          # settle targets: contact = each finger closed until it reaches the object, + squeeze_press;
                            # uniform = grasp + flex_extra (before session 9); balanced = per-grasp, forces cancel
  flex_extra: 0.5           # uniform: added to every inward-flexion joint target [rad] (ScaleADFG)
  squeeze_force: 160.0      # balanced: summed normal force of the driven contacts [N] (docs/validation.md)
  squeeze_force_min: 1.0    # balanced: smallest normal force of a driven contact [N]
  squeeze_max_offset: 0.5   # balanced: largest joint target offset; larger forces are scaled down together [rad]
  squeeze_contact_gap: 0.003 # balanced: a hand primitive this close to the object is a contact [m]
  squeeze_press: 0.2        # contact: added beyond where each finger reaches the object [rad]
  squeeze_close_max: 0.6    # contact: farthest a finger is closed looking for the object [rad]
  squeeze_ramp_time: 0.0    # closing ramp: targets move linearly to the closed ones over this time [s] (0: step)
  joint_ke: 5.0             # finger PD stiffness [N m/rad]
  joint_kd: 0.1             # finger PD damping [N m s/rad]
  joint_effort_limit: 10.0  # finger torque limit [N m]
  armature: 0.001           # joint armature [kg m^2]
  link_density: 1000.0      # hand link density for link masses [kg/m^3]
  object_mass: 1.0          # [kg]
  friction: 1.0             # Coulomb friction coefficient
  contact_gap: 0.002        # contact detection gap [m]
  solver_iterations: 20
  ls_iterations: 30
  cone: elliptic
  impratio: 10.0
  njmax: 1600               # constraint rows per world (elliptic cones: 3 per contact, + limits)
  nconmax: 400              # contacts per world, at least (a hand around a mesh object makes ~200; the sdf collider
                            # raises it to 16 per hand shape where a hand has more, with njmax in the same ratio)
  func_force_threshold: 0.5 # SR_func: functional finger force on the functional part [N]
  func_contact_radius: 0.003 # a contact within this of a functional surface sample counts as functional [m]
  func_sample_every: 5      # contact-force samples every N steps in the second half of settling
  collider_max_faces: 0     # object collision mesh decimated to at most this many faces (0: the full mesh)
  triangle_pairs_per_world: 16384 # narrow-phase triangle pairs budgeted per world (contact_probe measures it)
  deterministic: true       # bit-identical results whatever the batch; caps worlds per simulation at 2^20 / the above
  worlds_per_batch: 16      # worlds per simulation on the CPU (results do not depend on it; progress per batch)
  worlds_per_batch_cuda: 2048 # and on a CUDA device; both capped by the deterministic triangle-pair budget (63 here)
  cuda_graph: true          # on CUDA, replay each step (collide + solve) as a captured CUDA graph
  collider: mesh            # contact model: mesh = Newton's collision pipeline, hand primitives against every triangle
  stop_decided: false       # skip decided grasps (sdf: no contacts; the simulation ends once all are); same verdicts
record:
  fps: 60                   # frames per second of the recorded stage
