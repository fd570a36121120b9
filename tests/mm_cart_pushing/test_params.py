"""CartPusherParams: defaults are the simulated cart, with the yaw inertia's point named."""
import pytest

from mm_cart_pushing.cart_model import CartModelParams
from mm_cart_pushing.params import CartPusherParams
from mm_common.errors import InvalidParameter
from mm_sim_bridge.model import SceneParams


def test_defaults_match_the_simulator():
    """I_c is 5.03 kg m^2 about the COM (SceneParams.cart_yaw_inertia_com), 13.94 about the axle."""
    p, scene = CartPusherParams(), SceneParams()
    assert p.cart_yaw_inertia_com_kgm2 == pytest.approx(scene.cart_yaw_inertia_com)
    assert p.cart_com_behind_axle_m == pytest.approx(-scene.cart_com_x_m)
    assert p.cart_yaw_inertia_axle_kgm2 == pytest.approx(13.94, abs=0.01)
    assert p.cart_model_params() == CartModelParams()


def test_bad_parameters_refused():
    """Non-positive values and a COM beyond the handle raise InvalidParameter."""
    with pytest.raises(InvalidParameter, match='cart_mass_kg'):
        CartPusherParams(cart_mass_kg=0.0)
    with pytest.raises(InvalidParameter, match='between'):
        CartPusherParams(cart_com_behind_axle_m=1.0)


def test_parameters_import_without_filterpy():
    """The node's parameters and the EKF's parameter dataclass (what the evaluation and the
    launch need) import without filterpy and scipy.stats (seconds of import); the filter itself
    loads filterpy on first use."""
    import subprocess
    import sys
    code = ('import sys, mm_cart_pushing.params, mm_cart_pushing.cart_ekf as e\n'
            'assert "filterpy" not in sys.modules and "scipy.stats" not in sys.modules\n'
            'import numpy as np\n'
            'e.CartEkf(np.zeros(5), np.eye(5) * 1e-4).predict(0.01, (1.0, 0.0))\n'
            'assert "filterpy" in sys.modules\n')
    p = subprocess.run([sys.executable, '-c', code], capture_output=True, text=True)
    assert p.returncode == 0, p.stderr
