"""ROS 2 message definitions (``ros2msg`` schema texts) of every type a log holds.

The texts are the ones rosbag2 writes (dependencies appended after ``=`` * 80
separators, ``MSG: pkg/Type`` headers; each type's own fields here, followed by its
dependency blocks, each block written once), generated with ``rosbags.typesys``
(``generate_msgdef``) and kept here as text so that writing a log does not
import rosbags (start-up time); ``tests/logs/test_logs_schemas.py`` checks that
each equals what the ROS 2 Humble and Jazzy typestores generate. Plus the
project's own ``hri_msgs/msg/TargetObservation`` and ``hri_msgs/msg/ControlStatus``
(tested to parse and regenerate the same with rosbags).
"""

from __future__ import annotations

SEP = "=" * 80


def _dep(name: str, fields: str) -> str:
    """One dependency block of a ros2msg text: the separator, ``MSG: name``, its fields."""
    return f"{SEP}\nMSG: {name}\n{fields}"


#: The dependency blocks of every type with a ``std_msgs/Header``: the Header, then
#: the ``builtin_interfaces/Time`` of its stamp (rosbag2's order: depth first).
_HEADER_DEPS = (_dep("std_msgs/Header", "builtin_interfaces/Time stamp\nstring frame_id\n")
                + _dep("builtin_interfaces/Time", "int32 sec\nuint32 nanosec\n"))
_POINT_DEP = _dep("geometry_msgs/Point", "float64 x\nfloat64 y\nfloat64 z\n")
_QUATERNION_DEP = _dep("geometry_msgs/Quaternion", "float64 x\nfloat64 y\nfloat64 z\nfloat64 w\n")
#: A ``geometry_msgs/Pose``, then its Point and Quaternion.
_POSE_DEPS = (_dep("geometry_msgs/Pose",
                   "geometry_msgs/Point position\ngeometry_msgs/Quaternion orientation\n")
              + _POINT_DEP + _QUATERNION_DEP)
_TRANSFORM_STAMPED_DEP = _dep("geometry_msgs/TransformStamped", "std_msgs/Header header\n"
                              "string child_frame_id\ngeometry_msgs/Transform transform\n")
_TRANSFORM_DEP = _dep("geometry_msgs/Transform", "geometry_msgs/Vector3 translation\n"
                      "geometry_msgs/Quaternion rotation\n")
_VECTOR3_DEP = _dep("geometry_msgs/Vector3", "float64 x\nfloat64 y\nfloat64 z\n")
_ROI_DEP = _dep("sensor_msgs/RegionOfInterest", "uint32 x_offset\nuint32 y_offset\n"
                "uint32 height\nuint32 width\nbool do_rectify\n")
_POINT_FIELD_DEP = _dep("sensor_msgs/PointField", "uint8 INT8=1\nuint8 UINT8=2\nuint8 INT16=3\n"
                        "uint8 UINT16=4\nuint8 INT32=5\nuint8 UINT32=6\nuint8 FLOAT32=7\n"
                        "uint8 FLOAT64=8\nstring name\nuint32 offset\nuint8 datatype\n"
                        "uint32 count\n")

IMAGE = "sensor_msgs/msg/Image"

_IMAGE_TEXT = """\
std_msgs/Header header
uint32 height
uint32 width
string encoding
uint8 is_bigendian
uint32 step
uint8[] data
""" + _HEADER_DEPS

CAMERA_INFO = "sensor_msgs/msg/CameraInfo"

_CAMERA_INFO_TEXT = """\
std_msgs/Header header
uint32 height
uint32 width
string distortion_model
float64[] d
float64[9] k
float64[9] r
float64[12] p
uint32 binning_x
uint32 binning_y
sensor_msgs/RegionOfInterest roi
""" + _HEADER_DEPS + _ROI_DEP

JOINT_STATE = "sensor_msgs/msg/JointState"

_JOINT_STATE_TEXT = """\
std_msgs/Header header
string[] name
float64[] position
float64[] velocity
float64[] effort
""" + _HEADER_DEPS

TF_MESSAGE = "tf2_msgs/msg/TFMessage"

