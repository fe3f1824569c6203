# Every joint command reaches the servos 3 ticks (30 ms) late.
latency_ticks: 3
