"""uvms_ros: the ROS helpers every node of the suite shares."""
