# A shorter six-axis test (issue 14), layered over configs/validation.yaml:
#   adfg-warp validate FILE.h5 --collider sdf --config configs/validation_fast.yaml
# Twice the physics step, so the same seconds of settling and pushing take about half the steps (303 instead of
# 600: 75 settle steps, six phases of 38). Not the default. docs/validation.md ("A shorter test", in "The sdf
# collider") gives its verdict agreement with the default test against the test's own noise floor, and
# docs/performance.md ("Issue 14: a shorter test") its time.
six_axis:
  dt: 0.004                 # physics step [s] (default 0.002)
