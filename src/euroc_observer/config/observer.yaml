# euroc_observer: every parameter and its default (src/euroc_observer/README.md)
interface_ns: /euroc_interface_node
description_topic: /euroc/description
description_wait: 10.0
samples: 10
sample_period: 0.02
history: 50
stop_settle_timeout: 1.0
service_timeout: 5.0
stall_margin: 0.002
min_mass: 0.03
close_margin: 0.004
vanish_fraction: 0.5
partial_fraction: 0.7
loss_samples: 5
