"""The ``cart_pusher``  node (placeholder until its capability lands)."""
from rclpy.node import Node

from mm_common.ros.node_main import main_for


class CartPusherNode(Node):
    """Starts, declares its parameters and shuts down cleanly."""

    def __init__(self, **kwargs):
        super().__init__('cart_pusher', **kwargs)


main = main_for(CartPusherNode)
