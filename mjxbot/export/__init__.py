"""Gains files in other forms: an ARIA C++ header (`aria_header`) and a ROS 2 parameter
file (`ros2_params`)."""