_TF_MESSAGE_TEXT = """\
geometry_msgs/TransformStamped[] transforms
""" + _TRANSFORM_STAMPED_DEP + _HEADER_DEPS + _TRANSFORM_DEP + _VECTOR3_DEP + _QUATERNION_DEP

POSE_STAMPED = "geometry_msgs/msg/PoseStamped"

_POSE_STAMPED_TEXT = """\
std_msgs/Header header
geometry_msgs/Pose pose
""" + _HEADER_DEPS + _POSE_DEPS

POSE_ARRAY = "geometry_msgs/msg/PoseArray"

_POSE_ARRAY_TEXT = """\
std_msgs/Header header
geometry_msgs/Pose[] poses
""" + _HEADER_DEPS + _POSE_DEPS

POINT_CLOUD2 = "sensor_msgs/msg/PointCloud2"

_POINT_CLOUD2_TEXT = """\
std_msgs/Header header
uint32 height
uint32 width
sensor_msgs/PointField[] fields
bool is_bigendian
uint32 point_step
uint32 row_step
uint8[] data
bool is_dense
""" + _HEADER_DEPS + _POINT_FIELD_DEP
TARGET_OBSERVATION = "hri_msgs/msg/TargetObservation"

_TARGET_OBSERVATION_TEXT = """\
# Calibration target seen in one image (hri project type, see docs/log-format.md).
# valid: the target was detected; reason: why not (empty when valid).
# u, v: centroid of the target's pixels (px, pixel centres at integers);
# area: number of target pixels (px^2); position: target centre in the header's
# optical frame (m), meaningful only when has_position is true.
std_msgs/Header header
bool valid
string reason
float64 u
float64 v
float64 area
bool has_position
geometry_msgs/Point position
""" + _HEADER_DEPS + _POINT_DEP

STRING = "std_msgs/msg/String"

_STRING_TEXT = """\
string data
"""

CONTROL_STATUS = "hri_msgs/msg/ControlStatus"

_CONTROL_STATUS_TEXT = """\
# One control cycle of a replay (hri project type, see docs/log-format.md).
# Distances in m, NaN when not measured (no obstacle point, no ground truth).
# d_min_cloud_m: smallest link clearance from the cloud (eta - link radius, over the
# link segments), the null-space repulsion acts below eta_lim_m; eta_min_m: smallest
# link-axis distance eta; d_ee_cloud_m: end effector to the nearest obstacle point,
# the end-effector repulsion acts below rho_m; d_min_truth_m: true robot-obstacle
# distance (latest 20 Hz ground-truth sample); position_error_m: |e_p|;
# orientation_error_rad: 2 asin |e_o|; beta_rad, gamma_rad: Algorithm I's angles (NaN
# when it did not run); velocity_scale: the factor u was scaled by (1: none).
# status: the cycle's flag mask (hri_tools.control.status.Status), one bool per flag.
# qdot_cmd: commanded joint velocities u, one per name of joint_names (the controlled
# chain's joints) in that order: rad/s for a revolute joint, m/s for a prismatic one
# (the one field whose name carries no unit: a joint's unit is its type's).
# clearance_m: eta - radius per link segment, one per name of segment_names.
std_msgs/Header header
float64 tau_s
float64 d_min_cloud_m
float64 eta_min_m
float64 d_ee_cloud_m
float64 d_min_truth_m
float64 rho_m
float64 eta_lim_m
float64 position_error_m
float64 orientation_error_rad
float64 beta_rad
float64 gamma_rad
float64 manipulability
float64 velocity_scale
int32 waypoint
uint32 status
bool near_joint_limit
bool link_obstacle
bool ee_obstacle
bool regulating
bool direction_changed
bool velocity_scaled
bool joint_bound
bool waypoint_reached
bool singular_stop
bool invalid_value
string[] joint_names
float64[] qdot_cmd
string[] segment_names
float64[] clearance_m
""" + _HEADER_DEPS

