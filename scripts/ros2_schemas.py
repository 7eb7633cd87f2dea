"""ROS 2 message definitions (``.msg`` text) for the recordings of :mod:`scripts.recording`.

An MCAP file with the ``ros2msg`` schema encoding carries each message type's definition
followed by every type it uses, each after a line of 80 ``=`` and ``MSG: pkg/Type``; Foxglove
and ``ros2 bag`` decode the CDR payloads with them. The fields are those of ROS 2 Humble's
``builtin_interfaces``, ``std_msgs``, ``geometry_msgs``, ``tf2_msgs``, ``nav_msgs``,
``sensor_msgs`` and ``visualization_msgs`` packages (constants and comments left out; nested
types written with their package so the text reads the same in any order).
"""

from __future__ import annotations

_DEFS = {
    "builtin_interfaces/Time": "int32 sec\nuint32 nanosec",
    "builtin_interfaces/Duration": "int32 sec\nuint32 nanosec",
    "std_msgs/Header": "builtin_interfaces/Time stamp\nstring frame_id",
    "std_msgs/ColorRGBA": "float32 r\nfloat32 g\nfloat32 b\nfloat32 a",
    "geometry_msgs/Vector3": "float64 x\nfloat64 y\nfloat64 z",
    "geometry_msgs/Point": "float64 x\nfloat64 y\nfloat64 z",
    "geometry_msgs/Quaternion": "float64 x\nfloat64 y\nfloat64 z\nfloat64 w",
    "geometry_msgs/Pose": "geometry_msgs/Point position\ngeometry_msgs/Quaternion orientation",
    "geometry_msgs/PoseStamped": "std_msgs/Header header\ngeometry_msgs/Pose pose",
    "geometry_msgs/Transform": "geometry_msgs/Vector3 translation\ngeometry_msgs/Quaternion rotation",
    "geometry_msgs/TransformStamped": (
        "std_msgs/Header header\nstring child_frame_id\ngeometry_msgs/Transform transform"
    ),
    "tf2_msgs/TFMessage": "geometry_msgs/TransformStamped[] transforms",
    "nav_msgs/MapMetaData": (
        "builtin_interfaces/Time map_load_time\nfloat32 resolution\nuint32 width\n"
        "uint32 height\ngeometry_msgs/Pose origin"
    ),
    "nav_msgs/OccupancyGrid": "std_msgs/Header header\nnav_msgs/MapMetaData info\nint8[] data",
    "nav_msgs/Path": "std_msgs/Header header\ngeometry_msgs/PoseStamped[] poses",
    "sensor_msgs/CompressedImage": "std_msgs/Header header\nstring format\nuint8[] data",
    "visualization_msgs/UVCoordinate": "float32 u\nfloat32 v",
    "visualization_msgs/MeshFile": "string filename\nuint8[] data",
    "visualization_msgs/Marker": (
        "std_msgs/Header header\nstring ns\nint32 id\nint32 type\nint32 action\n"
        "geometry_msgs/Pose pose\ngeometry_msgs/Vector3 scale\nstd_msgs/ColorRGBA color\n"
        "builtin_interfaces/Duration lifetime\nbool frame_locked\ngeometry_msgs/Point[] points\n"
        "std_msgs/ColorRGBA[] colors\nstring texture_resource\nsensor_msgs/CompressedImage texture\n"
        "visualization_msgs/UVCoordinate[] uv_coordinates\nstring text\nstring mesh_resource\n"
        "visualization_msgs/MeshFile mesh_file\nbool mesh_use_embedded_materials"
    ),
    "visualization_msgs/MarkerArray": "visualization_msgs/Marker[] markers",
}

#: visualization_msgs/Marker constants used here
MARKER_SPHERE = 2
MARKER_ADD = 0


def _uses(name: str) -> list[str]:
    return [line.split()[0].removesuffix("[]") for line in _DEFS[name].splitlines() if "/" in line.split()[0]]


def msgdef(name: str) -> str:
    """The concatenated definition of ``name`` and every type it uses (depth-first, once each)."""
    order: list[str] = []

    def visit(n: str) -> None:
        for dep in _uses(n):
            if dep not in order:
                order.append(dep)
                visit(dep)

    visit(name)
    sep = "=" * 80
    return "\n".join([_DEFS[name]] + [f"{sep}\nMSG: {dep}\n{_DEFS[dep]}" for dep in order]) + "\n"
