# joint_state_relay: every parameter and its default (src/euroc_observer/README.md)
telemetry_topic: /euroc_interface_node/telemetry
