"""The ``cart_pusher`` node: placeholder until the cart-pushing capability (Ch. 6) lands.

It declares and validates its parameters (:class:`CartPusherParams`), starts and shuts down
cleanly, and claims nothing more: no estimate or wrench target is published yet.
"""
from rclpy.node import Node

from mm_common.ros.node_main import main_for
from mm_common.ros.params import ParameterSnapshot

from .params import CartPusherParams


class CartPusherNode(Node):
    """Declares the cart model parameters; no estimation or planning yet."""

    def __init__(self, **kwargs):
        super().__init__('cart_pusher', **kwargs)
        self.params = ParameterSnapshot(self, CartPusherParams)
        self.get_logger().info('cart_pusher: placeholder (parameters declared; the EKF and '
                               'force planning of Ch. 6 are not implemented yet)')


main = main_for(CartPusherNode)
