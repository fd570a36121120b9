"""Headless pictures of the scene (``MUJOCO_GL=egl``, or osmesa): PNG frames and a short GIF.

Used by the bridge (parameters ``render_dir``, ``render_rate_hz``) and directly by scripts::

    from mm_sim_bridge.render import SceneRenderer
    r = SceneRenderer(sim)
    r.save_png(sim, 'scene.png')

Rendering is slow (software GL: tens to hundreds of ms a frame), so frames are taken at a low
sim-time rate; in lockstep this only stretches wall time, it never changes the physics.
"""
from __future__ import annotations

import os
from pathlib import Path

import mujoco
import numpy as np


class SceneRenderer:
    """An offscreen renderer with a free camera that follows the base.

    Args:
        sim: the :class:`mm_sim_bridge.simulation.Simulation` to draw.
        width, height: image size [px] (at most the model's offscreen buffer, 1280 x 720).
        distance_m, azimuth_deg, elevation_deg: the camera around the base.
    """

    def __init__(self, sim, width: int = 640, height: int = 480, distance_m: float = 4.0,
                 azimuth_deg: float = 135.0, elevation_deg: float = -25.0):
        os.environ.setdefault('MUJOCO_GL', 'egl')
        self._renderer = mujoco.Renderer(sim.model, height, width)
        self.camera = mujoco.MjvCamera()
        self.camera.type = mujoco.mjtCamera.mjCAMERA_FREE
        self.camera.distance = distance_m
        self.camera.azimuth = azimuth_deg
        self.camera.elevation = elevation_deg
        self.option = mujoco.MjvOption()
        for g in range(6):
            self.option.geomgroup[g] = 1 if g in (0, 1, 2) else 0

    def render(self, sim) -> np.ndarray:
        """One RGB frame (height, width, 3) uint8, camera looking at the base (and cart)."""
        x, y, _ = sim.base_pose()
        look = np.array([x, y, 0.6])
        if sim.has_cart:
            cx, cy, _ = sim.cart_pose()
            look[:2] = 0.5 * (look[:2] + np.array([cx, cy]))
        self.camera.lookat[:] = look
        self._renderer.update_scene(sim.data, camera=self.camera, scene_option=self.option)
        return self._renderer.render().copy()

    def save_png(self, sim, path) -> Path:
        """Render and write a PNG; returns the path."""
        from PIL import Image
        path = Path(path)
        path.parent.mkdir(parents=True, exist_ok=True)
        Image.fromarray(self.render(sim)).save(path)
        return path

    def close(self) -> None:
        self._renderer.close()


def save_gif(frames: list[np.ndarray], path, fps: float = 10.0) -> Path:
    """Write RGB frames as an animated GIF (a short video for the README)."""
    from PIL import Image
    path = Path(path)
    imgs = [Image.fromarray(f) for f in frames]
    imgs[0].save(path, save_all=True, append_images=imgs[1:], duration=int(1000 / fps), loop=0)
    return path


class FrameWriter:
    """Writes ``frame_<sim ms>.png`` into ``out_dir`` every ``1 / rate_hz`` sim seconds."""

    def __init__(self, sim, out_dir, rate_hz: float, **renderer_kw):
        self.sim = sim
        self.out_dir = Path(out_dir)
        self.out_dir.mkdir(parents=True, exist_ok=True)
        self.period_steps = max(1, int(round(1.0 / (rate_hz * sim.params.timestep_s))))
        self._renderer = None
        self._kw = renderer_kw
        self.written: list[Path] = []

    def maybe_write(self) -> Path | None:
        """Write a frame when one is due at the simulation's current step."""
        k = self.sim.step_count
        if k % self.period_steps:
            return None
        if self._renderer is None:  # create lazily, in the thread that renders
            self._renderer = SceneRenderer(self.sim, **self._kw)
        path = self._renderer.save_png(self.sim, self.out_dir / f'frame_{k:08d}.png')
        self.written.append(path)
        return path

    def close(self) -> None:
        """Release the GL context (call from the thread that rendered)."""
        if self._renderer is not None:
            self._renderer.close()
            self._renderer = None


def main(argv=None) -> int:
    """``python -m mm_sim_bridge.render OUT_DIR [--cart] [--seconds S]``: a demo clip of the scene."""
    import argparse
    from .params import SimBridgeParams
    from .simulation import Simulation
    ap = argparse.ArgumentParser(description=main.__doc__)
    ap.add_argument('out_dir')
    ap.add_argument('--seconds', type=float, default=3.0)
    ap.add_argument('--fps', type=float, default=10.0)
    args = ap.parse_args(argv)
    ev = ('[{t: 0.0, action: place_obstacle, name: block, x: 1.6, y: 0.0, size: [0.3, 0.6, 0.6], '
          'frame: base}, {t: 0.1, action: grasp, engage: true}]')
    sim0 = Simulation(SimBridgeParams())
    tool = sim0.ee_pose()[0]
    sim = Simulation(SimBridgeParams(cart_enabled=True, events=ev,
                                     initial_cart_pose=(tool[0] + 0.89, tool[1], 0.0)))
    r = SceneRenderer(sim)
    frames = []
    per = int(round(1.0 / (args.fps * sim.params.timestep_s)))
    out = Path(args.out_dir)
    out.mkdir(parents=True, exist_ok=True)
    while sim.time < args.seconds:
        if sim.step_count % per == 0:
            frames.append(r.render(sim))
        if sim.step_count % 10 == 0:
            sim.set_cmd_vel(0.25, 0.0, 0.0)
        sim.step()
    from PIL import Image
    Image.fromarray(frames[0]).save(out / 'scene.png')
    save_gif(frames, out / 'scene.gif', args.fps)
    print(f'wrote {out / "scene.png"} and {out / "scene.gif"} ({len(frames)} frames)')
    return 0


if __name__ == '__main__':
    raise SystemExit(main())
