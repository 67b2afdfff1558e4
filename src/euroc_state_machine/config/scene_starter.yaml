# scene_starter: every parameter and its default (src/euroc_state_machine/README.md)
scene: task1_v1
user_id: euroc_repro
stop_on_shutdown: true
service_timeout: 30.0
retries: 2
restart_if_running: false
