"""Recording a six-axis simulation as a time-sampled USD stage (Newton's ViewerUSD) that usdview can play."""

from __future__ import annotations

from pathlib import Path


class UsdRecorder:
    """Callable ``recorder(model, state, time)`` for :func:`~adfg_warp.validation.six_axis.validate_grasps`.

    Writes one frame every ``every`` physics steps (``every = round(1 / (fps · dt))``) to ``path``; call
    :meth:`close` at the end to save the stage.
    """

    def __init__(self, path: str | Path, *, fps: int, dt: float):
        self.path = Path(path)
        self.fps = int(fps)
        self.every = max(1, int(round(1.0 / (self.fps * dt))))
        self.frames = 0
        self._viewer = None
        self._model = None

    def __call__(self, model, state, time: float) -> None:
        if self._viewer is None:
            from newton.viewer import ViewerUSD

            self.path.parent.mkdir(parents=True, exist_ok=True)
            self._viewer = ViewerUSD(str(self.path), fps=self.fps, up_axis="Z", num_frames=None)
            self._viewer.set_model(model)
            self._model = model
        self._viewer.begin_frame(time)
        self._viewer.log_state(state)
        self._viewer.end_frame()
        self.frames += 1

    def close(self) -> None:
        if self._viewer is not None:
            self._viewer.close()
            self._viewer = None
