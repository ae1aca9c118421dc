"""The robot executor: perceive → ICP pose → grasp candidates → +0.2 rad → grasp → lift → hold, through a
:class:`~adfg_warp.executor.driver.RobotDriver` (Newton simulation, MCAP replay or a lab's hardware), every run
logged to MCAP with Foxglove's schemas (docs/executor.md)."""
