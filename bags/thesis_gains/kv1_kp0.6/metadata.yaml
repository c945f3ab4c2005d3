rosbag2_bagfile_information:
  compression_format: ''
  compression_mode: ''
  custom_data:
    clock: lockstep
    controller: nonlinear
    dropped_messages: '{"total": 0}'
    gains: '{"base_mapping": "thesis_remap", "base_weight": 1.0, "clamping": "modified",
      "damping": 0.02, "error_log": "body", "joint_centering_gain": 0.0, "kp_adaptive":
      true, "kp_bar": 0.6, "kp_max_ratio": 5.0, "kp_min_ratio": 0.05, "kv": 1.0, "law":
      "nonlinear", "limit_tolerance": 1e-06, "linear_gain": 0.5, "lookahead_weighting":
      false, "period": 0.01, "singular_region": 0.02, "tracking_feedforward": true,
      "twist_source": "commanded"}'
    package_version: 0.1.0
    robot: '{"robot.arm.dh_a": [0.0, 0.159, 0.02225, 0.0, 0.17], "robot.arm.dh_alpha":
      [-1.5707963267948966, 0.0, -1.5707963267948966, -1.5707963267948966, 0.0], "robot.arm.dh_d":
      [0.167, 0.0, 0.0, 0.1225, 0.0], "robot.arm.dh_theta": [0.0, 0.0, -1.5707963267948966,
      -1.5707963267948966, -1.5707963267948966], "robot.arm.joint_names": ["arm_joint_1",
      "arm_joint_2", "arm_joint_3", "arm_joint_4", "arm_joint_5"], "robot.arm.joint_position_max":
      [2.6179938779914944, 2.6179938779914944, 2.6179938779914944, 2.6179938779914944,
      2.6179938779914944], "robot.arm.joint_position_min": [-2.6179938779914944, -2.6179938779914944,
      -2.6179938779914944, -2.6179938779914944, -2.6179938779914944], "robot.arm.joint_velocity_max":
      [3.0, 3.0, 3.0, 3.0, 3.0], "robot.base.fixed": false, "robot.base.half_wheel_separation":
      0.13, "robot.base.lookahead_distance": 0.1, "robot.base.mount_rotation": [1.0,
      0.0, 0.0, 0.0], "robot.base.mount_translation": [0.1, 0.0, 0.08], "robot.base.wheel_joint_names":
      ["right_wheel_joint", "left_wheel_joint"], "robot.base.wheel_radius": 0.036,
      "robot.base.wheel_speed_max": 13.9, "robot.effector.rotation": [1.0, 0.0, 0.0,
      0.0], "robot.effector.translation": [0.0, 0.0, 0.0]}'
    run: kv1_kp0.6
    scenario: thesis_gains
  duration:
    nanoseconds: 2580000000
  files:
  - duration:
      nanoseconds: 2580000000
    message_count: 2022
    path: kv1_kp0.6.mcap
    starting_time:
      nanoseconds_since_epoch: 1420000000
  message_count: 2022
  relative_file_paths:
  - kv1_kp0.6.mcap
  ros_distro: rosbags
  starting_time:
    nanoseconds_since_epoch: 1420000000
  storage_identifier: mcap
  topics_with_message_count:
  - message_count: 401
    topic_metadata:
      name: /base_pose
      offered_qos_profiles:
      - avoid_ros_namespace_conventions: false
        deadline:
          nsec: 0
          sec: 0
        depth: 1000
        durability: volatile
        history: keep_last
        lifespan:
          nsec: 0
          sec: 0
        liveliness: automatic
        liveliness_lease_duration:
          nsec: 0
          sec: 0
        reliability: reliable
      serialization_format: cdr
      type: geometry_msgs/msg/PoseStamped
      type_description_hash: 
        RIHS01_10f3786d7d40fd2b54367835614bff85d4ad3b5dab62bf8bca0cc232d73b4cd8
  - message_count: 401
    topic_metadata:
      name: /joint_states
      offered_qos_profiles:
      - avoid_ros_namespace_conventions: false
        deadline:
          nsec: 0
          sec: 0
        depth: 1000
        durability: volatile
        history: keep_last
        lifespan:
          nsec: 0
          sec: 0
        liveliness: automatic
        liveliness_lease_duration:
          nsec: 0
          sec: 0
        reliability: reliable
      serialization_format: cdr
      type: sensor_msgs/msg/JointState
      type_description_hash: 
        RIHS01_a13ee3a330e346c9d87b5aa18d24e11690752bd33a0350f11c5882bc9179260e
  - message_count: 15
    topic_metadata:
      name: /goal_pose
      offered_qos_profiles:
      - avoid_ros_namespace_conventions: false
        deadline:
          nsec: 0
          sec: 0
        depth: 1000
        durability: volatile
        history: keep_last
        lifespan:
          nsec: 0
          sec: 0
        liveliness: automatic
        liveliness_lease_duration:
          nsec: 0
          sec: 0
        reliability: reliable
      serialization_format: cdr
      type: geometry_msgs/msg/PoseStamped
      type_description_hash: 
        RIHS01_10f3786d7d40fd2b54367835614bff85d4ad3b5dab62bf8bca0cc232d73b4cd8
  - message_count: 402
    topic_metadata:
      name: /wheel_velocities
      offered_qos_profiles:
      - avoid_ros_namespace_conventions: false
        deadline:
          nsec: 0
          sec: 0
        depth: 1000
        durability: volatile
        history: keep_last
        lifespan:
          nsec: 0
          sec: 0
        liveliness: automatic
        liveliness_lease_duration:
          nsec: 0
          sec: 0
        reliability: reliable
      serialization_format: cdr
      type: std_msgs/msg/Float64MultiArray
      type_description_hash: 
        RIHS01_1025ddc6b9552d191f89ef1a8d2f60f3d373e28b283d8891ddcc974e8c55397f
  - message_count: 402
    topic_metadata:
      name: /arm_joint_velocities
      offered_qos_profiles:
      - avoid_ros_namespace_conventions: false
        deadline:
          nsec: 0
          sec: 0
        depth: 1000
        durability: volatile
        history: keep_last
        lifespan:
          nsec: 0
          sec: 0
        liveliness: automatic
        liveliness_lease_duration:
          nsec: 0
          sec: 0
        reliability: reliable
      serialization_format: cdr
      type: std_msgs/msg/Float64MultiArray
      type_description_hash: 
        RIHS01_1025ddc6b9552d191f89ef1a8d2f60f3d373e28b283d8891ddcc974e8c55397f
  - message_count: 401
    topic_metadata:
      name: /controller_state
      offered_qos_profiles:
      - avoid_ros_namespace_conventions: false
        deadline:
          nsec: 0
          sec: 0
        depth: 1000
        durability: volatile
        history: keep_last
        lifespan:
          nsec: 0
          sec: 0
        liveliness: automatic
        liveliness_lease_duration:
          nsec: 0
          sec: 0
        reliability: reliable
      serialization_format: cdr
      type: std_msgs/msg/Float64MultiArray
      type_description_hash: 
        RIHS01_1025ddc6b9552d191f89ef1a8d2f60f3d373e28b283d8891ddcc974e8c55397f
  version: 9
