"""Headless rendering of the scene (MUJOCO_GL=egl)."""
import numpy as np
import pytest

from mm_sim_bridge.params import SimBridgeParams
from mm_sim_bridge.simulation import Simulation


def test_headless_frame_shows_the_robot(tmp_path):
    """An offscreen frame has the requested size and is not blank; PNG frames are written."""
    render = pytest.importorskip('mm_sim_bridge.render')
    sim = Simulation(SimBridgeParams(cart_enabled=True, initial_cart_pose=(1.8, -0.15, 0.0)))
    try:
        r = render.SceneRenderer(sim, width=320, height=240)
    except Exception as exc:  # noqa: BLE001 - no GL on this machine
        pytest.skip(f'no offscreen GL: {exc}')
    img = r.render(sim)
    assert img.shape == (240, 320, 3) and img.dtype == np.uint8
    assert img.std() > 10.0                      # not a uniform image
    writer = render.FrameWriter(sim, tmp_path, rate_hz=50.0, width=160, height=120)
    for _ in range(41):
        writer.maybe_write()
        sim.step()
    assert len(writer.written) == 3              # steps 0, 20, 40
    assert all(p.stat().st_size > 1000 for p in writer.written)
    render.save_gif([img, img], tmp_path / 'a.gif')
    assert (tmp_path / 'a.gif').exists()
    r.close()
