"""The ``platform_controller``  node (placeholder until its capability lands)."""
from rclpy.node import Node

from mm_common.ros.node_main import main_for


class PlatformControllerNode(Node):
    """Starts, declares its parameters and shuts down cleanly."""

    def __init__(self, **kwargs):
        super().__init__('platform_controller', **kwargs)


main = main_for(PlatformControllerNode)
