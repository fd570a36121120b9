"""A ROS message as nested plain values, to compare what different readers (rclpy, mcap_ros2,
rosbags) give back for one recorded message. Importable from every test (``tests/`` is on
sys.path through its conftest)."""


def message_values(m):
    """A message as nested plain values (comparable across the readers' message classes)."""
    if hasattr(m, 'get_fields_and_field_types'):
        names = list(m.get_fields_and_field_types())
    elif hasattr(m, '__dataclass_fields__'):      # rosbags; its constants (upper case) skipped
        import dataclasses
        names = [f.name for f in dataclasses.fields(m)
                 if f.name != '__msgtype__' and not f.name.isupper()]
    elif hasattr(m, '__slots__'):
        names = [s.lstrip('_') for s in m.__slots__]
    else:
        if isinstance(m, (bytes, bytearray)):      # uint8[]/byte[]: bytes in mcap_ros2
            return list(m)
        if hasattr(m, 'tolist'):
            return m.tolist()
        if isinstance(m, (list, tuple)):
            return [message_values(x) for x in m]
        return m
    return {n: message_values(getattr(m, n)) for n in names}
