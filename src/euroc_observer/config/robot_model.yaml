# robot_model: every parameter and its default (src/euroc_observer/README.md)
description_topic: /euroc/description
rsp_executable: ""
rsp_name: robot_state_publisher
publish_frequency: 50.0