#: ros2msg schema text of each message type, by type name.
SCHEMAS: dict[str, str] = {
    IMAGE: _IMAGE_TEXT,
    CAMERA_INFO: _CAMERA_INFO_TEXT,
    JOINT_STATE: _JOINT_STATE_TEXT,
    TF_MESSAGE: _TF_MESSAGE_TEXT,
    POSE_STAMPED: _POSE_STAMPED_TEXT,
    POSE_ARRAY: _POSE_ARRAY_TEXT,
    POINT_CLOUD2: _POINT_CLOUD2_TEXT,
    TARGET_OBSERVATION: _TARGET_OBSERVATION_TEXT,
    STRING: _STRING_TEXT,
    CONTROL_STATUS: _CONTROL_STATUS_TEXT,
}

SCHEMA_ENCODING = "ros2msg"
MESSAGE_ENCODING = "cdr"
PROFILE = "ros2"

# Topics of the log format (docs/log-format.md).
DEPTH_TOPIC = "/camera/depth/image_raw"
DEPTH_INFO_TOPIC = "/camera/depth/camera_info"
RGB_TOPIC = "/camera/rgb/image_raw"
RGB_INFO_TOPIC = "/camera/rgb/camera_info"
JOINT_STATES_TOPIC = "/joint_states"
TF_TOPIC = "/tf"
TF_STATIC_TOPIC = "/tf_static"
GT_CAMERA_POSE_TOPIC = "/ground_truth/camera_pose"
GT_RGB_CAMERA_POSE_TOPIC = "/ground_truth/rgb_camera_pose"
GT_LABELS_TOPIC = "/ground_truth/labels"
GT_OBSTACLES_TOPIC = "/ground_truth/obstacles"
TARGET_TOPIC = "/calibration/target"
ROBOT_DESCRIPTION_TOPIC = "/robot_description"
#: Latched topics (transient local, as robot_state_publisher's): a topic is latched when
#: its name ends with one of these (``/avoidance/tf_static`` too).
LATCHED_TOPICS = (TF_STATIC_TOPIC, ROBOT_DESCRIPTION_TOPIC)

DEPTH_FRAME = "camera_depth_optical_frame"
RGB_FRAME = "camera_rgb_optical_frame"
BASE_FRAME = "base_link"

#: Name of the MCAP metadata record with the log's string map; its format version.
METADATA_NAME = "hri"
FORMAT_VERSION = "1"
#: Metadata record written by ``LogWriter.close`` (``status``: complete|interrupted|failed).
STATUS_METADATA_NAME = "hri_recording"

#: Channel metadata of a latched topic (``/robot_description``, ``/tf_static``): the
#: ``offered_qos_profiles`` rosbag2's MCAP storage (Humble) writes for a publisher with
#: robot_state_publisher's QoS: keep last (1), depth 1, reliable (1), transient local (1),
#: automatic liveliness (1), infinite deadline, lifespan and lease (rmw's 2^63 - 1 ns).
LATCHED_QOS = {"offered_qos_profiles": (
    "- history: 1\n  depth: 1\n  reliability: 1\n  durability: 1\n"
    "  deadline:\n    sec: 9223372036\n    nsec: 854775807\n"
    "  lifespan:\n    sec: 9223372036\n    nsec: 854775807\n"
    "  liveliness: 1\n"
    "  liveliness_lease_duration:\n    sec: 9223372036\n    nsec: 854775807\n"
    "  avoid_ros_namespace_conventions: false")}

#: Image encodings: name -> (numpy dtype, channels).
IMAGE_ENCODINGS: dict[str, tuple[str, int]] = {
    "16UC1": ("<u2", 1),
    "mono16": ("<u2", 1),
    "32FC1": ("<f4", 1),
    "mono8": ("u1", 1),
    "8UC1": ("u1", 1),
    "rgb8": ("u1", 3),
    "bgr8": ("u1", 3),
    "rgba8": ("u1", 4),
    "bgra8": ("u1", 4),
}


def camera_info_topic(image_topic: str) -> str:
    """The ``camera_info`` sibling of an image topic: ``/a/b/image_raw`` -> ``/a/b/camera_info``."""
    head, _, _ = image_topic.rpartition("/")
    return f"{head}/camera_info"
