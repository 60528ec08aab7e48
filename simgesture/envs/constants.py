"""Every MJCF name used from Python, in one place."""

from simgesture.vocabulary import Vehicle

# Vehicle models (relative to assets/) and the name each is attached under: its vehicle's.
QUADROTOR_XML = ("quadrotor", "quadrotor.xml")
ROVER_XML = ("rover", "rover.xml")
QUADROTOR = Vehicle.QUADROTOR
ROVER = Vehicle.ROVER

# Inside a vehicle model (prefixed with "<vehicle>/" once attached).
ROOT_JOINT = "root"
BASE_BODY = "base"  # the body that carries the vehicle's geoms
ACCELEROMETER = "imu_acc"
ONBOARD_CAMERA = "onboard"
CHASE_CAMERA = "chase"
HOVER_KEY = "hover"  # quadrotor keyframe
ROVER_WHEEL_JOINTS = ("wheel_left", "wheel_right")

# Scene pieces.
FLOOR = "floor"
WALL_PREFIX = "wall_"
OBSTACLE_PREFIX = "obstacle_"
GOAL_PREFIX = "goal_"
PAD_PREFIX = "pad_"
GEOFENCE = "geofence"

# Static bodies grouping scene geoms, and the contact sensors that watch them (in this order).
GROUND_BODY = "ground"  # floor and landing pads
SOLID_BODY = "solid"  # obstacles and boundary walls
TOUCH_SOLID = "touch_solid"
TOUCH_GROUND = "touch_ground"
TOUCH_SENSORS = (TOUCH_SOLID, TOUCH_GROUND)
